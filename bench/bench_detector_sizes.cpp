// CenterNet input size and resize mode against recall: 512 / 384 / 320 square and the
// aspect-matched 512x384 / 512x288, stretched (the TF.js model's own preprocessing) or letterboxed,
// on the real frames the tests use, with boxes drawn by hand. Prints a Markdown table
// (docs/PERFORMANCE.md); asserts nothing.
//
//   bench_detector_sizes [--threshold 0.3] [--reps 5] [--backend xnnpack] [--draw DIR]
//
// Recall: a hand box is found when a detection of its group (person; vehicle = car, bus, truck)
// overlaps it with IoU >= 0.5, each detection matching at most one box (greedy by IoU). "extra"
// counts detections of the two groups that match no hand box (some are real objects too small
// or too occluded to box by hand: see the notes in the table). Time: median ms per Detect()
// (resize, inference, decode) at 1 thread, after one warm-up, interleaved over the configs: CPU
// time of the process and wall-clock time.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "core/paths.h"
#include "detect/detector.h"

namespace {
using namespace p2cws;

struct HandBox {
  core::BoxTlwhPx box;
  bool person;
};

struct TestFrame {
  std::string name;
  cv::Mat image;
  std::vector<HandBox> truth;
};

// Boxes drawn by hand on 2-4x enlargements with a 10 px grid (x, y, w, h in frame pixels).
std::vector<TestFrame> Frames() {
  std::vector<TestFrame> frames;
  {
    cv::VideoCapture cap(core::DemoVideo());
    cv::Mat f;
    for (int i = 0; i <= 200 && cap.read(f); ++i) {
    }
    // vtest.avi frame 200 (768x576): the seven walkers, the white van, the car cut by the right
    // edge.
    frames.push_back({"vtest.avi frame 200",
                      f.clone(),
                      {{{85, 154, 25, 60}, true},
                       {{222, 192, 27, 75}, true},
                       {{489, 144, 28, 78}, true},
                       {{677, 99, 20, 55}, true},
                       {{702, 101, 19, 54}, true},
                       {{617, 264, 30, 105}, true},
                       {{705, 252, 36, 102}, true},
                       {{652, 45, 71, 48}, false},
                       {{734, 50, 34, 40}, false}}});
  }
  // pose_example.png (860x480): the four pedestrians of tests/detect/test_real.cpp, two of them
  // cut by the top edge; no vehicles.
  frames.push_back({"cctv/pose_example.png",
                    cv::imread(core::DataDir() + "/cctv/pose_example.png"),
                    {{{598, 32, 24, 70}, true},
                     {{624, 0, 19, 42}, true},
                     {{643, 0, 18, 42}, true},
                     {{741, 39, 34, 70}, true}}});
  // cw_example_1.jpg (1920x1080): the pedestrian cut by the right edge; the three vehicles that
  // stand clear of the others (the SUV in the near lane, the green car, the white SUV heading the
  // parked row on the right). The four overlapping parked cars behind it and the small cars
  // further down the street are not boxed (their detections count as "extra").
  frames.push_back({"cctv/cw_example_1.jpg",
                    cv::imread(core::DataDir() + "/cctv/cw_example_1.jpg"),
                    {{{1855, 745, 65, 335}, true},
                     {{765, 625, 140, 90}, false},
                     {{1160, 610, 41, 37}, false},
                     {{1330, 611, 67, 59}, false}}});
  return frames;
}

struct Score {
  int persons = 0, persons_found = 0, vehicles = 0, vehicles_found = 0, extra = 0;
};

Score Match(const std::vector<HandBox>& truth, const std::vector<core::Detection>& dets) {
  Score s;
  std::vector<bool> used(dets.size(), false);
  // Greedy: the best-overlapping (box, detection) pair first.
  std::vector<std::tuple<float, size_t, size_t>> pairs;
  for (size_t t = 0; t < truth.size(); ++t) {
    for (size_t d = 0; d < dets.size(); ++d) {
      const bool person = dets[d].cls == core::ObjectClass::kPerson;
      if (person != truth[t].person || (!person && !core::IsVehicle(dets[d].cls))) continue;
      const float iou = core::Iou(truth[t].box, dets[d].box);
      if (iou >= 0.5f) pairs.emplace_back(iou, t, d);
    }
  }
  std::sort(pairs.rbegin(), pairs.rend());
  std::vector<bool> found(truth.size(), false);
  for (const auto& [iou, t, d] : pairs) {
    if (found[t] || used[d]) continue;
    found[t] = used[d] = true;
  }
  for (size_t t = 0; t < truth.size(); ++t) {
    (truth[t].person ? s.persons : s.vehicles)++;
    if (found[t]) (truth[t].person ? s.persons_found : s.vehicles_found)++;
  }
  for (size_t d = 0; d < dets.size(); ++d) {
    const bool counted = dets[d].cls == core::ObjectClass::kPerson || core::IsVehicle(dets[d].cls);
    if (counted && !used[d]) ++s.extra;
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  float threshold = 0.3f;
  int reps = 5;
  std::string backend = "xnnpack", draw;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--threshold")
      threshold = std::stof(argv[i + 1]);
    else if (k == "--reps")
      reps = std::stoi(argv[i + 1]);
    else if (k == "--backend")
      backend = argv[i + 1];
    else if (k == "--draw")
      draw = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: %s [--threshold T] [--reps N] [--backend B] [--draw DIR]\n",
                   argv[0]);
      return 2;
    }
  }
  auto frames = Frames();
  for (const auto& f : frames) {
    if (f.image.empty()) {
      std::fprintf(stderr, "bench_detector_sizes: cannot read %s\n", f.name.c_str());
      return 1;
    }
  }
  struct Config {
    int width, height;
    std::string resize;
    std::unique_ptr<detect::Detector> det;
    std::vector<double> ms, cpu;
  };
  std::vector<Config> configs;
  // Square sizes, then the aspect-matched conversions 512x384 (4:3, vtest's 768x576) and 512x288
  // (16:9, cw_example_1's 1920x1080; pose_example's 860x480 is close to it).
  const std::pair<int, int> sizes[] = {{512, 512}, {384, 384}, {320, 320}, {512, 384}, {512, 288}};
  for (const auto& [w, h] : sizes) {
    for (const char* resize : {"stretch", "letterbox"}) {
      detect::DetectorConfig c;
      c.input_width = w;
      c.input_height = h;
      c.resize = resize;
      c.backend = backend;
      c.num_threads = 1;
      c.score_threshold = threshold;
      configs.push_back({w, h, resize, detect::Detector::Create(c), {}, {}});
    }
  }
  std::map<std::pair<size_t, size_t>, Score> scores;  // (config, frame)
  for (size_t c = 0; c < configs.size(); ++c) {
    for (size_t f = 0; f < frames.size(); ++f) {
      const auto dets = configs[c].det->Detect(frames[f].image);
      scores[{c, f}] = Match(frames[f].truth, dets);
      if (!draw.empty()) {
        cv::Mat img = frames[f].image.clone();
        for (const auto& t : frames[f].truth) {
          cv::rectangle(img, cv::Rect2f(t.box.x, t.box.y, t.box.w, t.box.h), {0, 255, 0}, 1);
        }
        for (const auto& d : dets) {
          cv::rectangle(
              img, cv::Rect2f(d.box.x, d.box.y, d.box.w, d.box.h),
              d.cls == core::ObjectClass::kPerson ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 0, 0),
              1);
        }
        cv::imwrite(draw + "/" + std::to_string(configs[c].width) + "x" +
                        std::to_string(configs[c].height) + "_" + configs[c].resize + "_" +
                        std::to_string(f) + ".png",
                    img);
      }
    }
  }
  // Timing on vtest frame 200, interleaved over the configs: CPU time of the process (robust on
  // a shared machine at one thread) and wall-clock time.
  auto cpu_ms = [] {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
  };
  for (int r = 0; r < reps; ++r) {
    for (auto& c : configs) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = cpu_ms();
      c.det->Detect(frames[0].image);
      c.cpu.push_back(cpu_ms() - c0);
      c.ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  std::printf("| input | resize | CPU / wall ms per frame (vtest, 1 thread, %s) |",
              backend.c_str());
  for (const auto& f : frames) std::printf(" %s: persons | vehicles | extra |", f.name.c_str());
  std::printf(" all: persons | all: vehicles |\n|---|---|---|");
  for (size_t f = 0; f < frames.size(); ++f) std::printf("---|---|---|");
  std::printf("---|---|\n");
  for (size_t c = 0; c < configs.size(); ++c) {
    auto ms = configs[c].ms, cpu = configs[c].cpu;
    std::sort(ms.begin(), ms.end());
    std::sort(cpu.begin(), cpu.end());
    std::printf("| %dx%d | %s | %.1f / %.1f |", configs[c].width, configs[c].height,
                configs[c].resize.c_str(), cpu[cpu.size() / 2], ms[ms.size() / 2]);
    int p = 0, pf = 0, v = 0, vf = 0;
    for (size_t f = 0; f < frames.size(); ++f) {
      const Score& s = scores[{c, f}];
      std::printf(" %d/%d | ", s.persons_found, s.persons);
      if (s.vehicles)
        std::printf("%d/%d |", s.vehicles_found, s.vehicles);
      else
        std::printf("— |");
      std::printf(" %d |", s.extra);
      p += s.persons;
      pf += s.persons_found;
      v += s.vehicles;
      vf += s.vehicles_found;
    }
    std::printf(" %d/%d (%.0f %%) | %d/%d (%.0f %%) |\n", pf, p, 100.0 * pf / p, vf, v,
                100.0 * vf / v);
  }
  std::printf("\nscore threshold %.2f, IoU >= 0.5\n", threshold);
  return 0;
}
