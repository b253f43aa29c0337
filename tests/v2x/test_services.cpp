// DENM and CPM policies on a simulated clock, and the transmitter around them: repetition,
// actionIDs, validity, termination, expiry, clock refusal; CPM cadence, per-object inclusion
// intervals, stable ids, segmentation. Outputs are decoded from the datagrams where it matters.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <map>

#include "v2x/transmitter.h"
#include "v2x_samples.h"

namespace p2cws::v2x {
namespace {

using testing::kTestEpochUs;
using testing::TestSiteOrigin;

constexpr int64_t kMs = 1000;

RsuGeo TestGeo() {
  RsuReference ref;
  ref.site_origin = TestSiteOrigin();
  return RsuGeo(ref);
}

HazardEvent Event(uint64_t id, HazardEvent::Kind kind, int64_t t, HazardLevel level) {
  HazardEvent e;
  e.conflict_id = id;
  e.kind = kind;
  e.t_us = t;
  e.position_m = {10, 20};
  e.level = level;
  return e;
}

PerceivedObject Walker(uint64_t id, int64_t t, double x) {
  PerceivedObject o;
  o.id = id;
  o.object_class = PerceivedObject::Class::kPedestrian;
  o.t_us = t;
  o.position_m = {x, 3};
  o.velocity_mps = {1.4, 0};
  return o;
}

PerceivedObject Car(uint64_t id, int64_t t, double x, double speed) {
  PerceivedObject o;
  o.id = id;
  o.object_class = PerceivedObject::Class::kVehicle;
  o.t_us = t;
  o.position_m = {x, -2};
  o.velocity_mps = {speed, 0};
  o.length_m = 4.5;
  o.width_m = 1.8;
  return o;
}

TEST(DenmService, RepeatsEvery100msOnOneActionIdThenTerminates) {
  DenmService denm(DenmServiceConfig{}, 77, TestGeo());
  const int64_t t0 = kTestEpochUs;
  std::vector<int64_t> sent_at, term_at;
  std::vector<int64_t> reference_times;
  // Engine events at 10 Hz (at t0 + 100k + 3 ms), ticks every 10 ms, cancel at t0 + 1000 ms.
  for (int64_t t = t0; t <= t0 + 2000 * kMs; t += 10 * kMs) {
    std::vector<HazardEvent> ev;
    const int64_t rel = (t - t0) / kMs;
    if (rel == 0) ev.push_back(Event(5, HazardEvent::Kind::kNew, t, HazardLevel::kWarning));
    if (rel > 0 && rel < 1000 && rel % 100 == 30) {
      ev.push_back(Event(5, HazardEvent::Kind::kUpdate, t - 10 * kMs, HazardLevel::kWarning));
    }
    if (rel == 1000) ev.push_back(Event(5, HazardEvent::Kind::kCancel, t, HazardLevel::kWarning));
    for (const DenmOut& d : denm.Tick(t, ev)) {
      EXPECT_EQ(d.conflict_id, 5u);
      EXPECT_EQ(d.denm.action_id.originating_station_id, 77u);
      EXPECT_EQ(d.denm.action_id.sequence_number, 0);
      EXPECT_EQ(d.denm.validity_duration_s, 2);
      EXPECT_EQ(*d.denm.transmission_interval_ms, 100);
      EXPECT_EQ(d.denm.station_type, kStationRoadSideUnit);
      EXPECT_LE(d.denm.detection_time, d.denm.reference_time);
      if (d.denm.termination) {
        EXPECT_FALSE(d.denm.situation.has_value());
        term_at.push_back((t - t0) / kMs);
      } else {
        ASSERT_TRUE(d.denm.situation.has_value());
        EXPECT_EQ(d.denm.situation->event_type.cause, 97);
        EXPECT_EQ(d.denm.situation->event_type.sub_cause, 4);
        sent_at.push_back((t - t0) / kMs);
        reference_times.push_back(d.denm.reference_time);
      }
    }
  }
  EXPECT_EQ(sent_at, (std::vector<int64_t>{0, 100, 200, 300, 400, 500, 600, 700, 800, 900}));
  EXPECT_EQ(term_at, (std::vector<int64_t>{1000, 1100, 1200, 1300}));
  // Each update (at 30, 130, ... ms) moved referenceTime to the tick that applied it; the
  // repetitions carry the latest.
  const int64_t its0 = TimestampItsFromUtcUs(t0);
  EXPECT_EQ(reference_times[0], its0);
  EXPECT_EQ(reference_times[1], its0 + 30);
  EXPECT_EQ(reference_times[2], its0 + 130);
  EXPECT_EQ(reference_times[9], its0 + 830);
  EXPECT_EQ(denm.stats().created, 1);
  EXPECT_EQ(denm.stats().terminations, 1);
  EXPECT_EQ(denm.active(), 0u);
}

TEST(DenmService, NewConflictsGetNewSequenceNumbersAndSilentOnesExpire) {
  DenmServiceConfig cfg;
  cfg.first_sequence_number = 65535;  // wraps to 0 for the second conflict
  DenmService denm(cfg, 77, TestGeo());
  const int64_t t0 = kTestEpochUs;
  int sends_a = 0, sends_b = 0;
  for (int64_t t = t0; t <= t0 + 3000 * kMs; t += 50 * kMs) {
    std::vector<HazardEvent> ev;
    if (t == t0) ev.push_back(Event(1, HazardEvent::Kind::kNew, t, HazardLevel::kImminent));
    if (t == t0 + 100 * kMs)
      ev.push_back(Event(2, HazardEvent::Kind::kNew, t, HazardLevel::kWarning));
    for (const DenmOut& d : denm.Tick(t, ev)) {
      if (d.conflict_id == 1) {
        EXPECT_EQ(d.denm.action_id.sequence_number, 65535);
        ++sends_a;
      } else {
        EXPECT_EQ(d.denm.action_id.sequence_number, 0);
        ++sends_b;
      }
    }
  }
  // No updates: each conflict is repeated until detectionTime + 2 s, i.e. 20 times.
  EXPECT_EQ(sends_a, 20);
  EXPECT_EQ(sends_b, 20);
  EXPECT_EQ(denm.stats().expired, 2);
  EXPECT_EQ(denm.active(), 0u);
}

TEST(DenmService, AdvisoriesWaitEscalationsGoAtOnceUnknownCancelsAreCounted) {
  DenmService denm(DenmServiceConfig{}, 77, TestGeo());
  const int64_t t0 = kTestEpochUs;
  EXPECT_TRUE(
      denm.Tick(t0, {Event(3, HazardEvent::Kind::kNew, t0, HazardLevel::kAdvisory)}).empty());
  EXPECT_TRUE(denm.Tick(t0 + 100 * kMs, {}).empty());
  // Reaches warning: announced at once with the first sequence number.
  auto out =
      denm.Tick(t0 + 150 * kMs,
                {Event(3, HazardEvent::Kind::kUpdate, t0 + 150 * kMs, HazardLevel::kWarning)});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].denm.action_id.sequence_number, 0);
  // 20 ms later it becomes imminent: sent at once, off the 100 ms cadence.
  out = denm.Tick(t0 + 170 * kMs,
                  {Event(3, HazardEvent::Kind::kUpdate, t0 + 170 * kMs, HazardLevel::kImminent)});
  EXPECT_EQ(out.size(), 1u);
  EXPECT_TRUE(denm.Tick(t0 + 200 * kMs, {}).empty());  // next slot is 170 + 100
  EXPECT_EQ(denm.Tick(t0 + 270 * kMs, {}).size(), 1u);
  denm.Tick(t0 + 280 * kMs, {Event(99, HazardEvent::Kind::kCancel, t0, HazardLevel::kWarning)});
  EXPECT_EQ(denm.stats().unknown_cancels, 1);
  EXPECT_EQ(denm.stats().below_level, 1);
}

