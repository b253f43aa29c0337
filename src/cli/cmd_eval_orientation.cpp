// `p2cws eval orientation (--list FILE.csv | --tud DIR) [--json]`: the paper's orientation
// evaluation (Sec. VI-A, Table IV): BlazePose on each labelled box -> eq. (4) -> the paper's
// angle, scored with Acc 22.5 / Acc 45 / MAE (circular error), the FPS of the whole
// orientation step (crop -> pose -> angle) at 1 and 2 threads, and Fig. 8 as PNGs.
//
// Calibration (beyond the paper): `--calibrate FILE` fits a sign / offset / camera pitch on a
// different labelled list (a list CSV or a TUD .al such as viewpoints_validate.al), `--save-
// calibration OUT.json` keeps it, `--calibration IN.json` applies a saved one. Raw and
// calibrated figures are both reported. Fitting and scoring on the same list is refused: the
// same file, the same content, or any shared person (image + box).
//
// `eval` is shared with other files (`eval mot`): whichever registrar runs first creates it.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <set>
#include <sstream>

#include "orientation/orientation.h"
#include "eval/orientation_dataset.h"
#include "eval/orientation_eval.h"
#include "eval/orientation_plot.h"
#include "cli/command.h"
#include "core/error.h"
#include "core/paths.h"
#include "pose/pose_estimator.h"

