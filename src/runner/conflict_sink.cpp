#include "runner/conflict_sink.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/privacy.h"
#include "runner/sinks.h"
#include "site/site.h"

namespace p2cws::runner {
namespace {

nlohmann::json Points(const std::vector<cv::Point2d>& pts) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : pts) a.push_back({p.x, p.y});
  return a;
}

}  // namespace

ConflictSink::ConflictSink(ConflictSinkOptions options) : options_(std::move(options)) {}
ConflictSink::~ConflictSink() = default;

void ConflictSink::OpenStore() {
  if (!store_) store_ = analytics::ConflictStore::Open(options_.store);
}

uint64_t ConflictSink::MaxStoredConflictId() const {
  return store_ ? store_->MaxConflictId(options_.rsu_id) : 0;
}

void ConflictSink::Open(const RunInfo& info) {
  OpenStore();
  info_ = info;
  analytics::RecorderConfig rc;
  rc.rsu_id = options_.rsu_id;
  rc.camera = options_.camera;
  if (info.site) {
    for (const auto& cw : info.site->crosswalks) {
      if (cw.polygon_m.size() >= 3) rc.crosswalks.push_back({cw.id, cw.polygon_m});
    }
  }
  recorder_ = std::make_unique<analytics::ConflictRecorder>(rc);
  const ConflictClipOptions& co = options_.clips;
  if (co.enabled && info.width_px > 0 && info.height_px > 0) {
    constexpr double kFallbackFps = 25;  // a source that does not say
    io::ClipWriterConfig wc;
    clips_dir_ = (std::filesystem::path(options_.store.path).parent_path() / "clips").string();
    if (std::filesystem::path(options_.store.path).parent_path().empty()) clips_dir_ = "clips";
    wc.dir = clips_dir_;
    wc.fps = info.fps > 0 ? info.fps : kFallbackFps;
    wc.size = cv::Size(info.width_px, info.height_px);
    wc.pre_s = co.pre_s;
    wc.post_s = co.post_s;
    wc.ring_megabytes = co.ring_megabytes;
    wc.block_when_full = co.block_when_full;
    wc.max_total_megabytes = co.max_total_megabytes;
    wc.privacy = info.privacy;
    io::Annotator annotator;
    if (info.site) annotator.SetOverlay(MakeSiteOverlay(*info.site));
    if (info.site && info.site->ground) {
      const site::GroundPlane g = *info.site->ground;
      auto to_px = [g](const cv::Point2d& m) { return g.ToPx(m); };
      annotator.SetGroundToImage(to_px);
      wc.ground_to_px = to_px;
    }
    clips_ = std::make_unique<io::ClipWriter>(std::move(wc), std::move(annotator),
                                              [this](const std::string& n) { ClipGone(n); });
  }
}

std::string ConflictSink::ClipName(uint64_t conflict_id) const {
  return options_.clips.name_prefix + std::to_string(conflict_id) + ".mp4";
}

std::optional<uint64_t> ConflictSink::ConflictOfClip(const std::string& name) const {
  const std::string& pre = options_.clips.name_prefix;
  if (name.size() <= pre.size() + 4 || name.compare(0, pre.size(), pre) != 0 ||
      name.compare(name.size() - 4, 4, ".mp4") != 0)
    return std::nullopt;
  const std::string digits = name.substr(pre.size(), name.size() - pre.size() - 4);
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos ||
      digits.size() > 19)
    return std::nullopt;
  return std::stoull(digits);
}

void ConflictSink::ClipGone(const std::string& name) {
  const std::optional<uint64_t> id = ConflictOfClip(name);
  if (!id || !store_) return;
  std::lock_guard<std::mutex> lock(clip_mu_);
  store_->ClearClip(options_.rsu_id, *id);
}

