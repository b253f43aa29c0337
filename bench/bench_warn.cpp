// Warning engine: cost of one Process() tick with P pedestrians and V moving vehicles on the
// scenario bench's main site (every pedestrian crossing towards the road, every vehicle in a
// lane, so every pair is predicted and assessed), and of one pair assessment alone (the unit
// the tick cost scales with). Prints, never asserts.
#include <benchmark/benchmark.h>

#include <cmath>

#include "warn/engine.h"

namespace {
namespace w = p2cws::warn;

// graph: the eastbound lane ends at x = -8 and branches into straight, left (radius 9.75 m)
// and right (6.25 m), as in the intersection scenarios: three vehicle hypotheses per vehicle.
w::SiteGeometry Site(bool graph = false) {
  w::SiteGeometry s;
  s.crosswalks.push_back({"cw1", {{-2, -3.5}, {2, -3.5}, {2, 3.5}, {-2, 3.5}}});
  s.roads.push_back({"main", {{-200, -3.5}, {80, -3.5}, {80, 3.5}, {-200, 3.5}}});
  if (!graph) {
    s.lanes.push_back({"eastbound", {{-200, -1.75}, {80, -1.75}}, 3.5});
  } else {
    s.lanes.push_back(
        {"eastbound", {{-200, -1.75}, {-8, -1.75}}, 3.5, {"straight", "left", "right"}});
    s.lanes.push_back({"straight", {{-8, -1.75}, {80, -1.75}}, 3.5});
    w::Lane left{"left", {}, 3.5}, right{"right", {}, 3.5};
    for (int i = 0; i <= 15; ++i) {
      const double a = 3.14159265358979 / 2 * i / 15;
      left.centerline_m.emplace_back(-8 + 9.75 * std::sin(a), 8 - 9.75 * std::cos(a));
      right.centerline_m.emplace_back(-8 + 6.25 * std::sin(a), -8 + 6.25 * std::cos(a));
    }
    left.centerline_m.emplace_back(1.75, 80);
    right.centerline_m.emplace_back(-1.75, -80);
    s.lanes.push_back(left);
    s.lanes.push_back(right);
  }
  s.lanes.push_back({"westbound", {{80, 1.75}, {-200, 1.75}}, 3.5});
  return s;
}

w::TickInput Tick(int k, int peds, int vehs) {
  const double t = k / 15.0;
  w::TickInput tick;
  tick.t_us = static_cast<int64_t>(std::llround(t * 1e6));
  for (int i = 0; i < peds; ++i) {
    w::PedestrianObservation p;
    p.id = i;
    p.t_us = tick.t_us;
    p.position_m = {-10.0 + 2 * i, -8 + 1.4 * std::fmod(t, 8)};
    p.sigma_m = 0.1;
    tick.pedestrians.push_back(p);
  }
  for (int j = 0; j < vehs; ++j) {
    w::VehicleObservation v;
    v.id = j;
    v.t_us = tick.t_us;
    const bool east = j % 2 == 0;
    v.position_m = {east ? -150 + 12 * std::fmod(t, 15) - 8 * j : 60 - 12 * std::fmod(t, 15),
                    east ? -1.75 : 1.75};
    v.sigma_m = 0.1;
    tick.vehicles.push_back(v);
  }
  return tick;
}

void BM_Tick(benchmark::State& state) {
  const int peds = static_cast<int>(state.range(0)), vehs = static_cast<int>(state.range(1));
  const bool graph = state.range(2) != 0;
  w::WarningEngine engine(Site(graph));
  int k = 0;
  for (; k < 45; ++k) engine.Process(Tick(k, peds, vehs));  // warm up: filters ready
  std::vector<w::TickInput> ticks;
  ticks.reserve(ticks.size() + 512);
  for (int i = 0; i < 512; ++i) ticks.push_back(Tick(k + i, peds, vehs));
  size_t i = 0;
  for (auto _ : state) {
    if (i == ticks.size()) {  // restart the clock with a fresh engine outside the timing
      state.PauseTiming();
      engine = w::WarningEngine(Site(graph));
      for (int j = 0; j < 45; ++j) engine.Process(Tick(j, peds, vehs));
      i = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(engine.Process(ticks[i++]));
  }
  state.counters["pairs"] = peds * vehs;
  state.counters["ticks/s"] = benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Tick)
    ->Args({1, 1, 0})
    ->Args({4, 2, 0})
    ->Args({10, 4, 0})
    ->Args({20, 8, 0})
    ->Args({1, 1, 1})
    ->Args({10, 4, 1})
    ->Args({20, 8, 1})
    ->Unit(benchmark::kMicrosecond);

void BM_AssessPair(benchmark::State& state) {
  const w::EngineConfig c;
  w::VehicleMotion m;
  m.position_m = {-40, -1.75};
  m.speed_mps = 13.9;
  const w::Trajectory car = w::PredictVehicle(m, c);
  const w::Trajectory ped = w::PredictPedestrian({0, -8}, {0, 1.4}, c);
  for (auto _ : state) benchmark::DoNotOptimize(w::AssessPair(ped, car, 4.5, 1.8, c));
}
BENCHMARK(BM_AssessPair)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
