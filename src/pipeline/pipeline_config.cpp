#include "pipeline/pipeline_config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/paths.h"
#include "core/yaml_file.h"

namespace p2cws::pipeline {

namespace {

// Calls f(key, value, "file: section.key") for every entry of a map section, turning yaml-cpp's
// conversion errors into core::Error naming the key.
template <typename F>
void ForKeys(const YAML::Node& node, const std::string& where, F f) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw core::Error(where + ": expected a map");
  for (const auto& kv : node) {
    const std::string key = core::KeyText(kv.first, where);
    const std::string at = where + "." + key;
    try {
      if (!f(key, kv.second, at)) throw core::Error(at + ": unknown key");
    } catch (const YAML::Exception& e) {
      throw core::Error(at + ": bad value (" + e.msg + ")");
    }
  }
}

void LoadSchedule(const YAML::Node& node, const std::string& where, ScheduleConfig* s) {
  ForKeys(node, where, [&](const std::string& key, const YAML::Node& v, const std::string&) {
    if (key == "detect_every_n_frames")
      s->detect_every_n_frames = v.as<int>();
    else if (key == "detect_every_n_frames_max")
      s->detect_every_n_frames_max = v.as<int>();
    else if (key == "pose")
      s->pose = v.as<bool>();
    else if (key == "pose_min_box_height_px")
      s->pose_min_box_height_px = v.as<float>();
    else if (key == "max_poses_per_frame")
      s->max_poses_per_frame = v.as<int>();
    else if (key == "pose_rate_hz")
      s->pose_rate_hz = v.as<double>();
    else if (key == "pose_far_rate_hz")
      s->pose_far_rate_hz = v.as<double>();
    else if (key == "pose_near_crosswalk_m")
      s->pose_near_crosswalk_m = v.as<double>();
    else
      return false;
    return true;
  });
  if (s->detect_every_n_frames < 1)
    throw core::Error(where + ".detect_every_n_frames: must be >= 1");
  if (s->detect_every_n_frames_max != 0 &&
      (s->detect_every_n_frames_max < s->detect_every_n_frames ||
       s->detect_every_n_frames_max > 30))
    throw core::Error(where +
                      ".detect_every_n_frames_max: must be 0 (fixed) or in "
                      "[detect_every_n_frames, 30]");
  if (s->max_poses_per_frame < 0) throw core::Error(where + ".max_poses_per_frame: must be >= 0");
  if (!(s->pose_rate_hz >= 0 && s->pose_rate_hz <= 1000)) {
    throw core::Error(where + ".pose_rate_hz: must be in [0, 1000] Hz");
  }
  if (!(s->pose_far_rate_hz <= 1000) || std::isnan(s->pose_far_rate_hz)) {
    throw core::Error(where + ".pose_far_rate_hz: must be <= 1000 Hz (< 0: as pose_rate_hz)");
  }
  if (!(s->pose_near_crosswalk_m >= 0 && s->pose_near_crosswalk_m <= 1000)) {
    throw core::Error(where + ".pose_near_crosswalk_m: must be in [0, 1000] m");
  }
}

void LoadScene(const YAML::Node& node, const std::string& where, SceneConfig* s) {
  ForKeys(node, where, [&](const std::string& key, const YAML::Node& v, const std::string& at) {
    if (key == "mode") {
      s->mode = v.as<std::string>();
      if (s->mode != "pcnc" && s->mode != "metric")
        throw core::Error(at + ": '" + s->mode + "' (expected pcnc or metric)");
    } else if (key == "pose_scale") {
      s->pose_mapping.scale = v.as<double>();
      if (!(s->pose_mapping.scale > 0 && s->pose_mapping.scale < 10))
        throw core::Error(at + ": must be in (0, 10)");
    } else if (key == "pose_offset_m") {
      const auto o = v.as<std::vector<double>>();
      if (o.size() != 3) throw core::Error(at + ": expected [x, y, z]");
      s->pose_mapping.offset_m = {o[0], o[1], o[2]};
    } else if (key == "min_speed_dt_s") {
      s->metric.min_speed_dt_s = v.as<double>();
      if (!(s->metric.min_speed_dt_s > 0 && s->metric.min_speed_dt_s <= 5))
        throw core::Error(at + ": must be in (0, 5] s");
    } else if (key == "orientation_tau_s") {
      s->orientation.tau_s = v.as<double>();
      if (!(s->orientation.tau_s >= 0 && s->orientation.tau_s <= 10))
        throw core::Error(at + ": must be in [0, 10] s");
    } else if (key == "orientation_motion_weight") {
      s->orientation.motion_weight = v.as<double>();
      if (!(s->orientation.motion_weight >= 0 && s->orientation.motion_weight <= 1))
        throw core::Error(at + ": must be in [0, 1]");
    } else if (key == "tentative_near_road_m") {
      s->tentative_near_road_m = v.as<double>();
      if (!(s->tentative_near_road_m <= 50)) throw core::Error(at + ": must be <= 50 m");
    } else if (key == "static_objects") {
      s->static_objects.enabled = v.as<bool>();
    } else if (key == "static_still_s") {
      s->static_objects.min_still_s = v.as<double>();
      if (!(s->static_objects.min_still_s > 0 && s->static_objects.min_still_s <= 3600))
        throw core::Error(at + ": must be in (0, 3600] s");
    } else if (key == "static_max_drift_box_h") {
      s->static_objects.max_drift_box_h = v.as<double>();
      if (!(s->static_objects.max_drift_box_h > 0 && s->static_objects.max_drift_box_h <= 5))
        throw core::Error(at + ": must be in (0, 5] box heights");
    } else if (key == "static_min_pose_attempts") {
      s->static_objects.min_pose_attempts = v.as<int>();
      if (s->static_objects.min_pose_attempts < 1 || s->static_objects.min_pose_attempts > 100000)
        throw core::Error(at + ": must be an integer in [1, 100000]");
    } else if (key == "static_confident_pose_score") {
      s->static_confident_pose_score = v.as<float>();
      if (!(s->static_confident_pose_score >= 0 && s->static_confident_pose_score <= 1))
        throw core::Error(at + ": must be in [0, 1]");
    } else if (key == "stale_track_s") {
      s->stale_track_s = v.as<double>();
      if (!(s->stale_track_s > 0)) throw core::Error(at + ": must be > 0");
    } else {
      return false;
    }
    return true;
  });
}

void LoadIntent(const YAML::Node& node, const std::string& where, IntentStageConfig* c) {
  ForKeys(node, where, [&](const std::string& key, const YAML::Node& v, const std::string& at) {
    if (key == "enabled")
      c->enabled = v.as<bool>();
    else if (key == "model")
      c->model_path = v.as<std::string>();
    else if (key == "threads") {
      c->threads = v.as<int>();
      if (c->threads < 1 || c->threads > 64) throw core::Error(at + ": must be in [1, 64]");
    } else if (key == "smoothing_tau_s") {
      c->smoothing_tau_s = v.as<double>();
      if (!(c->smoothing_tau_s >= 0 && c->smoothing_tau_s <= 10))
        throw core::Error(at + ": must be in [0, 10] s");
    } else if (key == "on_threshold")
      c->on_threshold = v.as<double>();
    else if (key == "off_threshold")
      c->off_threshold = v.as<double>();
    else
      return false;
    return true;
  });
  if (!(c->off_threshold >= 0 && c->off_threshold <= c->on_threshold && c->on_threshold <= 1))
    throw core::Error(where + ": need 0 <= off_threshold <= on_threshold <= 1");
}

// The stage's own keys, then the engine's (warn::LoadEngineConfig rejects what is left unknown).
void LoadWarn(const YAML::Node& node, const std::string& where, WarnStageConfig* c) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw core::Error(where + ": expected a map");
  YAML::Node engine(YAML::NodeType::Map);
  for (const auto& kv : node) {
    const std::string key = core::KeyText(kv.first, where);
    const std::string at = where + "." + key;
    try {
      auto positive = [&](double* v) {
        *v = kv.second.as<double>();
        if (!(*v > 0 && *v < 100)) throw core::Error(at + ": must be in (0, 100)");
      };
      if (key == "enabled")
        c->enabled = kv.second.as<bool>();
      else if (key == "pedestrian_sigma_m")
        positive(&c->pedestrian_sigma_m);
      else if (key == "vehicle_sigma_m")
        positive(&c->vehicle_sigma_m);
      else if (key == "obu_sigma_m")
        positive(&c->obu_sigma_m);
      else if (key == "fuse_radius_m")
        positive(&c->fuse_radius_m);
      else
        engine[kv.first] = kv.second;
    } catch (const YAML::Exception& e) {
      throw core::Error(at + ": bad value (" + e.msg + ")");
    }
  }
  c->engine = warn::LoadEngineConfig(engine, where);
}

