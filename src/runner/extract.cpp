#include "runner/extract.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "core/error.h"
#include "features/feature_csv.h"
#include "features/feature_vector.h"
#include "features/metric_features.h"
#include "features/pcnc_features.h"
#include "io/video_source.h"
#include "track/mot_format.h"

namespace p2cws::runner {

namespace {
std::string Stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

// Rows are written per track, in frame order (one PCNC file holds one pedestrian's rows), so the
// output reads back as tracks with `features::ReadPcncCsv` and trains directly.
struct Row {
  int id;
  int64_t frame;
  features::FeatureValues values;
  bool pose;
};
void WriteSorted(std::vector<Row>* rows, const std::string& video,
                 features::FeatureCsvWriter* csv) {
  std::stable_sort(rows->begin(), rows->end(), [](const Row& a, const Row& b) {
    return a.id != b.id ? a.id < b.id : a.frame < b.frame;
  });
  for (const auto& r : *rows) csv->Write(video, std::to_string(r.id), r.frame, r.values, r.pose);
  csv->Close();
}
}  // namespace

ExtractReport ExtractFromTracks(const ExtractTracksOptions& o) {
  if (!(o.fps > 0 && o.fps <= 1000)) throw core::Error("extract: --fps must be in (0, 1000]");
  if (o.mode != "pcnc" && o.mode != "metric")
    throw core::Error("extract: --features '" + o.mode + "' (expected pcnc or metric)");
  const site::Site site = site::LoadSite(o.site);
  track::MotReadOptions ro;
  ro.kind = track::MotFileKind::kTracks;
  const track::MotFile peds = track::ReadMotFile(o.pedestrians, ro);
  track::MotFile vehicles;
  if (!o.vehicles.empty()) vehicles = track::ReadMotFile(o.vehicles, ro);
  for (const track::MotFile* f : {&peds, static_cast<const track::MotFile*>(&vehicles)})
    for (const auto& r : f->records)
      if (r.frame < 1)
        throw core::Error((f == &peds ? o.pedestrians : o.vehicles) + ":" + std::to_string(r.line) +
                          ": frame " + std::to_string(r.frame) + " (MOT frames start at 1)");
  // Records by frame.
  std::map<int64_t, std::vector<const track::MotRecord*>> ped_at, veh_at;
  std::set<int> ped_ids;
  for (const auto& r : peds.records) {
    ped_at[r.frame].push_back(&r);
    ped_ids.insert(r.id);
  }
  for (const auto& r : vehicles.records) veh_at[r.frame].push_back(&r);
  std::set<int64_t> frames;
  for (const auto& [f, v] : ped_at) frames.insert(f);

  features::FeatureCsvWriter csv(o.out, {});
  const std::string video = o.video_id.empty() ? Stem(o.pedestrians) : o.video_id;
  ExtractReport rep;
  rep.pedestrian_tracks = static_cast<int64_t>(ped_ids.size());
  features::PcncExtractor pcnc(site);
  features::MetricExtractor metric(site);
  std::vector<features::PcncScalars> ps;
  std::vector<features::MetricResult> ms;
  std::vector<Row> rows;
  // Every frame with a vehicle or a pedestrian advances the vehicles' motion; rows are written
  // for the frames with pedestrians.
  std::set<int64_t> all_frames = frames;
  for (const auto& [f, v] : veh_at) all_frames.insert(f);
  for (const int64_t f : all_frames) {
    const auto pit = ped_at.find(f);
    const auto vit = veh_at.find(f);
    const std::vector<const track::MotRecord*> none;
    const auto& pr = pit == ped_at.end() ? none : pit->second;
    const auto& vr = vit == veh_at.end() ? none : vit->second;
    std::vector<features::FeatureValues> values(pr.size(), features::NanFeatureValues());
    if (o.mode == "pcnc") {
      features::PcncFrame fr;
      fr.frame = f - 1;
      fr.fps = o.fps;
      for (const auto* r : pr) fr.pedestrians.push_back({r->id, r->box, {}});
      for (const auto* r : vr) fr.vehicles.push_back({r->id, r->box});
      pcnc.Process(fr, &ps);
      for (size_t i = 0; i < pr.size(); ++i) features::StorePcncScalars(ps[i], &values[i]);
    } else {
      features::MetricFrame fr;
      fr.frame = f - 1;
      fr.t_us = static_cast<int64_t>(std::llround((f - 1) * 1e6 / o.fps));
      for (const auto* r : pr) fr.pedestrians.push_back({r->id, r->box, nullptr});
      for (const auto* r : vr) fr.vehicles.push_back({r->id, core::ObjectClass::kCar, r->box});
      metric.Process(fr, &ms);
      for (size_t i = 0; i < pr.size(); ++i) {
        const features::FeatureValues enc = features::EncodeFeatureValues(ms[i].m);
        std::copy(enc.begin() + features::kNumPoseFeatureValues, enc.end(),
                  values[i].begin() + features::kNumPoseFeatureValues);
      }
    }
    for (size_t i = 0; i < pr.size(); ++i) rows.push_back({pr[i]->id, f - 1, values[i], false});
    rep.rows += static_cast<int64_t>(pr.size());
    ++rep.frames;
  }
  WriteSorted(&rows, video, &csv);
  if (peds.stats.skipped > 0)
    rep.skipped = o.pedestrians + ": " + track::DescribeReadStats(peds.stats);
  if (vehicles.stats.skipped > 0)
    rep.skipped += (rep.skipped.empty() ? "" : "; ") + o.vehicles + ": " +
                   track::DescribeReadStats(vehicles.stats);
  return rep;
}

ExtractReport ExtractFromVideo(const ExtractVideoOptions& o,
                               const std::function<void(int64_t, int64_t)>& progress) {
  pipeline::PipelineConfig cfg = pipeline::LoadRunConfig(o.site, o.config);
  if (!o.mode.empty()) cfg.scene.mode = o.mode;
  cfg.intent.enabled = false;  // rows for labelling: no model needed
  io::VideoSourceConfig sc;
  sc.uri = o.video;
  auto source = io::VideoSource::Open(sc);
  site::CheckImageSize(*cfg.site, source->Width(), source->Height(), o.video);
  cfg.source_fps = source->Fps();
  auto pipeline = pipeline::Pipeline::Create(cfg);
  features::FeatureCsvOptions co;
  co.crossing = features::FeatureCsvOptions::Crossing::kEmpty;
  features::FeatureCsvWriter csv(o.out, co);
  const std::string video = o.video_id.empty() ? Stem(o.video) : o.video_id;
  ExtractReport rep;
  std::set<int> ids;
  std::vector<Row> rows;
  core::Frame frame;
  int64_t total = source->FrameCount();
  if (o.max_frames >= 0 && (total < 0 || o.max_frames < total)) total = o.max_frames;
  while ((o.max_frames < 0 || rep.frames < o.max_frames) && source->Read(&frame)) {
    const core::FrameResult r = pipeline->Process(frame);
    for (const auto& p : r.pedestrians) {
      rows.push_back({p.track_id, r.frame_index, p.features, p.has_pose});
      ids.insert(p.track_id);
      ++rep.rows;
    }
    ++rep.frames;
    if (progress) progress(rep.frames, total);
  }
  WriteSorted(&rows, video, &csv);
  rep.pedestrian_tracks = static_cast<int64_t>(ids.size());
  return rep;
}

}  // namespace p2cws::runner
