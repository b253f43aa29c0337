#include "io/jsonl_writer.h"

#include <cmath>

#include "core/error.h"
#include "io/json.h"

namespace p2cws::io {

using nlohmann::json;

namespace {
// Rounds for compact, stable output (pixels to 0.01, scores to 1e-4).
double R(double v, double q) { return std::isfinite(v) ? std::round(v / q) * q : 0.0; }
}  // namespace

json ToJson(const core::BoxTlwhPx& b) {
  return json::array({R(b.x, 0.01), R(b.y, 0.01), R(b.w, 0.01), R(b.h, 0.01)});
}

json ToJson(const core::Detection& d) {
  return {
      {"class", core::ObjectClassName(d.cls)}, {"score", R(d.score, 1e-4)}, {"box", ToJson(d.box)}};
}

json ToJson(const core::Track& t) {
  return {{"id", t.id},
          {"class", core::ObjectClassName(t.cls)},
          {"state", core::TrackStateName(t.state)},
          {"box", ToJson(t.box)},
          {"velocity_pxps", json::array({R(t.vx_pxps, 0.01), R(t.vy_pxps, 0.01)})},
          {"score", R(t.score, 1e-4)},
          {"hits", t.hits},
          {"frames_since_update", t.frames_since_update},
          {"static", t.is_static}};
}

json ToJson(const core::Pose3D& p) {
  json lms = json::array();
  json world = json::array();
  for (int i = 0; i < core::kNumPoseLandmarks; ++i) {
    const auto& l = p.image[i];
    lms.push_back({{"name", core::PoseLandmarkName(i)},
                   {"u_px", R(l.u_px, 0.01)},
                   {"v_px", R(l.v_px, 0.01)},
                   {"z", R(l.z_rel, 0.01)},
                   {"visibility", R(l.visibility, 1e-3)},
                   {"presence", R(l.presence, 1e-3)}});
    const auto& w = p.world[i];
    world.push_back(json::array({R(w.x_m, 1e-4), R(w.y_m, 1e-4), R(w.z_m, 1e-4)}));
  }
  json paper = json::array();
  for (int j = 0; j < core::kNumPaperJoints; ++j) {
    const auto& w = p.world[core::kPaperJointToLandmark[j]];
    paper.push_back(json::array({R(w.x_m, 1e-4), R(w.y_m, 1e-4), R(w.z_m, 1e-4)}));
  }
  json out = {{"score", R(p.pose_score, 1e-4)},
              {"box", ToJson(p.person_box)},
              {"landmarks", lms},
              {"world_m", world},
              {"paper_joints_world_m", paper}};
  if (p.track_id >= 0) out["track_id"] = p.track_id;
  if (p.detection_index >= 0) out["detection_index"] = p.detection_index;
  return out;
}

json ToJson(const core::PedestrianResult& p) {
  // The F_t values as the model receives them: an undefined value (NaN in features.csv) is 0,
  // as training's nan_to_num made it; `undefined` names those columns.
  json f = json::object(), undefined = json::array();
  for (int i = features::kNumPoseFeatureValues; i < features::kNumFeatureValues; ++i) {
    const double v = p.features[i];
    if (std::isnan(v)) undefined.push_back(features::FeatureValueName(i));
    f[features::FeatureValueName(i)] = std::isnan(v) ? 0.0 : v;
  }
  json pose = json::array();
  if (p.has_pose)
    for (int i = 0; i < features::kNumPoseFeatureValues; ++i)
      pose.push_back(std::isnan(p.features[i]) ? 0.0 : p.features[i]);
  json out = {{"track_id", p.track_id},   {"t_us", p.t_us},
              {"box", ToJson(p.box)},     {"features", f},
              {"undefined", undefined},   {"pose_features", pose},
              {"pose_held", p.pose_held}, {"in_road", p.in_road},
              {"p_cross", p.p_cross},     {"p_cross_raw", p.p_cross_raw},
              {"crossing", p.crossing},   {"tentative", p.tentative}};
  out["body_deg"] = p.body_deg ? json(*p.body_deg) : json(nullptr);
  out["head_deg"] = p.head_deg ? json(*p.head_deg) : json(nullptr);
  out["ground_m"] = p.ground_m ? json::array({p.ground_m->x, p.ground_m->y}) : json(nullptr);
  if (p.ground_m) out["velocity_mps"] = {p.velocity_mps.x, p.velocity_mps.y};
  if (p.pose_index >= 0) out["pose_index"] = p.pose_index;
  return out;
}

json ToJson(const core::FrameResult& r) {
  json dets = json::array();
  for (const auto& d : r.detections) dets.push_back(ToJson(d));
  json tracks = json::array();
  for (const auto& t : r.tracks) tracks.push_back(ToJson(t));
  json poses = json::array();
  for (const auto& p : r.poses) poses.push_back(ToJson(p));
  json out = {{"frame", r.frame_index},
              {"t_us", r.t_us},
              {"detections", dets},
              {"tracks", tracks},
              {"poses", poses}};
  if (!r.pedestrians.empty() || !r.horizons_s.empty()) {
    json peds = json::array();
    for (const auto& p : r.pedestrians) peds.push_back(ToJson(p));
    out["pedestrians"] = peds;
    out["horizons_s"] = r.horizons_s;
  }
  return out;
}

JsonlWriter::JsonlWriter(const std::string& path) : path_(path), out_(path) {
  if (!out_) throw core::Error("cannot create JSON Lines file '" + path + "'");
}

void JsonlWriter::Write(const json& record) {
  out_ << record.dump() << '\n';
  out_.flush();
  ++lines_;
  if (!out_) throw core::Error("write failed on '" + path_ + "' (disk full?)");
}

}  // namespace p2cws::io