void ConflictSink::Write(const ProcessedFrame& p) {
  if (!camera_written_ && !p.frame.image_bgr.empty()) {
    // What the report draws its heatmap on: one frame, at most 1280 px wide.
    camera_written_ = true;
    analytics::CameraRow cam;
    cam.rsu_id = options_.rsu_id;
    cam.camera = options_.camera;
    cam.updated_unix_ms = p.result.unix_us / 1000;
    cam.width_px = p.frame.image_bgr.cols;
    cam.height_px = p.frame.image_bgr.rows;
    cv::Mat img = p.frame.image_bgr.clone();
    io::BlurFaces(img, p.result, info_.privacy);
    if (img.cols > 1280) {
      cv::resize(img, img, cv::Size(), 1280.0 / img.cols, 1280.0 / img.cols, cv::INTER_AREA);
    }
    cv::imencode(".jpg", img, cam.image_jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
    nlohmann::json site = {{"crosswalks", nlohmann::json::array()},
                           {"lanes", nlohmann::json::array()},
                           {"roads", nlohmann::json::array()}};
    if (info_.site) {
      const site::Site& s = *info_.site;
      site["name"] = s.name;
      for (const auto& cw : s.crosswalks) {
        site["crosswalks"].push_back({{"id", cw.id}, {"polygon_m", Points(cw.polygon_m)}});
      }
      for (const auto& l : s.lanes) {
        site["lanes"].push_back(
            {{"id", l.id}, {"centerline_m", Points(l.centerline_m)}, {"width_m", l.width_m}});
      }
      for (const auto& r : s.roads) {
        site["roads"].push_back({{"id", r.id}, {"polygon_m", Points(r.polygon_m)}});
      }
      if (s.ground) {
        nlohmann::json h = nlohmann::json::array();
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) h.push_back(s.ground->px_to_m(i, j));
        }
        cam.px_to_m = h;
      }
    }
    cam.site_json = site;
    store_->Put(std::move(cam));
  }
  if (clips_ && !p.frame.image_bgr.empty()) {
    clips_->Push(p.frame.image_bgr, p.result);
    for (const core::WarningEvent& e : p.result.warnings) {
      if (e.kind == core::EventKind::kCancel) {
        clips_->End(e.conflict_id, e.t_us);
      } else if (e.level >= core::Level::kWarning && !clips_->Alive(e.conflict_id)) {
        io::ClipSpec spec;
        spec.name = ClipName(e.conflict_id);
        spec.start_t_us = e.t_us;
        spec.pedestrian_id = e.pedestrian_id;
        spec.vehicle_id = e.vehicle_id;
        spec.caption = "conflict " + std::to_string(e.conflict_id);
        clips_->Start(e.conflict_id, std::move(spec));  // once per conflict
      }
    }
  }
  analytics::RecorderOutput out;
  recorder_->Add(p.result, &out);
  Hand(out);
}

void ConflictSink::Hand(analytics::RecorderOutput& out) {
  for (auto& c : out.conflicts) {
    std::lock_guard<std::mutex> lock(clip_mu_);  // ClipGone() waits for the row to be queued
    const uint64_t id = c.record.conflict_id;
    if (clips_ && c.record.max_level >= core::Level::kWarning && clips_->Alive(id))
      c.record.clip = "clips/" + ClipName(id);
    if (options_.on_conflict) options_.on_conflict(c.record);
    store_->Put(std::move(c));
  }
  if (!out.counts.empty()) store_->Put(std::move(out.counts));
}

void ConflictSink::Close(const RunEnd& end) {
  if (!store_) return;
  if (recorder_) {
    analytics::RecorderOutput out;
    open_at_end_ = static_cast<int64_t>(recorder_->OpenConflicts());
    recorder_->Finish((end.live ? end.now_unix_us : end.last_unix_us) / 1000, &out);
    Hand(out);
    recorder_stats_ = recorder_->Stats();
  }
  if (clips_) {
    clips_->Close();  // the open clips finished with the frames there are
    clip_stats_ = clips_->Stats();
  }
  store_->Close();
  final_stats_ = store_->Stats();
}

void ConflictSink::Summarise(nlohmann::json* summary) const {
  const auto& s = final_stats_;
  (*summary)["outputs"]["conflicts"] = options_.store.path;
  (*summary)["analytics"] = {
      {"path", options_.store.path},     {"conflicts", s.conflicts_written},
      {"samples", s.samples_written},    {"count_rows", s.count_rows_written},
      {"open_at_end", open_at_end_},     {"dropped", s.dropped_queue_full},
      {"write_errors", s.write_errors},  {"not_recorded", recorder_stats_.conflicts_not_recorded},
      {"texts_cut", s.texts_cut},        {"non_finite_to_null", s.non_finite_to_null},
      {"clips_cleared", s.clips_cleared}};
  if (clips_) {
    const io::ClipWriterStats& c = clip_stats_;
    (*summary)["outputs"]["clips"] = clips_dir_;
    (*summary)["clips"] = {{"dir", clips_dir_},
                           {"started", c.started},
                           {"finished", c.finished},
                           {"dropped_queue_full", c.dropped_queue_full},
                           {"failed", c.failed},
                           {"deleted_by_cap", c.deleted_by_cap},
                           {"preroll_short", c.preroll_short},
                           {"frames_written", c.frames_written},
                           {"encode_s", c.encode_s},
                           {"bytes_written", c.bytes_written},
                           {"kept_clips", c.kept_clips},
                           {"kept_bytes", c.kept_bytes}};
  }
}

}  // namespace p2cws::runner
