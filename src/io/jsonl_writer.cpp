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
          {"frames_since_update", t.frames_since_update}};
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
  return out;
}

json ToJson(const core::FrameResult& r) {
  json dets = json::array();
  for (const auto& d : r.detections) dets.push_back(ToJson(d));
  json tracks = json::array();
  for (const auto& t : r.tracks) tracks.push_back(ToJson(t));
  json poses = json::array();
  for (const auto& p : r.poses) poses.push_back(ToJson(p));
  return {{"frame", r.frame_index},
          {"t_us", r.t_us},
          {"detections", dets},
          {"tracks", tracks},
          {"poses", poses}};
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