TEST(DenmService, EventsWithoutAPositionAreCountedNotSent) {
  DenmService denm(DenmServiceConfig{}, 77, TestGeo());
  HazardEvent e = Event(1, HazardEvent::Kind::kNew, kTestEpochUs, HazardLevel::kImminent);
  e.position_m.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(denm.Tick(kTestEpochUs, {e}).empty());
  EXPECT_EQ(denm.stats().invalid_events, 1);
  // An event stamped before 2004 (an unset engine clock) is taken as detected now.
  e = Event(2, HazardEvent::Kind::kNew, 0, HazardLevel::kImminent);
  const auto out = denm.Tick(kTestEpochUs, {e});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].denm.detection_time, TimestampItsFromUtcUs(kTestEpochUs));
}

TEST(CpmService, InvalidAndDuplicateObjectsAreCounted) {
  CpmService cpm(CpmServiceConfig{}, 77, TestGeo());
  PerceivedObject bad = Walker(1, kTestEpochUs, 0);
  bad.velocity_mps.y = std::numeric_limits<double>::infinity();
  const auto out =
      cpm.Tick(kTestEpochUs, {bad, Walker(2, kTestEpochUs, 1), Walker(2, kTestEpochUs, 9)});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].perceived_objects.size(), 1u);
  EXPECT_EQ(out[0].number_of_perceived_objects, 1);
  EXPECT_EQ(cpm.stats().objects_invalid, 2);
}

