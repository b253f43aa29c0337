// `p2cws extract`: PCNC-format feature rows for a site's own footage (service/extract.h), from
// MOTChallenge track files or by running the pipeline on a video.
#include <cstdio>

#include "cli/command.h"
#include "cli/progress.h"
#include "core/error.h"
#include "runner/extract.h"

namespace p2cws::cli {
namespace {

struct ExtractArgs {
  std::string pedestrians, vehicles, video, site, config, out, mode, video_id;
  double fps = 0;
  int64_t max_frames = -1;
};

void ExtractMain(const ExtractArgs& a) {
  if (a.pedestrians.empty() == a.video.empty())
    throw core::Error("extract: give either --pedestrians PED.txt (track files) or --video V");
  runner::ExtractReport rep;
  if (!a.pedestrians.empty()) {
    if (!(a.fps > 0))
      throw core::Error("extract: --fps is required with --pedestrians (the video's frame rate)");
    runner::ExtractTracksOptions o;
    o.pedestrians = a.pedestrians;
    o.vehicles = a.vehicles;
    o.site = a.site;
    o.fps = a.fps;
    o.out = a.out;
    o.mode = a.mode.empty() ? "pcnc" : a.mode;
    o.video_id = a.video_id;
    rep = runner::ExtractFromTracks(o);
  } else {
    if (!a.vehicles.empty())
      throw core::Error("extract: --vehicles goes with --pedestrians, not --video");
    runner::ExtractVideoOptions o;
    o.video = a.video;
    o.site = a.site;
    o.config = a.config;
    o.out = a.out;
    o.mode = a.mode;
    o.video_id = a.video_id;
    o.max_frames = a.max_frames;
    std::unique_ptr<ProgressBar> bar;
    rep = runner::ExtractFromVideo(o, [&](int64_t done, int64_t total) {
      if (!bar) bar = std::make_unique<ProgressBar>("extract", total);
      bar->Update(done, "");
    });
    if (bar) bar->Finish();
  }
  std::printf("%lld rows, %lld pedestrian tracks, %lld frames -> %s\n",
              static_cast<long long>(rep.rows), static_cast<long long>(rep.pedestrian_tracks),
              static_cast<long long>(rep.frames), a.out.c_str());
  if (!rep.skipped.empty()) std::printf("skipped input lines: %s\n", rep.skipped.c_str());
}

CommandRegistrar reg("extract", [](CLI::App& app) {
  auto a = std::make_shared<ExtractArgs>();
  auto* cmd = app.add_subcommand(
      "extract",
      "Write PCNC-format feature rows (docs/FEATURES.md) for a site's own footage, to label and "
      "train on:\n  p2cws extract --pedestrians PED.txt [--vehicles VEH.txt] --site S.yaml --fps F "
      "--out OUT.csv [--features pcnc|metric]\n  p2cws extract --video V --site S.yaml --out "
      "OUT.csv");
  cmd->add_option("--pedestrians", a->pedestrians,
                  "MOTChallenge track file of pedestrians (frame,id,left,top,width,height,...; "
                  "frame 1-based)");
  cmd->add_option("--vehicles", a->vehicles, "MOTChallenge track file of vehicles (optional)");
  cmd->add_option("--video", a->video,
                  "Or: a video to run the pipeline on (fills the pose columns)");
  cmd->add_option("--site", a->site, "Site file (docs/SITE.md)")->required();
  cmd->add_option("--config", a->config, "With --video: run config over the site's sections");
  cmd->add_option("--fps", a->fps, "Frame rate of the video the track files come from");
  cmd->add_option("--out", a->out, "Output CSV")->required();
  cmd->add_option("--features", a->mode,
                  "pcnc (default: the PCNC reference's arithmetic, for PCNC-trained models) | "
                  "metric (the paper's equations in metres)");
  cmd->add_option("--video-id", a->video_id,
                  "Value of the `video` column (default: the input's file stem)");
  cmd->add_option("--max-frames", a->max_frames, "With --video: stop after N frames (N >= 0)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([a] { ExtractMain(*a); });
});

}  // namespace
}  // namespace p2cws::cli
