#include "eval/orientation_track_eval.h"

#include <map>
#include <set>

#include "core/error.h"
#include "eval/orientation_dataset.h"
#include "io/video_source.h"
#include "orientation/orientation.h"
#include "pipeline/pipeline.h"

namespace p2cws::eval {

namespace {
// What the pipeline saw of one track in one frame: enough to replay any smoothing offline.
struct Obs {
  int64_t t_us;
  std::optional<double> body_deg;
  cv::Point2d v_pxps;
  float h_px;
};
}  // namespace

nlohmann::json TrackOrientationEval::ToJson() const {
  nlohmann::json rs = nlohmann::json::array();
  for (const auto& r : rows)
    rs.push_back({{"name", r.name},
                  {"estimated", r.score.estimated},
                  {"misses", r.score.misses},
                  {"acc_22_5_pct", r.score.accuracy_pct.at(0)},
                  {"acc_45_pct", r.score.accuracy_pct.at(1)},
                  {"mae_deg", r.score.mae_deg},
                  {"mae_found_deg", r.score.mae_found_deg}});
  return {{"people", people}, {"matched", matched}, {"rows", rs}};
}

TrackOrientationEval EvaluateTrackOrientation(
    const TrackOrientationEvalOptions& o, const std::function<void(int64_t, int64_t)>& progress) {
  const auto samples = eval::LoadOrientationList(o.list_csv);
  std::string video;
  int last_frame = -1;
  for (const auto& s : samples) {
    if (s.frame < 0)
      throw core::Error(s.where + ": per-track evaluation needs video frames (video#frame)");
    if (!video.empty() && s.image_path != video)
      throw core::Error(s.where + ": every labelled person must come from one video");
    video = s.image_path;
    last_frame = std::max(last_frame, s.frame);
  }
  if (samples.empty()) throw core::Error(o.list_csv + ": no labelled people");
  std::map<int, std::vector<size_t>> by_frame;
  for (size_t i = 0; i < samples.size(); ++i) by_frame[samples[i].frame].push_back(i);

  pipeline::PipelineConfig cfg = pipeline::LoadRunConfig(o.site, "");
  cfg.pose.variant = o.pose_variant;
  cfg.schedule.pose_rate_hz = 0;  // a pose on every frame: per-frame estimates for every label
  cfg.intent.enabled = false;
  io::VideoSourceConfig sc;
  sc.uri = video;
  auto source = io::VideoSource::Open(sc);
  site::CheckImageSize(*cfg.site, source->Width(), source->Height(), video);
  cfg.source_fps = source->Fps();
  auto pipeline = pipeline::Pipeline::Create(cfg);

  std::map<int, std::vector<Obs>> history;  // track id -> observations so far
  std::vector<int> match_track(samples.size(), -1);
  std::vector<size_t> match_len(samples.size(), 0);  // observations of the track up to the label
  std::vector<std::optional<double>> frame_est(samples.size());
  core::Frame frame;
  while (frame.index < last_frame && source->Read(&frame)) {
    const core::FrameResult r = pipeline->Process(frame);
    for (const auto& p : r.pedestrians)
      history[p.track_id].push_back(
          {p.t_us, p.body_deg_frame, p.velocity_pxps, static_cast<float>(p.box.h)});
    const auto it = by_frame.find(static_cast<int>(frame.index));
    if (it != by_frame.end()) {
      for (size_t i : it->second) {
        double best = o.min_iou;
        for (const auto& p : r.pedestrians) {
          const double iou = core::Iou(p.box, samples[i].box);
          if (iou >= best) {
            best = iou;
            match_track[i] = p.track_id;
            frame_est[i] = p.body_deg_frame;
          }
        }
        if (match_track[i] >= 0) match_len[i] = history[match_track[i]].size();
      }
    }
    if (progress) progress(frame.index + 1, last_frame + 1);
  }

  std::vector<double> truth;
  truth.reserve(samples.size());
  for (const auto& s : samples) truth.push_back(s.truth_deg);
  TrackOrientationEval ev;
  ev.people = static_cast<int>(samples.size());
  for (int t : match_track) ev.matched += t >= 0;
  ev.rows.push_back(
      {"frame (eqs. 3-4 on the frame's pose)", eval::ScoreOrientation(frame_est, truth)});
  auto variants = o.variants;
  if (variants.empty()) {
    for (double tau : {0.2, 0.4, 1.0}) {
      for (double w : {0.0, 0.25, 0.5}) {
        orientation::OrientationTrackConfig c;
        c.tau_s = tau;
        c.motion_weight = w;
        char name[64];
        std::snprintf(name, sizeof(name), "track tau %.1f s, motion weight %.2f", tau, w);
        variants.emplace_back(name, c);
      }
    }
    orientation::OrientationTrackConfig m;
    m.tau_s = 0.4;
    m.motion_weight = 1.0;
    variants.emplace_back("motion direction only (tau 0.4 s)", m);
  }
  for (const auto& [name, c] : variants) {
    std::vector<std::optional<double>> est(samples.size());
    for (size_t i = 0; i < samples.size(); ++i) {
      if (match_track[i] < 0) continue;
      orientation::OrientationTracker tracker(c);
      const auto& h = history[match_track[i]];
      orientation::TrackOrientation out;
      for (size_t k = 0; k < match_len[i]; ++k) {
        const std::optional<double> pose_angle =
            c.motion_weight >= 1.0 ? std::nullopt : h[k].body_deg;
        out = tracker.Update(0, h[k].t_us, pose_angle, std::nullopt, h[k].v_pxps.x, h[k].v_pxps.y,
                             h[k].h_px);
      }
      est[i] = out.body_deg;
    }
    ev.rows.push_back({name, eval::ScoreOrientation(est, truth)});
  }
  return ev;
}

}  // namespace p2cws::eval
