// JSON encodings of the core types (the wire / JSON Lines format; documented in docs/OUTPUTS.md).
#pragma once

#include <nlohmann/json.hpp>

#include "core/types.h"

namespace p2cws::io {

nlohmann::json ToJson(const core::BoxTlwhPx& box);  // [x, y, w, h] pixels
nlohmann::json ToJson(const core::Detection& d);    // {"class","score","box"}
nlohmann::json ToJson(const core::Track& t);  // {"id","class","state","box","velocity_pxps",...}
// {"score", "box", "landmarks": [{"name","u_px","v_px","z","visibility","presence"}...33],
//  "world_m": [[x,y,z]...33], "paper_joints_world_m": [[x,y,z]...14]}
nlohmann::json ToJson(const core::Pose3D& p);
// {"track_id", "t_us", "box", "features": {n_group .. e_loc}, "undefined": [...],
//  "pose_features": [42], "pose_held", "in_road", "p_cross": [...], "p_cross_raw", "crossing",
//  "body_deg", "head_deg", "ground_m": [x, y] | null}
nlohmann::json ToJson(const core::PedestrianResult& p);
nlohmann::json ToJson(const core::FrameResult& r);

}  // namespace p2cws::io
