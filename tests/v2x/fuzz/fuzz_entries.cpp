#include "fuzz_entries.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "v2x/cam.h"
#include "v2x/cam_receiver.h"
#include "v2x/cpm.h"
#include "v2x/denm.h"
#include "v2x/geonet.h"
#include "v2x/mapem.h"
#include "v2x/mapem_site.h"
#include "v2x/signal_phase.h"

namespace p2cws::v2x::fuzz {

namespace {

void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz property violated: %s\n", what);
    std::abort();
  }
}

// decode(x) = m  =>  encode(m) = e, decode(e) = m', encode(m') = e.
template <typename Msg, typename Enc, typename Dec>
void RoundTripProperty(const uint8_t* data, size_t size, Enc enc, Dec dec, const char* name) {
  Msg m;
  try {
    m = dec(data, size);
  } catch (const UperError&) {
    return;  // rejected: fine
  }
  std::vector<uint8_t> e;
  try {
    e = enc(m);
  } catch (const core::Error&) {
    Check(false, name);  // a decoded message must be encodable
  }
  const Msg again = dec(e.data(), e.size());
  Check(enc(again) == e, name);
}

}  // namespace

void FuzzCamDecoder(const uint8_t* data, size_t size) {
  RoundTripProperty<Cam>(data, size, EncodeCam, DecodeCam, "CAM re-encodes identically");
}

void FuzzDenmCpmDecoders(const uint8_t* data, size_t size) {
  RoundTripProperty<Denm>(data, size, EncodeDenm, DecodeDenm, "DENM re-encodes identically");
  RoundTripProperty<Cpm>(data, size, EncodeCpm, DecodeCpm, "CPM re-encodes identically");
}

void FuzzMapemSpatemDecoders(const uint8_t* data, size_t size) {
  RoundTripProperty<Mapem>(data, size, EncodeMapem, DecodeMapem, "MAPEM re-encodes identically");
  RoundTripProperty<Spatem>(data, size, EncodeSpatem, DecodeSpatem,
                            "SPATEM re-encodes identically");
  try {
    const Mapem m = DecodeMapem(data, size);
    try {
      const SiteFromMapem s = BuildSiteFromMapem(m, "fuzz");
      for (const SiteLaneFromMapem& l : s.lanes) {
        Check(l.centerline_m.size() >= 2, "a site lane has two points");
        for (const cv::Point2d& p : l.centerline_m) {
          Check(std::isfinite(p.x) && std::isfinite(p.y), "finite lane points");
        }
      }
    } catch (const core::Error&) {
    }
  } catch (const UperError&) {
  }
  try {
    const Spatem s = DecodeSpatem(data, size);
    for (const SignalGroupState& g : PredictSignalPhases(s.spat, 1700000000000000, 0.0)) {
      Check(!g.min_end_s || std::abs(*g.min_end_s) <= 1800.0, "phase end within half an hour");
    }
  } catch (const UperError&) {
  }
}

void FuzzGnBtp(const uint8_t* data, size_t size) {
  for (int framing = 0; framing < 2; ++framing) {
    try {
      const GnBtpPacket p = framing == 0 ? ParseGnBtp(data, size) : ParseEthernetGnBtp(data, size);
      Check(p.payload >= data && p.payload + p.payload_size == data + size,
            "payload ends exactly at the end of the buffer");
      Check(p.gn_version == 1, "only version 1 parses");
    } catch (const GnError&) {
    }
  }
}

void FuzzCamReceiver(const uint8_t* data, size_t size) {
  // One receiver across inputs, like the service: state (stations, buckets) must stay sane.
  static CamReceiver rx(CamReceiverConfig{}, core::GeoPosition{48.137154, 11.576124, 520.0});
  // The clock walks 10 ms per input and jumps back every second, so seeds stamped in that
  // second stay fresh and the receiver also sees time going backwards.
  static int64_t counter = 0;
  const int64_t now = 1700000000000000 + (counter++ % 100) * 10000;
  const CamReceiver::Result r = rx.Receive(data, size, now);
  Check(r.report.has_value() == (r.reason == CamRejectReason::kNone), "report xor reason");
  if (r.report) {
    const VehicleReport& v = *r.report;
    Check(std::isfinite(v.position_m.x) && std::isfinite(v.position_m.y), "finite position");
    Check(std::hypot(v.position_m.x, v.position_m.y) <= 1000.0 + 1e-6, "within max distance");
    Check(!(v.speed_mps > 70.0), "speed within the cap");
    Check(std::llabs(v.t_us - now) <= 2001000, "fresh");
  }
  const CamReceiverStats& s = rx.stats();
  Check(s.accepted + s.rejected_total() == s.received, "every datagram counted once");
  if (s.received % 1000 == 0) rx.Expire(now);
  Check(rx.Active().size() <= 256, "station table bounded");
}

}  // namespace p2cws::v2x::fuzz
