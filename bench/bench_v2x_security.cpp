// Signed V2X (v2x/security, docs/V2X.md "Security"): the cost per message of signing and
// verifying (ECDSA P-256 / SHA-256 with OpenSSL's libcrypto) and of the COER parsers, and one
// transmitter tick at the service's load (5 conflicts' DENMs + a CPM of 10 objects every 100 ms)
// signed against unsigned: the CPU the service spends is 10 x the tick time per second.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "../tests/v2x/v2x_samples.h"
#include "v2x/security/pki.h"
#include "v2x/security/secured.h"
#include "v2x/transmitter.h"

namespace {

using namespace p2cws::v2x;
using namespace p2cws::v2x::testing;

std::shared_ptr<const sec::Credentials> Pki() {
  static std::shared_ptr<const sec::Credentials> cred = [] {
    sec::TestPkiOptions o;
    o.out_dir = (std::filesystem::temp_directory_path() / "p2cws_bench_pki").string();
    o.now_utc_us = kTestEpochUs - 3600000000LL;
    sec::CreateTestPki(o);
    return std::make_shared<const sec::Credentials>(
        sec::Credentials::Load(sec::SecurityFilesInDir(o.out_dir), kTestEpochUs));
  }();
  return cred;
}

std::vector<uint8_t> Plain(uint16_t port, size_t message_bytes) {
  GnConfig gn;
  GnPositionVector pv{481371540, 115761240, true, 0, 0};
  return BuildShbBtpB(gn, pv, 1000, port, std::vector<uint8_t>(message_bytes, 0x5A), 2, 1000);
}

void BM_SignCpmDigest(benchmark::State& state) {
  sec::Its1609Signer signer(Pki(), {});
  const auto p = Plain(kBtpPortCpm, 200);
  int64_t t = kTestEpochUs;
  signer.Secure(PacketSigner::Message::kCpm, t, p);  // the certificate one
  for (auto _ : state) {
    t += 1000;  // 1 ms apart: digest every time
    benchmark::DoNotOptimize(signer.Secure(PacketSigner::Message::kCpm, t, p));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SignCpmDigest);

void BM_SignDenmCertificate(benchmark::State& state) {
  sec::Its1609Signer signer(Pki(), {520.0, 1000000, true});
  const auto p = Plain(kBtpPortDenm, 80);
  size_t bytes = 0;
  for (auto _ : state) {
    const auto s = signer.Secure(PacketSigner::Message::kDenm, kTestEpochUs, p);
    bytes = s.size();
    benchmark::DoNotOptimize(s);
  }
  state.counters["bytes_added"] = static_cast<double>(bytes - p.size());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SignDenmCertificate);

// Received CAMs: digest-signed, certificate already learnt (the common case: one ECDSA verify).
void BM_VerifyCamDigest(benchmark::State& state) {
  sec::Its1609Signer signer(Pki(), {});
  const auto p = Plain(kBtpPortCam, 60);
  const auto first = signer.Secure(PacketSigner::Message::kCam, kTestEpochUs, p);
  const auto digest = signer.Secure(PacketSigner::Message::kCam, kTestEpochUs + 100000, p);
  sec::SecuredReceiver rx(Pki()->trust, {});
  rx.Receive(first.data(), first.size(), kTestEpochUs);
  for (auto _ : state) {
    const auto r = rx.Receive(digest.data(), digest.size(), kTestEpochUs);
    if (r.reject != sec::SecurityReject::kNone) state.SkipWithError("rejected");
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_VerifyCamDigest);

// A station's first CAM: the certificate's chain (one ECDSA verify) and the message (another).
void BM_VerifyCamNewCertificate(benchmark::State& state) {
  sec::Its1609Signer signer(Pki(), {});
  const auto first =
      signer.Secure(PacketSigner::Message::kCam, kTestEpochUs, Plain(kBtpPortCam, 60));
  for (auto _ : state) {
    state.PauseTiming();
    sec::SecuredReceiver rx(Pki()->trust, {});
    state.ResumeTiming();
    const auto r = rx.Receive(first.data(), first.size(), kTestEpochUs);
    if (r.reject != sec::SecurityReject::kNone) state.SkipWithError("rejected");
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_VerifyCamNewCertificate);

void BM_ParseCertificate(benchmark::State& state) {
  const std::vector<uint8_t> enc = Pki()->at.encoding;
  for (auto _ : state) benchmark::DoNotOptimize(sec::ParseCertificate(enc));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ParseCertificate);

// 5 active conflicts (a DENM each per 100 ms) and 10 perceived objects (a CPM per 100 ms).
void BM_TransmitterTick5Conflicts(benchmark::State& state) {
  V2xConfig cfg;
  cfg.reference.site_origin = TestSiteOrigin();
  if (state.range(0)) cfg.signer = std::make_shared<sec::Its1609Signer>(Pki(), sec::SignerConfig{});
  V2xTransmitter tx(cfg);
  int64_t t = kTestEpochUs;
  std::vector<PerceivedObject> objs(10);
  size_t sent = 0;
  for (auto _ : state) {
    std::vector<HazardEvent> events(5);
    for (int i = 0; i < 5; ++i) {
      events[i].conflict_id = static_cast<uint64_t>(i) + 1;
      events[i].kind = t == kTestEpochUs ? HazardEvent::Kind::kNew : HazardEvent::Kind::kUpdate;
      events[i].t_us = t;
      events[i].position_m = {2.0 * i, 3};
    }
    for (int i = 0; i < 10; ++i) {
      objs[i].id = static_cast<uint64_t>(i);
      objs[i].t_us = t;
      objs[i].position_m = {i * 1.5, -3.0 + i};
      objs[i].velocity_mps = {1.2, 0.3};
    }
    const auto out = tx.Tick(t, ClockStatus::kSynchronised, events, objs);
    sent += out.size();
    t += 100000;
  }
  state.counters["messages_per_tick"] =
      static_cast<double>(sent) / static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TransmitterTick5Conflicts)->Arg(0)->Arg(1)->ArgName("signed");

}  // namespace

BENCHMARK_MAIN();
