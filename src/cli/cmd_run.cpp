// `p2cws run --input URI --out DIR [--site S]`: the main job (runner::RunVideo, src/service/
// run.h): annotated video, frames.jsonl, features.csv (with a site) and summary.json.
#include <cstdio>

#include "cli/command.h"
#include "cli/progress.h"
#include "runner/run.h"

namespace p2cws::cli {
namespace {

void RunMain(const runner::RunOptions& a) {
  std::unique_ptr<ProgressBar> bar;
  const nlohmann::json s = runner::RunVideo(a, [&](int64_t done, int64_t total, double fps) {
    if (!bar) bar = std::make_unique<ProgressBar>("run", total);
    char text[32];
    std::snprintf(text, sizeof(text), "%.1f fps", fps);
    bar->Update(done, text);
  });
  if (bar) bar->Finish();
  std::printf("\nframes %lld in %.1f s: %.2f FPS (2-core CPU figures: see docs/PERFORMANCE.md)\n",
              s["frames"].get<long long>(), s["wall_s"].get<double>(), s["fps"].get<double>());
  for (const auto& [name, st] : s["stages"].items()) {
    std::printf("  %-7s %8.1f ms/frame  (%lld calls, %.1f ms each, %lld failures)\n", name.c_str(),
                st["ms_per_frame"].get<double>(), st["calls"].get<long long>(),
                st["ms_per_call"].get<double>(), st["failures"].get<long long>());
  }
  std::printf(
      "  person detections %lld, poses %lld, confirmed tracks %lld, undecodable frames "
      "skipped %lld\n",
      s["person_detections"].get<long long>(), s["poses"].get<long long>(),
      s["confirmed_tracks"].get<long long>(), s["decode_failures"].get<long long>());
  if (!s["site"].get<std::string>().empty()) {
    std::printf(
        "  features (%s): %lld pedestrian rows over %lld tracks; P(crossing) %s: %lld "
        "rows over %lld tracks\n",
        s["feature_mode"].get<std::string>().c_str(), s["pedestrian_rows"].get<long long>(),
        s["pedestrian_tracks"].get<long long>(), s["intent"].get<bool>() ? "on" : "off",
        s["p_cross_rows"].get<long long>(), s["p_cross_tracks"].get<long long>());
  }
  if (s["warnings"].is_object()) {
    const auto& w = s["warnings"];
    std::printf(
        "  warnings: %lld conflicts (max level: %lld advisory, %lld warning, %lld imminent)\n",
        w["conflicts"].get<long long>(), w["conflicts_by_max_level"]["advisory"].get<long long>(),
        w["conflicts_by_max_level"]["warning"].get<long long>(),
        w["conflicts_by_max_level"]["imminent"].get<long long>());
  }
  std::printf("outputs:\n");
  for (const auto& [k, v] : s["outputs"].items())
    std::printf("  %s\n", v.get<std::string>().empty() ? "(no video: --no-video)"
                                                       : v.get<std::string>().c_str());
}

CommandRegistrar reg("run", [](CLI::App& app) {
  auto a = std::make_shared<runner::RunOptions>();
  auto* cmd = app.add_subcommand(
      "run", "Run the pipeline over a video: annotated video, JSON Lines per frame, features");
  cmd->add_option(
      "--input", a->input,
      "Video file, image folder, image, cam:N, rtsp:// URL or demo (default: the bundled "
      "demo video, Debian opencv-doc's vtest.avi)");
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--site", a->site,
                  "Site file (docs/SITE.md): crosswalks, regions, homography, and optionally the "
                  "detector/pose/tracker/features/intent sections. Enables features, orientation "
                  "and P(crossing) per pedestrian");
  cmd->add_option("--config", a->config,
                  "Run config YAML whose sections override the site file's (without --site: the "
                  "only config; a site file works here too)");
  cmd->add_option("--intent", a->intent_model,
                  "Intention model file (default: intent.model of the site, else the best-nostate "
                  "model setup trains)");
  cmd->add_flag("--no-intent", a->no_intent, "Features only, no intention model");
  cmd->add_flag("--sequential", a->sequential,
                "One pipeline thread (detection, then pose, per frame). Default: the next "
                "frame's detection and a share of the pose crops run on a second thread, with "
                "the same results (docs/PERFORMANCE.md)");
  cmd->add_option(
      "--vehicle-reports", a->vehicle_reports,
      "Recorded OBU vehicle reports (JSON Lines: id, t_s, x_m/y_m or lat/lon, "
      "speed_mps, heading_compass_deg), replayed in video time into the warning engine and "
      "fused with the camera's vehicle tracks");
  cmd->add_option("--signals", a->signals,
                  "Signal states (JSON Lines {\"t_s\", \"group\", \"state\": red|amber|green}), "
                  "replayed in video time into the warning engine (the site's lanes' and "
                  "crosswalks' signal_group)");
  cmd->add_option("--pcap", a->pcap,
                  "Also write the ETSI DENMs / CPMs the RSU would send (pcap, GeoNetworking; needs "
                  "the site's reference_position)");
  cmd->add_option("--security", a->security_dir,
                  "Sign the --pcap messages (IEEE 1609.2): folder with at.cert, at.key, root.cert, "
                  "aa.cert (p2cws pki init)");
  cmd->add_option("--max-frames", a->max_frames, "Stop after N frames (N >= 0)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--pose-variant", a->pose_variant, "BlazePose lite | full | heavy");
  cmd->add_option("--threads", a->threads,
                  "Inference threads, set once for the run (0: OpenCV's default)");
  cmd->add_flag("--no-video", a->no_video, "Do not write the annotated video nor the clips");
  cmd->add_flag("--no-pose", a->no_pose, "Skip 3D pose estimation");
  cmd->add_flag("--no-track", a->no_track, "Skip tracking (poses then follow raw detections)");
  cmd->callback([a] { RunMain(*a); });
});

}  // namespace
}  // namespace p2cws::cli