TEST(CpmService, TenHertzWhilePedestriansArePresentEachAtLeastEvery500ms) {
  CpmService cpm(CpmServiceConfig{}, 77, TestGeo());
  const int64_t t0 = kTestEpochUs;
  std::vector<int64_t> cpm_at, walker_at, sensor_at;
  for (int k = 0; k < 30; ++k) {
    const int64_t t = t0 + k * 100 * kMs;
    for (const Cpm& c : cpm.Tick(t, {Walker(42, t - 20 * kMs, -5 + 0.14 * k)})) {
      cpm_at.push_back(k * 100);
      EXPECT_EQ(c.number_of_perceived_objects, 1);
      if (!c.sensors.empty()) sensor_at.push_back(k * 100);
      for (const CpmPerceivedObject& o : c.perceived_objects) {
        EXPECT_EQ(o.object_id, 0);
        EXPECT_EQ(o.time_of_measurement_ms, 20);
        EXPECT_EQ(o.classification[0].kind, ObjectClass::kPerson);
        EXPECT_EQ(o.classification[0].subclass_type, kPersonSubclassPedestrian);
        EXPECT_EQ(o.x_speed.value, 140);
        walker_at.push_back(k * 100);
      }
    }
  }
  EXPECT_EQ(cpm_at.size(), 30u);  // one per 100 ms tick
  EXPECT_EQ(walker_at, (std::vector<int64_t>{0, 500, 1000, 1500, 2000, 2500}));
  EXPECT_EQ(sensor_at, (std::vector<int64_t>{0, 1000, 2000}));
  // Nobody there: no CPM.
  EXPECT_TRUE(cpm.Tick(t0 + 3000 * kMs, {}).empty());
}

TEST(CpmService, JitteryTicksStillKeepThe500msBound) {
  CpmService cpm(CpmServiceConfig{}, 77, TestGeo());
  const int64_t t0 = kTestEpochUs;
  std::map<int, int64_t> last;
  int64_t worst = 0;
  for (int k = 0; k < 60; ++k) {
    const int64_t t = t0 + k * 100 * kMs + (k % 3) * 7 * kMs;  // 0, +7, +14 ms jitter
    for (const Cpm& c : cpm.Tick(t, {Walker(1, t, 0), Walker(2, t, 5)})) {
      for (const CpmPerceivedObject& o : c.perceived_objects) {
        if (last.count(o.object_id)) worst = std::max(worst, t - last[o.object_id]);
        last[o.object_id] = t;
      }
    }
  }
  EXPECT_GT(worst, 0);
  EXPECT_LE(worst, 500 * kMs);
}