namespace p2cws::cli {
namespace {

// Table IV, "Ours", on the 309 TUD test people.
constexpr double kPaperAcc22 = 54.1, kPaperAcc45 = 89.3, kPaperMae = 23.4, kPaperFps = 100.53;
constexpr int kMaxLoggedProblems = 20;

CLI::App* EvalGroup(CLI::App& app) {
  return SubcommandGroup(app, "eval", "Evaluate a stage's output against ground truth");
}

struct EvalArgs {
  std::string list, tud, calibrate, calibration, save_calibration, plots = "out/orientation";
  std::string per_person, variant = "full", fit = "sign,offset,pitch", threads = "1,2";
  bool json = false, no_plots = false, tud_bins_only = false;
  float min_pose_score = 0.5f;
  double miss_error_deg = 90, tud_offset_deg = 0, min_acc45 = -1, max_mae = -1;
  int tud_sign = 1, min_camera_people = 8;
};

// A labelled list and where it came from (the file used for the same-list checks).
struct Dataset {
  std::string name, file;
  std::vector<eval::OrientationSample> samples;
  bool tud = false;
};

std::string CanonicalPath(const std::string& p) {
  char buf[4096];
  return ::realpath(p.c_str(), buf) ? std::string(buf) : p;
}

bool IsDir(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// mkdir -p
void MakeDirs(const std::string& dir) {
  for (size_t at = 1; at <= dir.size(); ++at) {
    if (at != dir.size() && dir[at] != '/') continue;
    const std::string part = dir.substr(0, at);
    if (!IsDir(part) && ::mkdir(part.c_str(), 0755) != 0 && !IsDir(part)) {
      throw core::Error("--plots: cannot create folder '" + part + "'");
    }
  }
}

Dataset LoadTudAl(const std::string& al, const EvalArgs& a) {
  eval::TudConvention conv;
  conv.sign = a.tud_sign;
  conv.offset_deg = a.tud_offset_deg;
  conv.bins_only = a.tud_bins_only;
  const std::string dir = al.find('/') == std::string::npos ? "." : al.substr(0, al.rfind('/'));
  eval::TudLoadReport rep;
  Dataset d;
  d.samples = eval::LoadTud(al, dir + "/finalMeanAnnotationTUD.csv", conv, &rep);
  d.name = al;
  d.file = al;
  d.tud = true;
  spdlog::info("{}: {} images, {} people{}", al, rep.images, rep.people,
               a.tud_bins_only ? " (8-bin ids only)" : "");
  if (rep.bin_checked > 0) {
    spdlog::info(
        "{}: Hara's angle lies within 22.5 deg of the 8-bin centre (id-1)*45 for {} of "
        "{} people (a check of the .al / CSV order)",
        al, rep.bin_agree, rep.bin_checked);
  }
  if (rep.without_hara > 0) {
    spdlog::warn("{}: {} people have no Hara angle (scored as misses)", al, rep.without_hara);
  }
  for (const auto& w : rep.warnings) spdlog::warn("{}", w);
  return d;
}

// A folder is a TUD layout: its test split is scored, its validation split calibrates.
Dataset LoadDataset(const std::string& what, const EvalArgs& a, bool calibrating) {
  if (IsDir(what)) {
    return LoadTudAl(what + (calibrating ? "/viewpoints_validate.al" : "/viewpoints_test.al"), a);
  }
  if (what.size() > 3 && what.compare(what.size() - 3, 3, ".al") == 0) return LoadTudAl(what, a);
  Dataset d;
  d.samples = eval::LoadOrientationList(what);
  d.name = d.file = what;
  return d;
}

struct Prediction {
  std::optional<cv::Point3d> body_dir;  // eq. (4) unit normal, world frame
  std::string problem;                  // why there is none
};

struct StepTiming {
  int threads = 0;
  int people = 0;      // people timed (images readable, box inside)
  double seconds = 0;  // crop + pose + angle, summed
  double Fps() const { return seconds > 0 ? people / seconds : 0; }
};

// The orientation step on every sample: crop -> BlazePose -> eq. (4) -> angle. Image decoding
// is outside the timed part (the paper's FPS is of the orientation step, not of file I/O).
std::vector<Prediction> RunStep(const Dataset& d, eval::SampleImages& images,
                                pose::PoseEstimator& pose, int threads, StepTiming* timing) {
  cv::setNumThreads(threads);
  std::vector<Prediction> out(d.samples.size());
  timing->threads = threads;
  bool warmed = false;
  for (size_t i = 0; i < d.samples.size(); ++i) {
    const auto& s = d.samples[i];
    Prediction& p = out[i];
    if (!s.problem.empty()) {
      p.problem = s.problem;
      continue;
    }
    std::string err;
    const cv::Mat img = images.Get(s, &err);
    if (img.empty()) {
      p.problem = s.where + ": " + err;
      continue;
    }
    if (core::ClipBox(s.box, img.cols, img.rows).Area() <= 0) {
      char buf[160];
      std::snprintf(buf, sizeof buf, ": box %.0f,%.0f,%.0f,%.0f lies outside the %dx%d image",
                    s.box.x, s.box.y, s.box.w, s.box.h, img.cols, img.rows);
      p.problem = s.where + buf;
      continue;
    }
    if (!warmed) {  // first inference allocates; keep it out of the timing
      pose.Estimate(img, s.box);
      warmed = true;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const auto est = pose.Estimate(img, s.box);
    std::optional<orientation::OrientationLine> body;
    if (est) body = orientation::BodyOrientation(*est);
    std::optional<double> angle;
    if (body) angle = orientation::PaperAngleDeg(body->direction_world);
    timing->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++timing->people;
    if (!est) {
      p.problem = s.where + ": no pose (pose flag below the threshold; is there a person?)";
    } else if (!angle) {
      p.problem = s.where + ": degenerate shoulder/hip landmarks";
    } else {
      p.body_dir = body->direction_world;
    }
  }
  return out;
}

void LogProblems(const std::string& name, const std::vector<Prediction>& preds) {
  int n = 0;
  for (const auto& p : preds) {
    if (p.problem.empty()) continue;
    if (n < kMaxLoggedProblems) spdlog::warn("miss: {}", p.problem);
    ++n;
  }
  if (n > kMaxLoggedProblems) {
    spdlog::warn("... and {} more misses in {}", n - kMaxLoggedProblems, name);
  }
}

std::vector<std::optional<double>> Angles(const Dataset& d, const std::vector<Prediction>& preds,
                                          const eval::CalibrationSet* cal) {
  std::vector<std::optional<double>> out(preds.size());
  for (size_t i = 0; i < preds.size(); ++i) {
    if (!preds[i].body_dir) continue;
    out[i] = cal ? eval::CalibratedAngleDeg(*preds[i].body_dir, cal->For(d.samples[i].camera))
                 : orientation::PaperAngleDeg(*preds[i].body_dir);
  }
  return out;
}

std::vector<double> Truth(const Dataset& d) {
  std::vector<double> t;
  for (const auto& s : d.samples) t.push_back(s.truth_deg);
  return t;
}

eval::CalibrationFitConfig ParseFit(const std::string& text, bool* per_camera_pitch) {
  eval::CalibrationFitConfig c;
  c.fit_sign = c.fit_offset = c.fit_pitch = false;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "sign")
      c.fit_sign = true;
    else if (item == "offset")
      c.fit_offset = true;
    else if (item == "pitch")
      c.fit_pitch = true;
    else if (!item.empty()) {
      throw core::Error("--fit: '" + item + "' is not one of sign, offset, pitch");
    }
  }
  if (!c.fit_sign && !c.fit_offset && !c.fit_pitch) throw core::Error("--fit: nothing to fit");
  *per_camera_pitch = c.fit_pitch;
  return c;
}

std::vector<int> ParseThreads(const std::string& text) {
  std::vector<int> t;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 1 || v > 256) {
      throw core::Error("--threads: '" + item + "' is not a thread count (e.g. 1,2)");
    }
    t.push_back(static_cast<int>(v));
  }
  if (t.empty()) throw core::Error("--threads: empty");
  return t;
}

