// Orientation (paper Sec. VI-A, Table IV "FPS"): the whole orientation step per person — crop ->
// BlazePose -> eq. (4) -> paper angle — on the 28 labelled people of the vtest.avi fixture, at 1
// and 2 threads and for each BlazePose variant; plus the maths alone (eq. (4) + angle) and the
// calibration fit, which must stay negligible next to the network.
// Run: build/bench/bench_orientation --benchmark_repetitions=3
//      --benchmark_report_aggregates_only=true
// items_per_second is people per second (the paper's FPS: one person per image on TUD).
// Figures go to docs/ORIENTATION.md with the machine; nothing here asserts a time.
#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "eval/orientation_dataset.h"
#include "eval/orientation_eval.h"
#include "orientation/orientation.h"
#include "pose/pose_estimator.h"

namespace {
using namespace p2cws;

struct Fixture {
  std::vector<eval::OrientationSample> samples;
  std::vector<cv::Mat> images;  // one per sample (frames shared by reference)
  std::string error;
};

const Fixture& LabelledPeople() {
  static Fixture f = [] {
    Fixture x;
    try {
      x.samples = eval::LoadOrientationList(std::string(P2CWS_SOURCE_DIR) +
                                            "/tests/fixtures/orientation/vtest_orientation.csv");
      eval::SampleImages images(x.samples);
      for (const auto& s : x.samples) {
        std::string err;
        x.images.push_back(images.Get(s, &err));
        if (x.images.back().empty()) x.error = err;
      }
    } catch (const std::exception& e) {
      x.error = e.what();
    }
    return x;
  }();
  return f;
}

void BM_OrientationStep(benchmark::State& state, const char* variant) {
  const int threads = static_cast<int>(state.range(0));
  const Fixture& fx = LabelledPeople();
  if (!fx.error.empty()) {
    state.SkipWithError(fx.error.c_str());
    return;
  }
  pose::PoseConfig c;
  c.variant = variant;
  std::unique_ptr<pose::PoseEstimator> est;
  try {
    est = pose::PoseEstimator::Create(c);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  cv::setNumThreads(threads);
  est->Estimate(fx.images[0], fx.samples[0].box);  // warm-up (first run allocates)
  size_t i = 0;
  int64_t people = 0;
  for (auto _ : state) {
    const auto& s = fx.samples[i];
    std::optional<double> angle;
    if (const auto p = est->Estimate(fx.images[i], s.box)) {
      if (const auto body = orientation::BodyOrientation(*p)) {
        angle = orientation::PaperAngleDeg(body->direction_world);
      }
    }
    benchmark::DoNotOptimize(angle);
    ++people;
    i = (i + 1) % fx.samples.size();
  }
  state.SetItemsProcessed(people);
  state.counters["threads"] = threads;
}
BENCHMARK_CAPTURE(BM_OrientationStep, lite, "lite")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_OrientationStep, full, "full")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_OrientationStep, heavy, "heavy")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// eq. (4) + the angle conversion on a pose with non-trivial landmarks.
void BM_BodyOrientationAngle(benchmark::State& state) {
  core::Pose3D p;
  cv::RNG rng(42);
  for (auto& w : p.world) {
    w = {static_cast<float>(rng.uniform(-0.3, 0.3)), static_cast<float>(rng.uniform(-0.7, 0.1)),
         static_cast<float>(rng.uniform(-0.2, 0.2))};
  }
  for (auto _ : state) {
    const auto body = orientation::BodyOrientation(p);
    benchmark::DoNotOptimize(body ? orientation::PaperAngleDeg(body->direction_world) : 0.0);
    p.world[core::kLeftShoulder].x_m += 1e-7f;  // defeat hoisting
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BodyOrientationAngle);

// Calibration fit on N people (TUD's validation split has 290): sign + offset, and with the
// pitch grid (91 pitches).
void BM_CalibrationFit(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool pitch = state.range(1) != 0;
  cv::RNG rng(7);
  std::vector<cv::Point3d> dirs;
  std::vector<double> truth;
  for (int i = 0; i < n; ++i) {
    const double t = rng.uniform(0.0, 360.0);
    truth.push_back(t);
    dirs.push_back(orientation::DirectionFromPaperAngle(t + 15 + rng.gaussian(10)));
  }
  eval::CalibrationFitConfig fit;
  fit.fit_pitch = pitch;
  for (auto _ : state) benchmark::DoNotOptimize(eval::FitCalibration(dirs, truth, fit));
  state.counters["people"] = n;
}
BENCHMARK(BM_CalibrationFit)
    ->ArgsProduct({{15, 290}, {0, 1}})
    ->ArgNames({"people", "pitch"})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