TEST(CpmService, VehiclesOnChangeOrEverySecondNoPersonsNoCpm) {
  CpmService cpm(CpmServiceConfig{}, 77, TestGeo());
  const int64_t t0 = kTestEpochUs;
  // Only a car: nothing is sent.
  EXPECT_TRUE(cpm.Tick(t0, {Car(9, t0, -30, 10)}).empty());
  // A car at 10 m/s next to a pedestrian: the car is re-included each time it has moved > 4 m
  // (every 500 ms) - and a parked car only every second.
  std::vector<int64_t> moving_at, parked_at;
  for (int k = 1; k <= 25; ++k) {
    const int64_t t = t0 + k * 100 * kMs;
    const std::vector<PerceivedObject> objs = {Walker(1, t, 0), Car(9, t, -30 + k, 10),
                                               Car(10, t, 20, 0)};
    for (const Cpm& c : cpm.Tick(t, objs)) {
      EXPECT_EQ(c.number_of_perceived_objects, 3);
      for (const CpmPerceivedObject& o : c.perceived_objects) {
        const auto id9 = cpm.CpmIdOf(9), id10 = cpm.CpmIdOf(10);
        if (o.object_id == *id9) moving_at.push_back(k * 100);
        if (o.object_id == *id10) parked_at.push_back(k * 100);
      }
    }
  }
  // Car 9 was first seen at t0 (no CPM then): first included at 100 ms, then every 5 m.
  EXPECT_EQ(moving_at, (std::vector<int64_t>{100, 600, 1100, 1600, 2100}));
  // Parked car 10: first at 100 ms, then when the next CPM would exceed 1 s.
  EXPECT_EQ(parked_at, (std::vector<int64_t>{100, 1100, 2100}));
}

TEST(CpmService, StableRoundRobinIdsAndSegmentation) {
  CpmServiceConfig cfg;
  cfg.max_objects_per_message = 24;
  CpmService cpm(cfg, 77, TestGeo());
  const int64_t t0 = kTestEpochUs;
  std::vector<PerceivedObject> crowd;
  crowd.reserve(crowd.size() + 30);
  for (int i = 0; i < 30; ++i) crowd.push_back(Walker(1000 + i, t0, i));
  const std::vector<Cpm> first = cpm.Tick(t0, crowd);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(*first[0].total_segments, 2);
  EXPECT_EQ(*first[0].this_segment, 1);
  EXPECT_EQ(*first[1].this_segment, 2);
  EXPECT_EQ(first[0].perceived_objects.size(), 24u);
  EXPECT_EQ(first[1].perceived_objects.size(), 6u);
  EXPECT_FALSE(first[0].sensors.empty());
  EXPECT_TRUE(first[1].sensors.empty());
  EXPECT_EQ(first[1].number_of_perceived_objects, 30);
  EXPECT_EQ(*cpm.CpmIdOf(1000), 0);
  EXPECT_EQ(*cpm.CpmIdOf(1029), 29);
  // Tracker 1000 leaves; after forget_after_ms its id is released but not reused at once:
  // a newcomer gets the next id round robin (30), not 0.
  std::vector<PerceivedObject> later(crowd.begin() + 1, crowd.end());
  for (int k = 1; k <= 12; ++k) cpm.Tick(t0 + k * 100 * kMs, later);
  EXPECT_FALSE(cpm.CpmIdOf(1000).has_value());
  later.push_back(Walker(2000, t0 + 1300 * kMs, 50));
  cpm.Tick(t0 + 1300 * kMs, later);
  EXPECT_EQ(*cpm.CpmIdOf(2000), 30);
  EXPECT_EQ(*cpm.CpmIdOf(1029), 29);  // the others keep theirs
}

TEST(CpmService, StaleMeasurementsAreLeftOut) {
  CpmService cpm(CpmServiceConfig{}, 77, TestGeo());
  const int64_t t0 = kTestEpochUs;
  const auto out = cpm.Tick(t0, {Walker(1, t0 - 2000 * kMs, 0), Walker(2, t0, 1)});
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].perceived_objects.size(), 1u);
  EXPECT_EQ(cpm.stats().objects_stale, 1);
}

V2xConfig TestConfig() {
  V2xConfig cfg;
  cfg.station_id = 77;
  cfg.reference.site_origin = TestSiteOrigin();
  return cfg;
}

