// `p2cws eval orientation (--list FILE.csv | --tud DIR) [--json]`: the paper's orientation
// evaluation (Sec. VI-A, Table IV): BlazePose on each labelled box -> eq. (4) -> the paper's
// angle, scored with Acc 22.5 / Acc 45 / MAE (circular error), the FPS of the whole
// orientation step (crop -> pose -> angle) at 1 and 2 threads, and Fig. 8 as PNGs.
//
// Calibration (beyond the paper): `--calibrate FILE` fits a sign / offset / camera pitch on a
// different labelled list (a list CSV or a TUD .al such as viewpoints_validate.al), `--save-
// calibration OUT.json` keeps it, `--calibration IN.json` applies a saved one. Raw and
// calibrated figures are both reported. The evaluation, its checks and its files are
// eval::RunOrientationEvaluation() (src/eval/orientation_eval_run.h); this file parses and
// prints.
//
// `eval` is shared with other files (`eval mot`): whichever registrar runs first creates it.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>

#include "cli/command.h"
#include "eval/orientation_eval_run.h"

namespace p2cws::cli {
namespace {

using eval::PaperTableIv;

CLI::App* EvalGroup(CLI::App& app) {
  return SubcommandGroup(app, "eval", "Evaluate a stage's output against ground truth");
}

void PrintRow(const char* label, const eval::OrientationScore& s) {
  std::printf("%-22s %9.1f %9.1f %8.1f %10.1f %8d\n", label, s.accuracy_pct[0], s.accuracy_pct[1],
              s.mae_deg, s.mae_found_deg, s.misses);
}

void PrintText(const eval::OrientationEvalResult& r) {
  const auto& raw = r.raw;
  std::printf("orientation on %s: %d people, %d estimated, %d misses (BlazePose %s, eq. 4)\n",
              r.source.c_str(), raw.people, raw.estimated, raw.misses, r.pose_variant.c_str());
  std::printf("%-22s %9s %9s %8s %10s %8s\n", "", "Acc22.5%", "Acc45%", "MAE", "MAE(est)",
              "misses");
  PrintRow("raw (paper axis)", raw);
  if (r.calibrated) {
    PrintRow("calibrated", *r.calibrated);
    const auto& g = r.calibration->global;
    std::printf("  calibration (fitted on %s): sign %+d, offset %+.1f deg, pitch %.0f deg\n",
                r.calibration->fitted_on.c_str(), g.sign, g.offset_deg, g.pitch_deg);
  }
  if (r.tud) {
    std::printf("%-22s %9.1f %9.1f %8.1f %10s %8s\n", "paper, Table IV", PaperTableIv::kAcc22_5,
                PaperTableIv::kAcc45, PaperTableIv::kMaeDeg, "", "");
  }
  std::printf("errors: median %.1f, min %.2f, max %.2f deg; a miss adds %.0f deg to the MAE\n",
              raw.median_deg, raw.min_deg, raw.max_deg, r.miss_error_deg);
  for (const auto& t : r.timings) {
    std::printf("orientation step (crop -> pose -> angle): %.1f FPS at %d thread%s (%d people)\n",
                t.Fps(), t.threads, t.threads == 1 ? "" : "s", t.people);
  }
  if (r.tud)
    std::printf("paper, Table IV: %.2f FPS (VIBE; its hardware differs)\n", PaperTableIv::kFps);
  for (const auto& p : r.plots) std::printf("wrote %s\n", p.c_str());
}

// With --json stdout carries exactly one JSON object: send the log to stderr.
void LogToStderr() {
  auto logger = spdlog::stderr_color_mt("p2cws-stderr");
  logger->set_level(spdlog::get_level());
  spdlog::set_default_logger(logger);
}

void Run(const eval::OrientationEvalOptions& a, bool json) {
  if (json) LogToStderr();
  const eval::OrientationEvalResult r = eval::RunOrientationEvaluation(a);
  if (json) {
    std::cout << r.ToJson().dump() << "\n";
  } else {
    PrintText(r);
  }
  for (const auto& failure : r.floor_failures) {
    spdlog::error("{}", failure);
    ExitCode() = 1;
  }
}

CommandRegistrar reg("eval_orientation", [](CLI::App& app) {
  auto a = std::make_shared<eval::OrientationEvalOptions>();
  auto json = std::make_shared<bool>(false);
  auto* cmd = EvalGroup(app)->add_subcommand(
      "orientation",
      "Orientation recognition as in the paper's Table IV: Acc 22.5 / Acc 45 (percent), MAE "
      "(deg), FPS, Fig. 8 PNGs; optional calibration fitted on another list");
  auto* src = cmd->add_option_group("source", "what to score");
  src->add_option("--list", a->list,
                  "List CSV image,x,y,w,h,orientation_deg[,camera] (paper convention; image may "
                  "be <video>#<frame>)");
  src->add_option("--tud", a->tud,
                  "TUD Multiview Pedestrians folder: viewpoints_test.al + "
                  "finalMeanAnnotationTUD.csv (Hara et al.) + test/*.png");
  src->require_option(1);
  cmd->add_flag("--json", *json,
                "One JSON object: people, acc22_5, acc45 (percent), mae_deg, fps, ...");
  cmd->add_option("--pose-variant", a->variant, "BlazePose lite | full | heavy")
      ->capture_default_str();
  cmd->add_option("--min-pose-score", a->min_pose_score, "Pose flag below this is a miss [0,1]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--threads", a->threads, "Thread counts to time the orientation step at")
      ->capture_default_str();
  cmd->add_option("--plots", a->plots, "Folder for the Fig. 8 PNGs")->capture_default_str();
  cmd->add_flag("--no-plots", a->no_plots, "Do not write the PNGs");
  cmd->add_option("--per-person", a->per_person, "Write a CSV of every person's result");
  cmd->add_option("--miss-error-deg", a->miss_error_deg,
                  "MAE contribution of a person without an estimate")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  cmd->add_option("--calibrate", a->calibrate,
                  "Fit a calibration on this other labelled list: a list CSV, a TUD .al, or a "
                  "TUD folder (its viewpoints_validate.al); never the scored list");
  cmd->add_option("--fit", a->fit, "What --calibrate fits: any of sign,offset,pitch")
      ->capture_default_str();
  cmd->add_option("--min-camera-people", a->min_camera_people,
                  "Fit a per-camera calibration for cameras with at least this many people")
      ->capture_default_str();
  cmd->add_option("--save-calibration", a->save_calibration, "Write the fitted calibration JSON");
  cmd->add_option("--calibration", a->calibration, "Apply a saved calibration JSON");
  cmd->add_option("--tud-sign", a->tud_sign, "paper = sign * Hara + offset (1 or -1)")
      ->capture_default_str();
  cmd->add_option("--tud-offset-deg", a->tud_offset_deg, "paper = sign * Hara + offset")
      ->capture_default_str();
  cmd->add_flag("--tud-bins-only", a->tud_bins_only,
                "Score against TUD's 8 viewpoint bins, (id-1)*45, instead of Hara's angles");
  cmd->add_option("--min-acc45", a->min_acc45, "Exit 1 when (calibrated) Acc 45 % is below");
  cmd->add_option("--max-mae", a->max_mae, "Exit 1 when the (calibrated) MAE is above");
  cmd->callback([a, json] { Run(*a, *json); });
});

}  // namespace
}  // namespace p2cws::cli