// Refuses a calibration that was fitted on (part of) the scored list.
void CheckNotFittedOn(const eval::CalibrationSet& cal, const std::string& cal_source,
                      const Dataset& scored) {
  if (!cal.fitted_on.empty() && CanonicalPath(cal.fitted_on) == CanonicalPath(scored.file)) {
    throw core::Error(cal_source + " was fitted on '" + cal.fitted_on +
                      "', the list being scored: fit it on a different list");
  }
  if (!cal.fitted_on_content_hash.empty() &&
      cal.fitted_on_content_hash == eval::FileContentHash(scored.file)) {
    throw core::Error(cal_source + " was fitted on a file with the same content as '" +
                      scored.file + "': fit it on a different list");
  }
  const std::set<std::string> fitted(cal.fitted_sample_keys.begin(), cal.fitted_sample_keys.end());
  int shared = 0;
  std::string example;
  for (const auto& s : scored.samples) {
    if (fitted.count(eval::SampleKey(s))) {
      if (example.empty()) example = eval::SampleKey(s);
      ++shared;
    }
  }
  if (shared > 0) {
    throw core::Error(cal_source + " was fitted on " + std::to_string(shared) +
                      " of the people being scored (e.g. " + example +
                      "): calibrate on a disjoint list");
  }
}

eval::CalibrationSet FitOn(const Dataset& d, const std::vector<Prediction>& preds,
                               const EvalArgs& a) {
  bool fit_pitch = false;
  const eval::CalibrationFitConfig fit = ParseFit(a.fit, &fit_pitch);
  eval::CalibrationSet set;
  set.fitted_on = d.file;
  set.fitted_on_content_hash = eval::FileContentHash(d.file);
  std::map<std::string, std::pair<std::vector<cv::Point3d>, std::vector<double>>> by_camera;
  std::vector<cv::Point3d> dirs;
  std::vector<double> truth;
  for (size_t i = 0; i < d.samples.size(); ++i) {
    set.fitted_sample_keys.push_back(eval::SampleKey(d.samples[i]));
    if (!preds[i].body_dir || !std::isfinite(d.samples[i].truth_deg)) continue;
    dirs.push_back(*preds[i].body_dir);
    truth.push_back(d.samples[i].truth_deg);
    auto& cam = by_camera[d.samples[i].camera];
    cam.first.push_back(*preds[i].body_dir);
    cam.second.push_back(d.samples[i].truth_deg);
  }
  set.global = eval::FitCalibration(dirs, truth, fit);
  if (by_camera.size() > 1) {
    for (const auto& [name, data] : by_camera) {
      if (static_cast<int>(data.first.size()) < a.min_camera_people) {
        spdlog::info("calibration: camera '{}' has {} people (< {}), uses the global fit", name,
                     data.first.size(), a.min_camera_people);
        continue;
      }
      set.per_camera[name] = eval::FitCalibration(data.first, data.second, fit);
    }
  }
  spdlog::info(
      "calibration fitted on {} ({} people): sign {:+d}, offset {:+.1f} deg, pitch "
      "{:.0f} deg; MAE there {:.1f} -> {:.1f} deg",
      d.name, set.global.fitted_people, set.global.sign, set.global.offset_deg,
      set.global.pitch_deg, set.global.fitted_raw_mae_deg, set.global.fitted_mae_deg);
  return set;
}

