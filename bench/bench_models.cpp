// Per-model latency of Detect() / Estimate() on the configs' default backend (XNNPACK since
// docs/PERFORMANCE.md; tools/bench_peers.sh compares backends and peers) at 1 and 2 threads:
// CenterNet at its native 512x512 and a reduced input, BlazePose lite / full / heavy on a 256x256
// crop. Inputs are a real frame of the demo video (vtest.avi frame 200) so that no shortcut for
// constant input applies. Run: build/bench/bench_models --benchmark_repetitions=5
//               --benchmark_report_aggregates_only=true
// Figures go to docs/PERFORMANCE.md with the machine; nothing here asserts a time.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/paths.h"
#include "detect/detector.h"
#include "pose/pose_estimator.h"

namespace {
using namespace p2cws;

const cv::Mat& DemoFrame() {
  static cv::Mat frame = [] {
    cv::VideoCapture cap(core::DemoVideo());
    cv::Mat f;
    for (int i = 0; i <= 200 && cap.read(f);) ++i;
    if (f.empty()) f = cv::Mat(576, 768, CV_8UC3, cv::Scalar(90, 110, 130));
    return f;
  }();
  return frame;
}

void BM_CenterNet(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const int size = static_cast<int>(state.range(1));
  detect::DetectorConfig c;
  c.input_width = c.input_height = size;
  c.num_threads = threads;
  if (size != 512) c.model_path = core::ModelDir() + "/centernet-" + std::to_string(size) + ".onnx";
  std::unique_ptr<detect::Detector> det;
  try {
    det = detect::Detector::Create(c);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  cv::setNumThreads(threads);
  const cv::Mat& frame = DemoFrame();
  det->Detect(frame);  // warm-up (first run allocates)
  for (auto _ : state) benchmark::DoNotOptimize(det->Detect(frame));
  state.counters["threads"] = threads;
  state.counters["input_px"] = size;
}
BENCHMARK(BM_CenterNet)
    ->ArgsProduct({{1, 2}, {512, 384}})
    ->ArgNames({"threads", "size"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_BlazePose(benchmark::State& state, const char* variant) {
  const int threads = static_cast<int>(state.range(0));
  pose::PoseConfig c;
  c.variant = variant;
  c.num_threads = threads;
  c.min_pose_score = 0;
  std::unique_ptr<pose::PoseEstimator> est;
  try {
    est = pose::PoseEstimator::Create(c);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  cv::setNumThreads(threads);
  // A pedestrian of vtest.avi frame 200 (about 40x100 px).
  const core::BoxTlwhPx box{370, 170, 45, 100};
  const cv::Mat& frame = DemoFrame();
  est->Estimate(frame, box);
  for (auto _ : state) benchmark::DoNotOptimize(est->Estimate(frame, box));
  state.counters["threads"] = threads;
}
BENCHMARK_CAPTURE(BM_BlazePose, lite, "lite")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BlazePose, full, "full")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BlazePose, heavy, "heavy")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
