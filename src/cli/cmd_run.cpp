// `p2cws run --input URI --out DIR`: the main job. Reads a video (file, image folder, camera,
// stream), runs the pipeline on every frame, writes
//   DIR/annotated.mp4   boxes, classes, scores, track ids and trails, skeletons
//   DIR/frames.jsonl    one JSON object per frame (docs/OUTPUTS.md)
//   DIR/summary.json    frames, wall time, FPS, milliseconds per stage, failure counters
// and prints the same summary.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/videoio.hpp>
#include <set>

#include "cli/command.h"
#include "cli/progress.h"
#include "core/error.h"
#include "core/paths.h"
#include "io/annotate.h"
#include "io/json.h"
#include "io/jsonl_writer.h"
#include "io/video_source.h"
#include "service/pipeline.h"

namespace p2cws::cli {
namespace {
namespace fs = std::filesystem;

struct RunArgs {
  std::string input, out = "out/run", config, variant;
  int64_t max_frames = -1;
  int threads = 0;
  bool no_video = false, no_pose = false, no_track = false;
};

// Opens an annotated-video writer: MP4 (mp4v) when the OpenCV build can, else MJPG AVI.
cv::VideoWriter OpenVideoWriter(const std::string& dir, double fps, cv::Size size,
                                std::string* path) {
  cv::VideoWriter w;
  *path = dir + "/annotated.mp4";
  w.open(*path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, size);
  if (w.isOpened()) return w;
  *path = dir + "/annotated.avi";
  w.open(*path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, size);
  if (!w.isOpened()) throw core::Error("run: cannot create an annotated video in '" + dir + "'");
  return w;
}

void RunMain(const RunArgs& a) {
  const std::string input = a.input.empty() ? core::DemoVideo() : a.input;
  service::PipelineConfig cfg = service::LoadPipelineConfig(a.config);
  if (a.no_pose) cfg.schedule.pose = false;
  if (!a.variant.empty()) cfg.pose.variant = a.variant;
  if (a.threads > 0) cfg.detector.num_threads = cfg.pose.num_threads = a.threads;

  io::VideoSourceConfig src_cfg;
  src_cfg.uri = input;
  auto source = io::VideoSource::Open(src_cfg);
  cfg.source_fps = source->Fps();
  if (a.no_track) cfg.tracking = false;
  auto pipeline = service::Pipeline::Create(cfg);

  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) throw core::Error("run: cannot create output folder '" + a.out + "': " + ec.message());
  io::JsonlWriter jsonl(a.out + "/frames.jsonl");
  std::string video_path;
  cv::VideoWriter video;
  if (!a.no_video) {
    video = OpenVideoWriter(a.out, source->Fps(), {source->Width(), source->Height()}, &video_path);
  }
  io::Annotator annotator;