void LoadPrivacy(const YAML::Node& node, const std::string& where, io::PrivacyConfig* c) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw core::Error(where + ": expected a map ({faces: blur | off})");
  for (const auto& kv : node) {
    const std::string key = core::KeyText(kv.first, where);
    if (key != "faces") throw core::Error(where + "." + key + ": unknown key");
    std::string v;
    try {
      v = kv.second.as<std::string>();
    } catch (const YAML::Exception&) {
      v.clear();
    }
    if (v == "blur") {
      c->faces = io::FacePrivacy::kBlur;
    } else if (v == "off") {
      c->faces = io::FacePrivacy::kOff;
    } else {
      throw core::Error(where + ".faces: must be blur or off");
    }
  }
}

YAML::Node ReadYaml(const std::string& path, const char* what) {
  return core::LoadYamlFile(path, what);
}

// Applies the pipeline sections of `root` to `c`; site keys are accepted when `site_keys_ok`.
void ApplySections(const YAML::Node& root, const std::string& path, PipelineConfig* c) {
  static const std::set<std::string> kSiteKeys = {"name",
                                                  "image_size_px",
                                                  "default_ade20k",
                                                  "reference_position",
                                                  "object_heights_m",
                                                  "normalisers",
                                                  "ground_plane",
                                                  "crosswalks",
                                                  "regions",
                                                  "roads",
                                                  "lanes",
                                                  "cameras",
                                                  "site",
                                                  "description"};
  for (const auto& kv : root) {
    const std::string key = core::KeyText(kv.first, path);
    const std::string where = path + ": " + key;
    if (key == "detector")
      detect::LoadDetectorConfig(kv.second, where, &c->detector);
    else if (key == "pose")
      pose::LoadPoseConfig(kv.second, where, &c->pose);
    else if (key == "schedule")
      LoadSchedule(kv.second, where, &c->schedule);
    else if (key == "features")
      LoadScene(kv.second, where, &c->scene);
    else if (key == "intent")
      LoadIntent(kv.second, where, &c->intent);
    else if (key == "warnings")
      LoadWarn(kv.second, where, &c->warn);
    else if (key == "tracker") {
      YAML::Emitter e;
      e << kv.second;
      c->tracker_yaml = e.c_str();
    } else if (key == "tracking") {
      try {
        c->tracking = kv.second.as<bool>();
      } catch (const YAML::Exception&) {
        throw core::Error(where + ": expected true or false");
      }
    } else if (key == "privacy") {
      LoadPrivacy(kv.second, where, &c->privacy);
    } else if (kSiteKeys.count(key)) {
      continue;  // the site's own keys (site::ParseSite) and other stages' sections
    } else {
      throw core::Error(where + ": unknown key");
    }
  }
}
}  // namespace

