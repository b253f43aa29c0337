// Writes a short test clip with OpenCV's VideoWriter, the way a recorder would: a moving
// square on a grey background, 320x240 at 10 fps.
//
//   write_test_clip OUT_FILE FOURCC [SECONDS [DB]]
//
// With DB (a conflict store, docs/ANALYTICS.md), the earliest conflict's `clip` column is set to
// "clips/" + OUT_FILE's name (the clips feature's layout: OUT_FILE should be <db folder>/clips/…)
// and "conflict RSU_ID CONFLICT_ID" is printed.
// FOURCC is the four characters given to cv::VideoWriter::fourcc (mp4v, avc1, H264, X264,
// VP80, VP90); the container follows OUT_FILE's extension (.mp4, .webm, ...). Exit 0 when the
// writer opened and every frame was written; 3 when VideoWriter::isOpened() was false (the
// codec/container pair is not available in this OpenCV); 2 on bad arguments; 4 when the
// database could not be updated.
#include <sqlite3.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>

int main(int argc, char** argv) {
  if (argc < 3 || std::string(argv[2]).size() != 4) {
    std::fprintf(stderr, "usage: write_test_clip OUT_FILE FOURCC [SECONDS]\n");
    return 2;
  }
  const std::string out = argv[1], cc = argv[2];
  const double seconds = argc > 3 ? std::atof(argv[3]) : 2.0;
  const double fps = 10;
  const cv::Size size(320, 240);
  cv::VideoWriter w(out, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(cc[0], cc[1], cc[2], cc[3]), fps,
                    size);
  if (!w.isOpened()) {
    std::fprintf(stderr, "write_test_clip: %s with fourcc %s: VideoWriter not opened\n",
                 out.c_str(), cc.c_str());
    return 3;
  }
  const int frames = static_cast<int>(std::lround(seconds * fps));
  for (int i = 0; i < frames; ++i) {
    cv::Mat img(size, CV_8UC3, cv::Scalar(90, 90, 90));
    cv::rectangle(img, cv::Rect(20 + i * 10 % 260, 100, 40, 40), cv::Scalar(0, 0, 255), cv::FILLED);
    w.write(img);
  }
  w.release();
  std::printf("%s %s %d frames\n", out.c_str(), cc.c_str(), frames);
  if (argc > 4) {
    const std::string name = out.substr(out.find_last_of('/') + 1);
    sqlite3* db = nullptr;
    sqlite3_stmt* s = nullptr;
    int rc = sqlite3_open_v2(argv[4], &db, SQLITE_OPEN_READWRITE, nullptr);
    if (rc == SQLITE_OK) {
      rc = sqlite3_prepare_v2(db,
                              "UPDATE conflicts SET clip = ?1 WHERE rowid = (SELECT rowid FROM "
                              "conflicts ORDER BY start_unix_ms, conflict_id LIMIT 1) "
                              "RETURNING rsu_id, conflict_id",
                              -1, &s, nullptr);
    }
    if (rc == SQLITE_OK) {
      const std::string clip = "clips/" + name;
      sqlite3_bind_text(s, 1, clip.c_str(), -1, SQLITE_TRANSIENT);
      rc = sqlite3_step(s);
    }
    if (rc != SQLITE_ROW) {
      std::fprintf(stderr, "write_test_clip: %s: %s\n", argv[4],
                   db ? sqlite3_errmsg(db) : "cannot open");
      sqlite3_finalize(s);
      sqlite3_close(db);
      return 4;
    }
    std::printf("conflict %s %lld\n", reinterpret_cast<const char*>(sqlite3_column_text(s, 0)),
                static_cast<long long>(sqlite3_column_int64(s, 1)));
    sqlite3_finalize(s);
    sqlite3_close(db);
  }
  return 0;
}