  spdlog::info("input {} ({}x{}, {:.1f} fps, {} frames), detector {}, pose {}", input,
               source->Width(), source->Height(), source->Fps(), source->FrameCount(),
               cfg.detector.kind, cfg.schedule.pose ? cfg.pose.variant : "off");
  int64_t total = source->FrameCount();
  if (a.max_frames >= 0 && (total < 0 || a.max_frames < total)) total = a.max_frames;
  ProgressBar bar("run", total);
  const auto t0 = std::chrono::steady_clock::now();
  core::Frame frame;
  int64_t n = 0, people = 0, poses = 0;
  std::set<int> track_ids;
  while ((a.max_frames < 0 || n < a.max_frames) && source->Read(&frame)) {
    core::FrameResult r = pipeline->Process(frame);
    ++n;
    for (const auto& d : r.detections) people += d.cls == core::ObjectClass::kPerson;
    poses += static_cast<int64_t>(r.poses.size());
    for (const auto& t : r.tracks) {
      if (t.state == core::TrackState::kConfirmed) track_ids.insert(t.id);
    }
    jsonl.Write(io::ToJson(r));
    if (video.isOpened()) {
      char status[128];
      std::snprintf(status, sizeof(status), "frame %lld  %zu detections  %zu tracks  %zu poses",
                    static_cast<long long>(frame.index), r.detections.size(), r.tracks.size(),
                    r.poses.size());
      cv::Mat canvas = frame.image_bgr.clone();
      annotator.Draw(r, status, &canvas);
      video.write(canvas);
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char fps[32];
    std::snprintf(fps, sizeof(fps), "%.1f fps", n / std::max(s, 1e-9));
    bar.Update(n, fps);
  }
  bar.Finish();
  video.release();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& st = pipeline->Stats();
  const auto& ss = source->Stats();

  nlohmann::json stages = nlohmann::json::object();
  for (int s = 0; s < service::kNumStages; ++s) {
    if (st.calls[s] == 0 && st.failures[s] == 0) continue;
    stages[service::StageName(s)] = {
        {"calls", st.calls[s]},
        {"total_ms", st.total_ms[s]},
        {"ms_per_call", st.calls[s] ? st.total_ms[s] / st.calls[s] : 0.0},
        {"ms_per_frame", n ? st.total_ms[s] / n : 0.0},
        {"failures", st.failures[s]}};
  }
  nlohmann::json summary = {{"input", input},
                            {"frames", n},
                            {"wall_s", wall_s},
                            {"fps", n / std::max(wall_s, 1e-9)},
                            {"person_detections", people},
                            {"poses", poses},
                            {"confirmed_tracks", track_ids.size()},
                            {"poses_skipped_budget", st.poses_skipped_budget},
                            {"poses_skipped_rate", st.poses_skipped_rate},
                            {"decode_failures", ss.decode_failures},
                            {"stages", stages},
                            {"outputs",
                             {{"jsonl", a.out + "/frames.jsonl"},
                              {"video", video_path},
                              {"summary", a.out + "/summary.json"}}}};
  std::ofstream(a.out + "/summary.json") << summary.dump(2) << "\n";

  std::printf("\nframes %lld in %.1f s: %.2f FPS (2-core CPU figures: see docs/PERFORMANCE.md)\n",
              static_cast<long long>(n), wall_s, n / std::max(wall_s, 1e-9));
  for (int s = 0; s < service::kNumStages; ++s) {
    if (st.calls[s] == 0) continue;
    std::printf("  %-7s %8.1f ms/frame  (%lld calls, %.1f ms each, %lld failures)\n",
                service::StageName(s), n ? st.total_ms[s] / n : 0.0,
                static_cast<long long>(st.calls[s]), st.total_ms[s] / st.calls[s],
                static_cast<long long>(st.failures[s]));
  }
  std::printf(
      "  person detections %lld, poses %lld, confirmed tracks %zu, undecodable frames "
      "skipped %lld\n",
      static_cast<long long>(people), static_cast<long long>(poses), track_ids.size(),
      static_cast<long long>(ss.decode_failures));
  std::printf("outputs:\n  %s\n  %s/frames.jsonl\n  %s/summary.json\n",
              video_path.empty() ? "(no video: --no-video)" : video_path.c_str(), a.out.c_str(),
              a.out.c_str());
}

CommandRegistrar reg("run", [](CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand(
      "run", "Run the pipeline over a video and write annotated video + JSON Lines");
  cmd->add_option("--input", a->input,
                  "Video file, image folder, image, cam:N or rtsp:// URL (default: the bundled "
                  "demo video, Debian opencv-doc's vtest.avi)");
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--config", a->config, "Run/site config YAML (e.g. sites/vtest.yaml)");
  cmd->add_option("--max-frames", a->max_frames, "Stop after N frames");
  cmd->add_option("--pose-variant", a->variant, "BlazePose lite | full | heavy");
  cmd->add_option("--threads", a->threads, "OpenCV DNN threads (0: OpenCV's default)");
  cmd->add_flag("--no-video", a->no_video, "Do not write the annotated video");
  cmd->add_flag("--no-pose", a->no_pose, "Skip 3D pose estimation");
  cmd->add_flag("--no-track", a->no_track, "Skip tracking (poses then follow raw detections)");
  cmd->callback([a] { RunMain(*a); });
});

}  // namespace
}  // namespace p2cws::cli