std::string DefaultIntentModel() { return core::ModelDir() + "/intent-best-nostate.p2int"; }

PipelineConfig LoadRunConfig(const std::string& site_path, const std::string& config_path) {
  PipelineConfig c;
  c.config_path = !config_path.empty() ? config_path : site_path;
  for (const std::string* path : {&site_path, &config_path}) {
    if (path->empty()) continue;
    const YAML::Node root = ReadYaml(*path, path == &site_path ? "site" : "config");
    if (root.IsNull()) continue;
    if (!root.IsMap()) throw core::Error("config '" + *path + "': top level must be a map");
    ApplySections(root, *path, &c);
    if (root["cameras"] && path == &site_path) {
      // Parsed (so that its errors come first), then refused: the runner takes one camera.
      site::ParseSite(root, *path);
      throw core::Error(*path +
                        ": cameras: a multi-camera site; p2cws run and serve take one camera per "
                        "process in this version (give each camera a single-camera site file); "
                        "`p2cws site check --site " +
                        *path + "` checks it and draws each camera's view");
    }
    if (root["image_size_px"] && (path == &site_path || site_path.empty())) {
      c.site = std::make_shared<site::Site>(site::ParseSite(root, *path));
    }
  }
  if (!site_path.empty() && !c.site)
    throw core::Error(site_path + ": missing key 'image_size_px' (is this a site file?)");
  return c;
}

PipelineConfig LoadPipelineConfig(const std::string& path) { return LoadRunConfig("", path); }

}  // namespace p2cws::pipeline
