// Writes the seed corpus of the fuzz targets (tests/v2x/fuzz/corpus/<target>/): valid messages
// of every shape P2CWS encodes, so the fuzzers start deep inside the decoders. Run once after a
// codec change and commit the result:
//   cmake --build build --target v2x_make_fuzz_corpus
//   build/tests/v2x/v2x_make_fuzz_corpus tests/v2x/fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mapem_samples.h"
#include "v2x/cpm.h"
#include "v2x/denm.h"
#include "v2x/mapem.h"
#include "v2x/transmitter.h"
#include "v2x_samples.h"

using namespace p2cws::v2x;
using namespace p2cws::v2x::testing;

namespace {

std::string g_root;

void Put(const std::string& target, const std::string& name, const std::vector<uint8_t>& bytes) {
  const std::string dir = g_root + "/" + target;
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/" + name, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

std::vector<Cam> Cams(int64_t t) {
  std::vector<Cam> cams;
  cams.push_back(PassengerCarCam(1, t, 481372000, 115762000, 1389, 900));
  cams.push_back(KitchenSinkCam(t));
  for (int kind = 0; kind <= 6; ++kind) {
    Cam c = KitchenSinkCam(t);
    c.special_vehicle->kind = static_cast<SpecialVehicleContainer::Kind>(kind);
    c.special_vehicle->pt_activation_type = 1;
    c.special_vehicle->pt_activation_data = {1, 2, 3};
    ClosedLanes lanes;
    lanes.inner_hard_shoulder_status = 0;
    lanes.driving_lane_status = std::vector<bool>{true, false};
    c.special_vehicle->closed_lanes = lanes;
    c.special_vehicle->traffic_rule = 1;
    c.special_vehicle->speed_limit_kmh = 50;
    c.special_vehicle->roadworks_sub_cause_code = 1;
    cams.push_back(c);
  }
  Cam rsu = PassengerCarCam(2, t, 481372000, 115762000, 0, 0);
  rsu.vehicle_hf.reset();
  RsuContainerHighFrequency hf;
  for (int i = 0; i < 3; ++i) {
    ProtectedCommunicationZone z;
    z.zone_type = i % 2;
    z.expiry_time = 627084805000;
    z.latitude = 481000000;
    z.longitude = 115000000;
    z.radius_m = i == 2 ? 300 : 20;
    z.zone_id = 5;
    hf.protected_zones.push_back(z);
  }
  rsu.rsu_hf = hf;
  cams.push_back(rsu);
  Cam long_history = KitchenSinkCam(t);
  long_history.low_frequency->path_history.assign(40, PathPoint{-5, 7, 1, 3});
  cams.push_back(long_history);
  return cams;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  g_root = argv[1];
  const int64_t t = kTestEpochUs;  // the fuzz receiver's clock starts here
  const std::vector<Cam> cams = Cams(t);
  for (size_t i = 0; i < cams.size(); ++i) {
    const std::string n = "cam_" + std::to_string(i);
    Put("cam_decoder", n, EncodeCam(cams[i]));
    Put("cam_receiver", n, CamDatagram(cams[i], t));
    Put("gn_btp", n, CamDatagram(cams[i], t));
  }
  // A moving car's successive CAMs, so the receiver's per-station checks are reached.
  for (int k = 0; k < 5; ++k) {
    const int64_t g = t + k * 100000;
    Put("cam_receiver", "drive_" + std::to_string(k),
        CamDatagram(PassengerCarCam(9, g, 481372000 + 10 * k, 115762000, 1000, 0), g));
  }
  // What the transmitter sends for a short conflict with pedestrians around.
  V2xConfig cfg;
  cfg.station_id = 77;
  cfg.reference.site_origin = TestSiteOrigin();
  cfg.cpm.sensor.position_m = cv::Point2d(3, 4);
  cfg.cpm.intersection_id = 5;
  V2xTransmitter tx(cfg);
  int n = 0;
  for (int k = 0; k < 12; ++k) {
    const int64_t now = t + k * 100000;
    HazardEvent e;
    e.conflict_id = 1;
    e.kind = k == 0    ? HazardEvent::Kind::kNew
             : k == 10 ? HazardEvent::Kind::kCancel
                       : HazardEvent::Kind::kUpdate;
    e.t_us = now;
    e.position_m = {3, 4};
    e.pedestrian_speed_mps = 1.2;
    e.pedestrian_heading_deg = 10;
    PerceivedObject p;
    p.id = 5;
    p.t_us = now;
    p.position_m = {1.0 * k, 2};
    p.velocity_mps = {1, 0};
    PerceivedObject v = p;
    v.id = 6;
    v.object_class = PerceivedObject::Class::kVehicle;
    v.length_m = 4;
    v.width_m = 2;
    for (const OutgoingMessage& m : tx.Tick(now, ClockStatus::kSynchronised, {e}, {p, v})) {
      const std::string name =
          std::string(m.kind == OutgoingMessage::Kind::kDenm ? "denm_" : "cpm_") +
          std::to_string(n++);
      Put("gn_btp", name, m.gn_packet);
      Put("gn_btp", name + "_eth", WrapEthernet(cfg.gn, m.gn_packet));
      const GnBtpPacket pkt = ParseGnBtp(m.gn_packet.data(), m.gn_packet.size());
      Put("denm_cpm", name, std::vector<uint8_t>(pkt.payload, pkt.payload + pkt.payload_size));
    }
  }
  // MAPEM / SPATEM: the samples, the smallest ones, and every optional component we model.
  std::vector<std::vector<uint8_t>> maps;
  maps.push_back(EncodeMapem(SampleIntersectionMapem()));
  maps.push_back(EncodeMapem(EveryComponentMapem()));
  Mapem bare;
  maps.push_back(EncodeMapem(bare));
  std::vector<std::vector<uint8_t>> spats;
  spats.push_back(EncodeSpatem(SampleSpatem()));
  spats.push_back(EncodeSpatem(EveryComponentSpatem()));
  for (size_t i = 0; i < maps.size(); ++i) {
    Put("mapem_spatem", "mapem_" + std::to_string(i), maps[i]);
    Put("gn_btp", "mapem_" + std::to_string(i),
        BuildShbBtpB(cfg.gn, {}, 627084805000, kBtpPortMapem, maps[i], kTrafficClassMapSpat, 1000));
  }
  spats.push_back(SpatemWithExtrasPdu());  // regional extensions, advisory speed, assist
  for (size_t i = 0; i < spats.size(); ++i) {
    Put("mapem_spatem", "spatem_" + std::to_string(i), spats[i]);
    Put("gn_btp", "spatem_" + std::to_string(i),
        BuildShbBtpB(cfg.gn, {}, 627084805000, kBtpPortSpatem, spats[i], kTrafficClassMapSpat,
                     1000));
  }
  std::printf("corpus written to %s\n", g_root.c_str());
  return 0;
}
