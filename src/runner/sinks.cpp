#include "runner/sinks.h"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "features/feature_csv.h"
#include "io/annotated_video.h"
#include "io/json.h"
#include "io/jsonl_writer.h"
#include "warn/event_json.h"

namespace p2cws::runner {

namespace fs = std::filesystem;

io::SiteOverlay MakeSiteOverlay(const site::Site& site) {
  io::SiteOverlay o;
  for (const auto& r : site.regions) {
    // Road-like classes grey-blue, the rest green-ish; the label says which.
    const cv::Scalar c = r.ade20k == 6 ? cv::Scalar(160, 120, 80) : cv::Scalar(80, 160, 80);
    o.areas.push_back({r.label, r.polygon_px, c});
  }
  for (const auto& r : site.roads) o.areas.push_back({r.id, r.polygon_px, {200, 80, 40}});
  for (const auto& c : site.crosswalks) {
    if (!c.polygon_px.empty()) o.areas.push_back({c.id, c.polygon_px, {255, 255, 255}});
    for (size_t i = 0; i < c.entrances.size(); ++i)
      o.entrances.push_back({c.id + (c.entrances.size() > 1 ? "/" + std::to_string(i) : ""),
                             c.entrances[i].p1_px, c.entrances[i].p2_px});
  }
  return o;
}

// --- JSON Lines ------------------------------------------------------------------------------

JsonlSink::JsonlSink(std::string path, Records records)
    : path_(std::move(path)), records_(records) {}
JsonlSink::~JsonlSink() = default;

void JsonlSink::Open(const RunInfo& info) {
  if (records_ == Records::kEvents && !(info.pipeline && info.pipeline->WarningsActive())) return;
  out_ = std::make_unique<io::JsonlWriter>(path_);
}

void JsonlSink::Write(const ProcessedFrame& p) {
  if (!out_) return;
  if (records_ == Records::kFrames) {
    out_->Write(io::ToJson(p.result));
    return;
  }
  for (const auto& e : p.result.warnings) out_->Write(warn::EventToJson(e));
}

void JsonlSink::Summarise(nlohmann::json* s) const {
  if (out_) (*s)["outputs"][records_ == Records::kFrames ? "jsonl" : "events"] = path_;
}

// --- features.csv ----------------------------------------------------------------------------

FeatureCsvSink::FeatureCsvSink(std::string path) : path_(std::move(path)) {}
FeatureCsvSink::~FeatureCsvSink() = default;

void FeatureCsvSink::Open(const RunInfo& info) {
  if (!info.site) return;
  video_id_ = fs::path(info.input).stem().string();
  if (video_id_.empty()) video_id_ = "video";
  features::FeatureCsvOptions co;
  co.crossing = features::FeatureCsvOptions::Crossing::kValues;  // the run-time state estimate
  co.t_us = true;
  out_ = std::make_unique<features::FeatureCsvWriter>(path_, co);
}

void FeatureCsvSink::Write(const ProcessedFrame& p) {
  if (!out_) return;
  for (const auto& ped : p.result.pedestrians)
    out_->Write(video_id_, std::to_string(ped.track_id), p.result.frame_index, ped.features,
                ped.has_pose, ped.in_road ? 1 : 0, ped.t_us);
}

void FeatureCsvSink::Close(const RunEnd&) {
  if (out_) out_->Close();
}

void FeatureCsvSink::Summarise(nlohmann::json* s) const {
  if (out_) (*s)["outputs"]["features"] = path_;
}

// --- annotated video -------------------------------------------------------------------------

AnnotatedVideoSink::AnnotatedVideoSink(std::string out_dir) : dir_(std::move(out_dir)) {}
AnnotatedVideoSink::~AnnotatedVideoSink() = default;

void AnnotatedVideoSink::Open(const RunInfo& info) {
  io::Annotator annotator;
  if (info.site) annotator.SetOverlay(MakeSiteOverlay(*info.site));
  if (info.site && info.site->ground) {
    const site::GroundPlane g = *info.site->ground;
    annotator.SetGroundToImage([g](const cv::Point2d& m) { return g.ToPx(m); });
  }
  video_ = std::make_unique<io::AnnotatedVideoWriter>(
      dir_, info.fps, cv::Size(info.width_px, info.height_px), std::move(annotator), info.privacy);
}

void AnnotatedVideoSink::Write(const ProcessedFrame& p) {
  const core::FrameResult& r = p.result;
  char status[160];
  std::snprintf(status, sizeof(status),
                "frame %lld  %zu detections  %zu tracks  %zu poses  %zu pedestrians",
                static_cast<long long>(p.frame.index), r.detections.size(), r.tracks.size(),
                r.poses.size(), r.pedestrians.size());
  video_->Submit(p.frame.image_bgr.clone(), r, status);
}

void AnnotatedVideoSink::Close(const RunEnd&) {
  video_->Close();
  if (video_->Failures() > 0) {
    spdlog::warn("annotated video {}: {} of {} frames could not be drawn or encoded",
                 video_->Path(), video_->Failures(), video_->Failures() + video_->Written());
  }
}

void AnnotatedVideoSink::Summarise(nlohmann::json* s) const {
  (*s)["outputs"]["video"] = video_->Path();
  (*s)["video_frames_written"] = video_->Written();
  (*s)["video_frames_failed"] = video_->Failures();
}

// --- V2X -------------------------------------------------------------------------------------

V2xSink::V2xSink(V2xOutOptions options, std::optional<core::GeoPosition> origin)
    : options_(std::move(options)), origin_(origin) {}
V2xSink::~V2xSink() = default;

void V2xSink::Open(const RunInfo& info) {
  if (!origin_ && (!info.site || !info.site->reference))
    throw core::Error("v2x: V2X messages need a site with a reference_position (docs/SITE.md)");
  options_.origin = origin_ ? *origin_ : *info.site->reference;
  publisher_ = std::make_unique<V2xPublisher>(options_);
}

void V2xSink::Write(const ProcessedFrame& p) {
  const core::FrameResult& r = p.result;
  unix_offset_us_ = p.frame.unix_us - p.frame.t_us;
  publisher_->SetSourceToUnix(unix_offset_us_);
  publisher_->Tick(r.t_us, r.warnings, r.pedestrians, r.vehicles);
}

void V2xSink::Close(const RunEnd& end) {
  // Offline: the file ended at its last frame. Live: now, on the source clock.
  const int64_t t_end = end.live ? end.now_unix_us - unix_offset_us_ : end.last_t_us;
  const int n = publisher_->TerminateActive(t_end);
  if (n > 0) spdlog::info("v2x: {} conflict(s) terminated at the end of the run", n);
}

void V2xSink::Summarise(nlohmann::json* s) const {
  nlohmann::json v = publisher_->Stats();
  if (extra_.is_object())
    for (const auto& [k, val] : extra_.items()) v[k] = val;
  (*s)["v2x"] = v;
  if (!options_.pcap.empty()) (*s)["outputs"]["pcap"] = options_.pcap;
}

}  // namespace p2cws::runner
