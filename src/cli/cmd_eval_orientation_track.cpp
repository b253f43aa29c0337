// `p2cws eval orientation-track --list L.csv --site S.yaml`: per-frame vs per-track body
// orientation on labelled video frames (service/orientation_track_eval.h).
#include <cstdio>

#include "cli/command.h"
#include "cli/progress.h"
#include "eval/orientation_track_eval.h"

namespace p2cws::cli {
namespace {

CommandRegistrar reg("eval orientation-track", [](CLI::App& app) {
  auto o = std::make_shared<eval::TrackOrientationEvalOptions>();
  auto json = std::make_shared<bool>(false);
  auto* cmd = SubcommandGroup(app, "eval", "Evaluate a stage's output against ground truth")
                  ->add_subcommand("orientation-track",
                                   "Body orientation per frame vs smoothed over the track (and "
                                   "fused with the motion direction) on labelled video frames");
  cmd->add_option("--list", o->list_csv, "Labelled people: video#frame,x,y,w,h,orientation_deg")
      ->required();
  cmd->add_option("--site", o->site, "Site file of the video")->required();
  cmd->add_option("--pose-variant", o->pose_variant, "BlazePose lite | full | heavy")
      ->capture_default_str();
  cmd->add_option("--min-iou", o->min_iou, "Label box to track box overlap")->capture_default_str();
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->callback([o, json] {
    std::unique_ptr<ProgressBar> bar;
    const auto ev = eval::EvaluateTrackOrientation(*o, [&](int64_t d, int64_t t) {
      if (!bar) bar = std::make_unique<ProgressBar>("orientation-track", t);
      bar->Update(d, "");
    });
    if (bar) bar->Finish();
    if (*json) {
      std::printf("%s\n", ev.ToJson().dump(2).c_str());
      return;
    }
    std::printf("%d labelled people, %d matched to a pedestrian track\n", ev.people, ev.matched);
    std::printf("%-44s %9s %7s %7s %8s\n", "estimate", "estimated", "Acc22.5", "Acc45", "MAE deg");
    for (const auto& r : ev.rows)
      std::printf("%-44s %9d %7.1f %7.1f %8.1f\n", r.name.c_str(), r.score.estimated,
                  r.score.accuracy_pct[0], r.score.accuracy_pct[1], r.score.mae_deg);
  });
});

}  // namespace
}  // namespace p2cws::cli
