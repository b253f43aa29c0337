// The runner's file and V2X sinks (runner.h), shared by `p2cws run` and `p2cws serve`'s
// `record:` section. Formats: docs/OUTPUTS.md.
//   JsonlSink         frames.jsonl   one JSON object per frame
//                     events.jsonl   one line per warning event (new, update, cancel)
//   FeatureCsvSink    features.csv   PCNC's columns plus t_us, one row per pedestrian and frame
//   AnnotatedVideoSink annotated.mp4 site overlay, tracks, skeletons, orientation, P(crossing)
//                                    bars, warnings; drawn and encoded on a thread of its own
//   V2xSink           DENM / CPM     to a pcap and/or UDP (runner/v2x_publisher.h); at the end
//                                    a termination for every conflict still broadcast
// Each opens its file in Open() (core::Error naming it when it cannot) and adds its path and
// counters to the summary.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "io/annotate.h"
#include "runner/runner.h"
#include "runner/v2x_publisher.h"
#include "site/site.h"

namespace p2cws::features {
class FeatureCsvWriter;
}
namespace p2cws::io {
class JsonlWriter;
class AnnotatedVideoWriter;
}  // namespace p2cws::io

namespace p2cws::runner {

// One JSON object per line: per frame (io::ToJson of the result), or per warning event
// (warn::EventToJson; only when the warning stage runs, a site with a ground plane).
class JsonlSink : public Sink {
 public:
  enum class Records { kFrames, kEvents };
  JsonlSink(std::string path, Records records);
  ~JsonlSink() override;
  void Open(const RunInfo& info) override;
  void Write(const ProcessedFrame& p) override;
  void Summarise(nlohmann::json* summary) const override;

 private:
  std::string path_;
  Records records_;
  std::unique_ptr<io::JsonlWriter> out_;
};

// Written only with a site (no scene stage, no rows); the video id column is the input's stem.
class FeatureCsvSink : public Sink {
 public:
  explicit FeatureCsvSink(std::string path);
  ~FeatureCsvSink() override;
  void Open(const RunInfo& info) override;
  void Write(const ProcessedFrame& p) override;
  void Close(const RunEnd& end) override;
  void Summarise(nlohmann::json* summary) const override;

 private:
  std::string path_, video_id_;
  std::unique_ptr<features::FeatureCsvWriter> out_;
};

class AnnotatedVideoSink : public Sink {
 public:
  explicit AnnotatedVideoSink(std::string out_dir);
  ~AnnotatedVideoSink() override;
  void Open(const RunInfo& info) override;
  void Write(const ProcessedFrame& p) override;
  void Close(const RunEnd& end) override;
  void Summarise(nlohmann::json* summary) const override;

 private:
  std::string dir_;
  std::unique_ptr<io::AnnotatedVideoWriter> video_;
};

class V2xSink : public Sink {
 public:
  // Positions are site metres from `origin`; without one, the pipeline site's
  // reference_position (core::Error in Open() when it has none).
  explicit V2xSink(V2xOutOptions options, std::optional<core::GeoPosition> origin = {});
  ~V2xSink() override;
  void Open(const RunInfo& info) override;
  void Write(const ProcessedFrame& p) override;
  // The end of the series: a termination for every conflict still broadcast, at the last
  // frame's time (offline) or now (live).
  void Close(const RunEnd& end) override;
  void Summarise(nlohmann::json* summary) const override;
  // For the service's CAM counters (added to the summary's `v2x`).
  void AddStats(nlohmann::json extra) { extra_ = std::move(extra); }

 private:
  V2xOutOptions options_;
  std::optional<core::GeoPosition> origin_;
  std::unique_ptr<V2xPublisher> publisher_;
  int64_t unix_offset_us_ = 0;
  nlohmann::json extra_;
};

// The site's regions, roads, crosswalks and entrances as an annotation overlay.
io::SiteOverlay MakeSiteOverlay(const site::Site& site);

}  // namespace p2cws::runner
