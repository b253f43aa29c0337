// Camera/OBU vehicle fusion: gate, nearest-first greedy pairing, what each side contributes.
#include <gtest/gtest.h>

#include "service/fusion.h"

namespace p2cws::service {
namespace {

VehicleObject Cam(int id, double x, double y) {
  VehicleObject v;
  v.id = "cam-" + std::to_string(id);
  v.source = "camera";
  v.cls = core::ObjectClass::kBus;
  v.camera_track_id = id;
  v.position_m = {x, y};
  return v;
}

io::VehicleReport Obu(const std::string& id, double x, double y, double speed = 10) {
  io::VehicleReport r;
  r.id = id;
  r.position_m = {x, y};
  r.speed_mps = speed;
  r.heading_compass_deg = 90;
  return r;
}

TEST(Fusion, NearestPairsWithinTheGate) {
  // cam-1 at (0,0), cam-2 at (4,0); obu a at (1,0) (1 m from cam-1, 3 m from cam-2),
  // obu b at (3.5,0) (0.5 m from cam-2), obu c at (20,0) (far from both).
  const auto out = FuseVehicles({Cam(1, 0, 0), Cam(2, 4, 0)},
                                {Obu("a", 1, 0), Obu("b", 3.5, 0), Obu("c", 20, 0)}, 3.0);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].id, "obu-a");
  EXPECT_EQ(out[0].source, "fused");
  EXPECT_EQ(out[0].camera_track_id, 1);
  EXPECT_EQ(out[0].cls, core::ObjectClass::kBus);  // class from the camera
  EXPECT_DOUBLE_EQ(out[0].position_m.x, 1);        // position, speed, heading from the OBU
  EXPECT_DOUBLE_EQ(out[0].speed_mps, 10);
  EXPECT_EQ(out[1].id, "obu-b");
  EXPECT_EQ(out[1].camera_track_id, 2);
  EXPECT_EQ(out[2].id, "obu-c");
  EXPECT_EQ(out[2].source, "obu");
  EXPECT_EQ(out[2].camera_track_id, -1);
}

TEST(Fusion, GreedyByDistanceNotByOrder) {
  // obu a is 2 m from cam-1 but 1 m from cam-2: it goes to cam-2; cam-1 stays camera-only.
  const auto out = FuseVehicles({Cam(1, 0, 0), Cam(2, 3, 0)}, {Obu("a", 2, 0)}, 3.0);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].id, "cam-1");
  EXPECT_EQ(out[0].source, "camera");
  EXPECT_EQ(out[1].id, "obu-a");
  EXPECT_EQ(out[1].camera_track_id, 2);
}

TEST(Fusion, OutsideTheGateOrWithoutGroundPositionNothingFuses) {
  VehicleObject unknown = Cam(3, 0, 0);
  unknown.position_m = {kUnknown, kUnknown};
  const auto out = FuseVehicles({Cam(1, 0, 0), unknown}, {Obu("a", 3.01, 0)}, 3.0);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].source, "camera");
  EXPECT_EQ(out[1].source, "camera");
  EXPECT_EQ(out[2].source, "obu");
}

}  // namespace
}  // namespace p2cws::service