TEST(V2xTransmitter, DatagramsDecodeToWhatThePolicyDecided) {
  V2xTransmitter tx(TestConfig());
  const int64_t t0 = kTestEpochUs;
  const auto out =
      tx.Tick(t0, ClockStatus::kSynchronised,
              {Event(8, HazardEvent::Kind::kNew, t0, HazardLevel::kWarning)}, {Walker(1, t0, 0)});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].kind, OutgoingMessage::Kind::kDenm);
  EXPECT_EQ(out[1].kind, OutgoingMessage::Kind::kCpm);
  const GnBtpPacket d = ParseGnBtp(out[0].gn_packet.data(), out[0].gn_packet.size());
  EXPECT_EQ(d.destination_port, kBtpPortDenm);
  EXPECT_EQ(d.traffic_class, kTrafficClassDenm);
  EXPECT_EQ(d.lifetime_ms, 2000);
  EXPECT_EQ(d.tst_ms, GnTimestamp(TimestampItsFromUtcUs(t0)));
  const Denm denm = DecodeDenm(d.payload, d.payload_size);
  EXPECT_EQ(denm.header.station_id, 77u);
  EXPECT_EQ(denm.situation->event_type.cause, kCauseCollisionRisk);
  // Event position 10 m east, 20 m north of the site origin, to the wire's 1e-7 degree.
  const core::GeoPosition g = core::LocalTangentPlane(TestSiteOrigin()).ToGeo({10, 20});
  EXPECT_NEAR(denm.event_position.latitude, g.lat_deg * 1e7, 0.5);
  EXPECT_NEAR(denm.event_position.longitude, g.lon_deg * 1e7, 0.5);
  const GnBtpPacket c = ParseGnBtp(out[1].gn_packet.data(), out[1].gn_packet.size());
  EXPECT_EQ(c.destination_port, kBtpPortCpm);
  const Cpm cpm = DecodeCpm(c.payload, c.payload_size);
  EXPECT_EQ(cpm.generation_delta_time, GenerationDeltaTime(TimestampItsFromUtcUs(t0)));
  ASSERT_EQ(cpm.perceived_objects.size(), 1u);
  EXPECT_EQ(tx.stats().denm_sent, 1);
  EXPECT_EQ(tx.stats().cpm_sent, 1);
}

TEST(V2xTransmitter, RefusesToSendWithoutASynchronisedClock) {
  V2xTransmitter tx(TestConfig());
  const int64_t t0 = kTestEpochUs;
  EXPECT_TRUE(tx.Tick(t0, ClockStatus::kUnsynchronised,
                      {Event(8, HazardEvent::Kind::kNew, t0, HazardLevel::kWarning)},
                      {Walker(1, t0, 0)})
                  .empty());
  EXPECT_EQ(tx.stats().suppressed_unsynchronised, 2);
  // Synchronised again: the conflict continues on its actionID.
  const auto out =
      tx.Tick(t0 + 100 * kMs, ClockStatus::kSynchronised, {}, {Walker(1, t0 + 100 * kMs, 0)});
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out[0].kind, OutgoingMessage::Kind::kDenm);
  EXPECT_EQ(out[0].action_id.sequence_number, 0);
  // An unset clock (1970) is counted, never thrown.
  EXPECT_TRUE(tx.Tick(5 * kMs, ClockStatus::kSynchronised, {}, {}).empty());
  EXPECT_EQ(tx.stats().invalid_time, 1);
}

TEST(V2xTransmitter, BadConfigurationIsRefused) {
  V2xConfig cfg = TestConfig();
  cfg.denm.validity_duration_s = 0;
  EXPECT_THROW(V2xTransmitter{cfg}, core::Error);
  cfg = TestConfig();
  cfg.cpm.generation_interval_ms = 10;
  EXPECT_THROW(V2xTransmitter{cfg}, core::Error);
  cfg = TestConfig();
  cfg.reference.site_origin.lat_deg = 100;
  EXPECT_THROW(V2xTransmitter{cfg}, core::Error);
}

}  // namespace
}  // namespace p2cws::v2x