nlohmann::ordered_json MetricsJson(const eval::OrientationScore& s) {
  auto num = [](double x) {
    return std::isfinite(x) ? nlohmann::ordered_json(std::round(x * 1000) / 1000)
                            : nlohmann::ordered_json();
  };
  return {{"people", s.people},
          {"estimated", s.estimated},
          {"misses", s.misses},
          {"acc22_5", num(s.accuracy_pct[0])},
          {"acc45", num(s.accuracy_pct[1])},
          {"mae_deg", num(s.mae_deg)},
          {"mae_found_deg", num(s.mae_found_deg)},
          {"median_deg", num(s.median_deg)},
          {"max_deg", num(s.max_deg)},
          {"min_deg", num(s.min_deg)}};
}

nlohmann::ordered_json CalibrationJson(const eval::AngleCalibration& c) {
  return {{"sign", c.sign}, {"offset_deg", c.offset_deg}, {"pitch_deg", c.pitch_deg}};
}

void WritePlots(const std::string& dir, const std::string& tag, const Dataset& d,
                const std::vector<std::optional<double>>& est, const eval::OrientationScore& s,
                std::vector<std::string>* written) {
  eval::OrientationPlotConfig pc;
  // Labels in 45-degree steps (the vtest fixture): one bin per label.
  bool steps45 = true;
  for (const auto& smp : d.samples) {
    if (std::isfinite(smp.truth_deg) && std::fmod(smp.truth_deg, 45.0) != 0) steps45 = false;
  }
  pc.angle_bin_deg = steps45 ? 45 : 10;
  const auto truth = Truth(d);
  std::vector<double> est_deg;
  est_deg.reserve(est.size());
  for (const auto& e : est) est_deg.push_back(e ? *e : std::nan(""));
  const std::string what = tag == "raw" ? "" : " (" + tag + ")";
  const std::string a = dir + "/fig8a_error_distribution_" + tag + ".png";
  const std::string b = dir + "/fig8b_error_per_angle_" + tag + ".png";
  const std::string c = dir + "/estimate_vs_truth_" + tag + ".png";
  eval::WriteErrorHistogramPng(s.errors_deg, "Fig. 8a: distribution of absolute errors" + what,
                                   pc, a);
  eval::WriteErrorPerAnglePng(truth, s.errors_deg,
                                  "Fig. 8b: cumulation of absolute errors per angle" + what, pc, b);
  eval::WriteEstimateScatterPng(truth, est_deg, "estimate vs ground truth" + what, pc, c);
  written->insert(written->end(), {a, b, c});
}

void WritePerPerson(const std::string& path, const Dataset& d, const std::vector<Prediction>& preds,
                    const std::vector<std::optional<double>>& raw,
                    const std::vector<std::optional<double>>* cal) {
  std::ofstream out(path);
  if (!out) throw core::Error("--per-person: cannot write '" + path + "'");
  out << "image,x,y,w,h,camera,truth_deg,estimate_deg,error_deg,calibrated_deg,"
         "calibrated_error_deg,problem\n";
  auto fmt = [](const std::optional<double>& v) {
    if (!v) return std::string();
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", *v);
    return std::string(b);
  };
  for (size_t i = 0; i < d.samples.size(); ++i) {
    const auto& s = d.samples[i];
    auto err = [&](const std::optional<double>& e) -> std::optional<double> {
      if (!e || !std::isfinite(s.truth_deg)) return std::nullopt;
      return eval::CircularErrorDeg(*e, s.truth_deg);
    };
    std::string problem = preds[i].problem;
    for (char& ch : problem) {
      if (ch == ',' || ch == '\n') ch = ';';
    }
    out << s.image << "," << s.box.x << "," << s.box.y << "," << s.box.w << "," << s.box.h << ","
        << s.camera << ","
        << fmt(std::isfinite(s.truth_deg) ? std::optional<double>(s.truth_deg) : std::nullopt)
        << "," << fmt(raw[i]) << "," << fmt(err(raw[i])) << "," << (cal ? fmt((*cal)[i]) : "")
        << "," << (cal ? fmt(err((*cal)[i])) : "") << "," << problem << "\n";
  }
}

