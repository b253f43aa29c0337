// V2X stage: message encode / decode, the CAM receive path and one transmitter tick.
// BM_GnParse (header parsing only) is the baseline the others are compared with in docs/V2X.md.
#include <benchmark/benchmark.h>

#include "../tests/v2x/mapem_samples.h"
#include "../tests/v2x/v2x_samples.h"
#include "v2x/cam.h"
#include "v2x/cam_receiver.h"
#include "v2x/cpm.h"
#include "v2x/mapem.h"
#include "v2x/mapem_site.h"
#include "v2x/signal_receiver.h"
#include "v2x/transmitter.h"

namespace {

using namespace p2cws::v2x;
using namespace p2cws::v2x::testing;

std::vector<PerceivedObject> Crowd(int n, int64_t t) {
  std::vector<PerceivedObject> objs(n);
  for (int i = 0; i < n; ++i) {
    objs[i].id = static_cast<uint64_t>(i);
    objs[i].t_us = t;
    objs[i].position_m = {i * 1.5, -3.0 + i};
    objs[i].velocity_mps = {1.2, 0.3};
    objs[i].position_sigma_m = 0.2;
    objs[i].confidence = 0.8;
  }
  return objs;
}

void BM_GnParse(benchmark::State& state) {
  const std::vector<uint8_t> d = CamDatagram(KitchenSinkCam(kTestEpochUs), kTestEpochUs);
  for (auto _ : state) benchmark::DoNotOptimize(ParseGnBtp(d.data(), d.size()));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GnParse);

void BM_DecodeCamKitchenSink(benchmark::State& state) {
  const std::vector<uint8_t> pdu = EncodeCam(KitchenSinkCam(kTestEpochUs));
  for (auto _ : state) benchmark::DoNotOptimize(DecodeCam(pdu.data(), pdu.size()));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DecodeCamKitchenSink);

void BM_DecodeMapemSample(benchmark::State& state) {
  const std::vector<uint8_t> pdu = EncodeMapem(SampleIntersectionMapem());
  for (auto _ : state) benchmark::DoNotOptimize(DecodeMapem(pdu.data(), pdu.size()));
  state.SetItemsProcessed(state.iterations());
  state.counters["octets"] = static_cast<double>(pdu.size());
}
BENCHMARK(BM_DecodeMapemSample);

void BM_SpatemReceive(benchmark::State& state) {
  // Parse, decode, freshness, phase prediction and the per-group update of one SPATEM datagram.
  Spatem s = SampleSpatem();
  s.spat.intersections[0].moy.reset();
  const std::vector<uint8_t> d =
      BuildShbBtpB(GnConfig{}, {}, 1, kBtpPortSpatem, EncodeSpatem(s), kTrafficClassMapSpat, 1000);
  SignalReceiver rx;
  for (auto _ : state) benchmark::DoNotOptimize(rx.Receive(d.data(), d.size(), kTestEpochUs, 0));
  state.SetItemsProcessed(state.iterations());
  state.counters["octets"] = static_cast<double>(d.size());
}
BENCHMARK(BM_SpatemReceive);

void BM_SiteFromMapem(benchmark::State& state) {
  const Mapem m = SampleIntersectionMapem();
  for (auto _ : state) benchmark::DoNotOptimize(BuildSiteFromMapem(m, "bench"));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SiteFromMapem);

void BM_CamReceiver(benchmark::State& state) {
  // 100 cars driving east at 10 m/s, each sending 10 CAMs per second: 1000 CAMs/s, 20 s of
  // traffic replayed (a fresh receiver per replay, outside the timing).
  constexpr int kCars = 100, kCams = 20000;
  std::vector<std::vector<uint8_t>> d;
  const int64_t t0 = kTestEpochUs;
  for (int k = 0; k < kCams; ++k) {
    const int64_t g = t0 + k * 1000;
    const int car = k % kCars, step = k / kCars;
    d.push_back(CamDatagram(
        PassengerCarCam(car, g, 481372000 + car * 50, 115762000 + step * 135, 1000, 900), g));
  }
  auto rx = std::make_unique<CamReceiver>(CamReceiverConfig{}, TestSiteOrigin());
  size_t i = 0;
  int64_t accepted = 0, total = 0;
  for (auto _ : state) {
    if (i == d.size()) {
      state.PauseTiming();
      rx = std::make_unique<CamReceiver>(CamReceiverConfig{}, TestSiteOrigin());
      i = 0;
      state.ResumeTiming();
    }
    const auto r =
        rx->Receive(d[i].data(), d[i].size(), t0 + static_cast<int64_t>(i) * 1000 + 5000);
    accepted += r.report.has_value();
    ++total;
    ++i;
  }
  state.counters["accepted_fraction"] = static_cast<double>(accepted) / static_cast<double>(total);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CamReceiver);

void BM_EncodeCpm(benchmark::State& state) {
  CpmService svc(CpmServiceConfig{}, 77, RsuGeo(RsuReference{TestSiteOrigin(), {0, 0}, 520.0}));
  const std::vector<Cpm> cpms =
      svc.Tick(kTestEpochUs, Crowd(static_cast<int>(state.range(0)), kTestEpochUs));
  size_t bytes = 0;
  for (auto _ : state) {
    for (const Cpm& c : cpms) {
      const auto pdu = EncodeCpm(c);
      bytes = pdu.size();
      benchmark::DoNotOptimize(pdu);
    }
  }
  state.counters["bytes_last_segment"] = static_cast<double>(bytes);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EncodeCpm)->Arg(1)->Arg(24);

void BM_TransmitterTick(benchmark::State& state) {
  // One conflict and 10 pedestrians, ticks 100 ms apart: a DENM and a CPM per tick.
  V2xConfig cfg;
  cfg.reference.site_origin = TestSiteOrigin();
  V2xTransmitter tx(cfg);
  int64_t t = kTestEpochUs;
  HazardEvent e;
  e.conflict_id = 1;
  e.position_m = {2, 3};
  for (auto _ : state) {
    e.kind = t == kTestEpochUs ? HazardEvent::Kind::kNew : HazardEvent::Kind::kUpdate;
    e.t_us = t;
    benchmark::DoNotOptimize(tx.Tick(t, ClockStatus::kSynchronised, {e}, Crowd(10, t)));
    t += 100000;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TransmitterTick);

}  // namespace

BENCHMARK_MAIN();
