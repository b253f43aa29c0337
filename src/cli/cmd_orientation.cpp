// `p2cws orientation --image F [--box x,y,w,h] [--json]`: body and head orientation of each
// pedestrian in one image (or of the given box), in the paper's angle convention (0 = facing
// image-left, 90 = away from the camera, 180 = image-right, 270 = towards the camera; see
// docs/ORIENTATION.md), with the 3D vectors of eqs. (3)-(4) in BlazePose's world frame.
//
// F is an image file or `<video>#<frame>` (e.g. vtest.avi#120, the bundled demo video by name).
// Without --box the detector finds the people first. Exit status: 0 with at least one
// orientation, 1 when the image has no person (or no pose), 2 on bad input (box outside the
// image, unreadable file). The work is eval::EstimateImageOrientation()
// (src/eval/orientation_image.h); this file parses and prints.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>

#include "cli/command.h"
#include "eval/orientation_image.h"

namespace p2cws::cli {
namespace {

void PrintLine(const char* what, const std::optional<orientation::OrientationLine>& l,
               const std::optional<double>& deg) {
  if (!l || !deg) {
    std::printf("   %s: degenerate landmarks\n", what);
    return;
  }
  std::printf("   %s %6.1f deg (%s)  direction %+.3f %+.3f %+.3f  at %+.3f %+.3f %+.3f m\n", what,
              *deg, orientation::FacingName(*deg), l->direction_world.x, l->direction_world.y,
              l->direction_world.z, l->origin_world_m.x, l->origin_world_m.y, l->origin_world_m.z);
}

void PrintText(const eval::ImageOrientation& o) {
  std::printf("%s: %dx%d, %zu person box(es), BlazePose %s\n", o.image.c_str(), o.width, o.height,
              o.people.size(), o.pose_variant.c_str());
  if (o.people.empty()) std::printf("no person detected\n");
  for (size_t i = 0; i < o.people.size(); ++i) {
    const auto& r = o.people[i];
    std::printf("#%zu box %.0f,%.0f,%.0f,%.0f", i, r.box.x, r.box.y, r.box.w, r.box.h);
    if (!r.pose) {
      std::printf("  no pose (pose flag below %.2f)\n", o.min_pose_score);
      continue;
    }
    std::printf("  pose %.2f\n", r.pose->pose_score);
    PrintLine("body", r.body, r.body_deg);
    if (r.body_calibrated_deg)
      std::printf("   body calibrated %6.1f deg\n", *r.body_calibrated_deg);
    PrintLine("head", r.head, r.head_deg);
  }
}

void Run(const eval::ImageOrientationOptions& a, bool json) {
  if (json) {  // stdout carries exactly one JSON object: send the log to stderr
    auto logger = spdlog::stderr_color_mt("p2cws-stderr");
    logger->set_level(spdlog::get_level());
    spdlog::set_default_logger(logger);
  }
  const eval::ImageOrientation o = eval::EstimateImageOrientation(a);
  if (o.with_orientation == 0) ExitCode() = 1;
  if (json) {
    std::cout << o.ToJson().dump() << "\n";
  } else {
    PrintText(o);
  }
}

CommandRegistrar reg("orientation", [](CLI::App& app) {
  auto a = std::make_shared<eval::ImageOrientationOptions>();
  auto json = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand(
      "orientation",
      "Body and head orientation (paper eqs. 3-4, degrees in the paper's convention) of each "
      "pedestrian in an image");
  cmd->add_option("--image", a->image, "Image file, or <video>#<frame> (e.g. vtest.avi#120)")
      ->required();
  cmd->add_option("--box", a->box, "Only this person box, x,y,w,h pixels (no detector)");
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->add_option("--config", a->config, "Run config YAML (detector:, pose: sections)");
  cmd->add_option("--pose-variant", a->variant, "lite | full | heavy");
  cmd->add_option("--min-pose-score", a->min_pose_score, "Pose flag threshold [0,1]");
  cmd->add_option("--score", a->score, "Detector score threshold [0,1]");
  cmd->add_option("--calibration", a->calibration,
                  "Calibration JSON from `eval orientation --save-calibration`; adds the "
                  "calibrated body angle");
  cmd->add_option("--camera", a->camera,
                  "Camera name for a per-camera calibration (default: the video's file name)");
  cmd->add_option("--out-image", a->out_image, "Write the image with boxes and facing arrows");
  cmd->callback([a, json] { Run(*a, *json); });
});

}  // namespace
}  // namespace p2cws::cli