void PrintRow(const char* label, const eval::OrientationScore& s) {
  std::printf("%-22s %9.1f %9.1f %8.1f %10.1f %8d\n", label, s.accuracy_pct[0], s.accuracy_pct[1],
              s.mae_deg, s.mae_found_deg, s.misses);
}

// With --json stdout carries exactly one JSON object: send the log to stderr.
void LogToStderr() {
  auto logger = spdlog::stderr_color_mt("p2cws-stderr");
  logger->set_level(spdlog::get_level());
  spdlog::set_default_logger(logger);
}

void RunEvalOrientation(const EvalArgs& a) {
  if (a.json) LogToStderr();
  if (a.list.empty() == a.tud.empty()) throw core::Error("eval orientation: give --list or --tud");
  if (!a.calibrate.empty() && !a.calibration.empty()) {
    throw core::Error(
        "eval orientation: --calibrate (fit) and --calibration (apply) exclude "
        "each other");
  }
  if (a.tud_sign != 1 && a.tud_sign != -1) throw core::Error("--tud-sign must be 1 or -1");
  if (!a.tud.empty() && !IsDir(a.tud)) throw core::Error("--tud '" + a.tud + "' is not a folder");
  const std::vector<int> threads = ParseThreads(a.threads);

  const Dataset scored = LoadDataset(a.tud.empty() ? a.list : a.tud, a, false);
  std::optional<Dataset> calib_list;
  if (!a.calibrate.empty()) {
    calib_list = LoadDataset(a.calibrate, a, true);
    if (CanonicalPath(calib_list->file) == CanonicalPath(scored.file)) {
      throw core::Error("--calibrate '" + a.calibrate +
                        "' is the list being scored: calibrate on a different list");
    }
  }
  std::optional<eval::CalibrationSet> calibration;
  if (!a.calibration.empty()) {
    calibration = eval::LoadCalibration(a.calibration);
    CheckNotFittedOn(*calibration, a.calibration, scored);
  }

  pose::PoseConfig pc;
  pc.variant = a.variant;
  pc.min_pose_score = a.min_pose_score;
  auto pose = pose::PoseEstimator::Create(pc);

  // Scoring pass at the first thread count, then timing passes at the others.
  std::vector<StepTiming> timings(threads.size());
  eval::SampleImages scored_images(scored.samples);  // decoded once, reused by every pass
  const std::vector<Prediction> preds =
      RunStep(scored, scored_images, *pose, threads[0], &timings[0]);
  for (size_t k = 1; k < threads.size(); ++k) {
    RunStep(scored, scored_images, *pose, threads[k], &timings[k]);
  }
  LogProblems(scored.name, preds);

  if (calib_list) {
    StepTiming unused;
    eval::SampleImages calib_images(calib_list->samples);
    const auto calib_preds = RunStep(*calib_list, calib_images, *pose, threads.back(), &unused);
    LogProblems(calib_list->name, calib_preds);
    calibration = FitOn(*calib_list, calib_preds, a);
    CheckNotFittedOn(*calibration, "--calibrate " + a.calibrate, scored);
    if (!a.save_calibration.empty()) {
      eval::SaveCalibration(*calibration, a.save_calibration);
      spdlog::info("calibration saved to {}", a.save_calibration);
    }
  } else if (!a.save_calibration.empty()) {
    throw core::Error("--save-calibration needs --calibrate FILE");
  }

  eval::ScoreConfig sc;
  sc.miss_error_deg = a.miss_error_deg;
  const auto truth = Truth(scored);
  const auto raw = Angles(scored, preds, nullptr);
  const eval::OrientationScore s_raw = eval::ScoreOrientation(raw, truth, sc);
  std::vector<std::optional<double>> cal;
  std::optional<eval::OrientationScore> s_cal;
  if (calibration) {
    cal = Angles(scored, preds, &*calibration);
    s_cal = eval::ScoreOrientation(cal, truth, sc);
  }

  std::vector<std::string> plots;
  if (!a.no_plots) {
    MakeDirs(a.plots);
    WritePlots(a.plots, "raw", scored, raw, s_raw, &plots);
    if (s_cal) WritePlots(a.plots, "calibrated", scored, cal, *s_cal, &plots);
  }
  if (!a.per_person.empty())
    WritePerPerson(a.per_person, scored, preds, raw, s_cal ? &cal : nullptr);

  const StepTiming& fastest = timings.back();
  if (a.json) {
    nlohmann::ordered_json j = MetricsJson(s_raw);
    j["fps"] = std::round(fastest.Fps() * 100) / 100;
    nlohmann::ordered_json by = nlohmann::ordered_json::object();
    for (const auto& t : timings) by[std::to_string(t.threads)] = std::round(t.Fps() * 100) / 100;
    j["fps_by_threads"] = by;
    j["source"] = scored.name;
    j["pose_variant"] = a.variant;
    j["miss_error_deg"] = a.miss_error_deg;
    if (s_cal) {
      nlohmann::ordered_json c = MetricsJson(*s_cal);
      c["calibration"] = CalibrationJson(calibration->global);
      c["fitted_on"] = calibration->fitted_on;
      nlohmann::ordered_json cams = nlohmann::ordered_json::object();
      for (const auto& [name, cc] : calibration->per_camera) cams[name] = CalibrationJson(cc);
      c["per_camera"] = cams;
      j["calibrated"] = c;
    }
    if (scored.tud) {
      j["paper_table_iv"] = {{"acc22_5", kPaperAcc22},
                             {"acc45", kPaperAcc45},
                             {"mae_deg", kPaperMae},
                             {"fps", kPaperFps}};
    }
    j["plots"] = plots;
    std::cout << j.dump() << "\n";
  } else {
    std::printf("orientation on %s: %d people, %d estimated, %d misses (BlazePose %s, eq. 4)\n",
                scored.name.c_str(), s_raw.people, s_raw.estimated, s_raw.misses,
                a.variant.c_str());
    std::printf("%-22s %9s %9s %8s %10s %8s\n", "", "Acc22.5%", "Acc45%", "MAE", "MAE(est)",
                "misses");
    PrintRow("raw (paper axis)", s_raw);
    if (s_cal) {
      PrintRow("calibrated", *s_cal);
      const auto& g = calibration->global;
      std::printf("  calibration (fitted on %s): sign %+d, offset %+.1f deg, pitch %.0f deg\n",
                  calibration->fitted_on.c_str(), g.sign, g.offset_deg, g.pitch_deg);
    }
    if (scored.tud) {
      std::printf("%-22s %9.1f %9.1f %8.1f %10s %8s\n", "paper, Table IV", kPaperAcc22, kPaperAcc45,
                  kPaperMae, "", "");
    }
    std::printf("errors: median %.1f, min %.2f, max %.2f deg; a miss adds %.0f deg to the MAE\n",
                s_raw.median_deg, s_raw.min_deg, s_raw.max_deg, a.miss_error_deg);
    for (const auto& t : timings) {
      std::printf("orientation step (crop -> pose -> angle): %.1f FPS at %d thread%s (%d people)\n",
                  t.Fps(), t.threads, t.threads == 1 ? "" : "s", t.people);
    }
    if (scored.tud) {
      std::printf("paper, Table IV: %.2f FPS (VIBE; its hardware differs)\n", kPaperFps);
    }
    for (const auto& p : plots) std::printf("wrote %s\n", p.c_str());
  }

  const eval::OrientationScore& gate = s_cal ? *s_cal : s_raw;
  if (a.min_acc45 >= 0 && !(gate.accuracy_pct[1] >= a.min_acc45)) {
    spdlog::error("Acc 45 {:.1f} % is below --min-acc45 {:.1f}", gate.accuracy_pct[1], a.min_acc45);
    ExitCode() = 1;
  }
  if (a.max_mae >= 0 && !(gate.mae_deg <= a.max_mae)) {
    spdlog::error("MAE {:.1f} deg is above --max-mae {:.1f}", gate.mae_deg, a.max_mae);
    ExitCode() = 1;
  }
}

CommandRegistrar reg("eval_orientation", [](CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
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
  cmd->add_flag("--json", a->json,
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
  cmd->callback([a] { RunEvalOrientation(*a); });
});

}  // namespace
}  // namespace p2cws::cli
