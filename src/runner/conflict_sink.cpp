#include "runner/conflict_sink.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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
    cv::Mat img = p.frame.image_bgr;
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
  analytics::RecorderOutput out;
  recorder_->Add(p.result, &out);
  Hand(out);
}

void ConflictSink::Hand(analytics::RecorderOutput& out) {
  for (auto& c : out.conflicts) {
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
  store_->Close();
  final_stats_ = store_->Stats();
}

void ConflictSink::Summarise(nlohmann::json* summary) const {
  const auto& s = final_stats_;
  (*summary)["outputs"]["conflicts"] = options_.store.path;
  (*summary)["analytics"] = {
      {"path", options_.store.path},    {"conflicts", s.conflicts_written},
      {"samples", s.samples_written},   {"count_rows", s.count_rows_written},
      {"open_at_end", open_at_end_},    {"dropped", s.dropped_queue_full},
      {"write_errors", s.write_errors}, {"not_recorded", recorder_stats_.conflicts_not_recorded},
      {"texts_cut", s.texts_cut},       {"non_finite_to_null", s.non_finite_to_null}};
}

}  // namespace p2cws::runner
