#include "eval/orientation_eval_run.h"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core/utility.hpp>
#include <set>
#include <sstream>
#include <system_error>

#include "core/error.h"
#include "eval/orientation_dataset.h"
#include "eval/orientation_plot.h"
#include "orientation/orientation.h"
#include "pose/pose_estimator.h"

namespace p2cws::eval {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxLoggedProblems = 20;

// A labelled list and where it came from (the file used for the same-list checks).
struct Dataset {
  std::string name, file;
  std::vector<OrientationSample> samples;
  bool tud = false;
};

// The file itself when it exists (symlinks and ".." resolved), else `p` as given.
std::string CanonicalPath(const std::string& p) {
  std::error_code ec;
  const fs::path canonical = fs::canonical(p, ec);
  return ec ? p : canonical.string();
}

bool IsDir(const std::string& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// mkdir -p; the message names the first folder of `dir` that could not be made.
void MakeDirs(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!ec && IsDir(dir)) return;
  for (size_t at = 1; at <= dir.size(); ++at) {
    if (at != dir.size() && dir[at] != '/') continue;
    const std::string part = dir.substr(0, at);
    if (!IsDir(part)) throw core::Error("--plots: cannot create folder '" + part + "'");
  }
  throw core::Error("--plots: cannot create folder '" + dir + "'");
}

Dataset LoadTudAl(const std::string& al, const OrientationEvalOptions& a) {
  TudConvention conv;
  conv.sign = a.tud_sign;
  conv.offset_deg = a.tud_offset_deg;
  conv.bins_only = a.tud_bins_only;
  const std::string dir = al.find('/') == std::string::npos ? "." : al.substr(0, al.rfind('/'));
  TudLoadReport rep;
  Dataset d;
  d.samples = LoadTud(al, dir + "/finalMeanAnnotationTUD.csv", conv, &rep);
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
Dataset LoadDataset(const std::string& what, const OrientationEvalOptions& a, bool calibrating) {
  if (IsDir(what)) {
    return LoadTudAl(what + (calibrating ? "/viewpoints_validate.al" : "/viewpoints_test.al"), a);
  }
  if (what.size() > 3 && what.compare(what.size() - 3, 3, ".al") == 0) return LoadTudAl(what, a);
  Dataset d;
  d.samples = LoadOrientationList(what);
  d.name = d.file = what;
  return d;
}

struct Prediction {
  std::optional<cv::Point3d> body_dir;  // eq. (4) unit normal, world frame
  std::string problem;                  // why there is none
};

// Why `s` has no usable image (empty: it has one, in `*img`).
std::string ImageProblem(const OrientationSample& s, SampleImages& images, cv::Mat* img) {
  std::string err;
  *img = images.Get(s, &err);
  if (img->empty()) return s.where + ": " + err;
  if (core::ClipBox(s.box, img->cols, img->rows).Area() <= 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, ": box %.0f,%.0f,%.0f,%.0f lies outside the %dx%d image",
                  s.box.x, s.box.y, s.box.w, s.box.h, img->cols, img->rows);
    return s.where + buf;
  }
  return {};
}

// The orientation step on every sample: crop -> BlazePose -> eq. (4) -> angle. Image decoding
// is outside the timed part (the paper's FPS is of the orientation step, not of file I/O).
std::vector<Prediction> RunStep(const Dataset& d, SampleImages& images, pose::PoseEstimator& pose,
                                int threads, OrientationStepTiming* timing) {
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
    cv::Mat img;
    p.problem = ImageProblem(s, images, &img);
    if (!p.problem.empty()) continue;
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
                                          const CalibrationSet* cal) {
  std::vector<std::optional<double>> out(preds.size());
  for (size_t i = 0; i < preds.size(); ++i) {
    if (!preds[i].body_dir) continue;
    out[i] = cal ? CalibratedAngleDeg(*preds[i].body_dir, cal->For(d.samples[i].camera))
                 : orientation::PaperAngleDeg(*preds[i].body_dir);
  }
  return out;
}

std::vector<double> Truth(const Dataset& d) {
  std::vector<double> t;
  t.reserve(d.samples.size());
  for (const auto& s : d.samples) t.push_back(s.truth_deg);
  return t;
}

CalibrationFitConfig ParseFit(const std::string& text) {
  CalibrationFitConfig c;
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
void CheckNotFittedOn(const CalibrationSet& cal, const std::string& cal_source,
                      const Dataset& scored) {
  if (!cal.fitted_on.empty() && CanonicalPath(cal.fitted_on) == CanonicalPath(scored.file)) {
    throw core::Error(cal_source + " was fitted on '" + cal.fitted_on +
                      "', the list being scored: fit it on a different list");
  }
  if (!cal.fitted_on_content_hash.empty() &&
      cal.fitted_on_content_hash == FileContentHash(scored.file)) {
    throw core::Error(cal_source + " was fitted on a file with the same content as '" +
                      scored.file + "': fit it on a different list");
  }
  const std::set<std::string> fitted(cal.fitted_sample_keys.begin(), cal.fitted_sample_keys.end());
  int shared = 0;
  std::string example;
  for (const auto& s : scored.samples) {
    if (fitted.count(SampleKey(s))) {
      if (example.empty()) example = SampleKey(s);
      ++shared;
    }
  }
  if (shared > 0) {
    throw core::Error(cal_source + " was fitted on " + std::to_string(shared) +
                      " of the people being scored (e.g. " + example +
                      "): calibrate on a disjoint list");
  }
}

// A global calibration on every estimated person of `d`, and one per camera for the cameras
// with at least `min_camera_people` people (when the list has several cameras).
CalibrationSet FitOn(const Dataset& d, const std::vector<Prediction>& preds,
                     const OrientationEvalOptions& a) {
  const CalibrationFitConfig fit = ParseFit(a.fit);
  CalibrationSet set;
  set.fitted_on = d.file;
  set.fitted_on_content_hash = FileContentHash(d.file);
  std::map<std::string, std::pair<std::vector<cv::Point3d>, std::vector<double>>> by_camera;
  std::vector<cv::Point3d> dirs;
  std::vector<double> truth;
  for (size_t i = 0; i < d.samples.size(); ++i) {
    set.fitted_sample_keys.push_back(SampleKey(d.samples[i]));
    if (!preds[i].body_dir || !std::isfinite(d.samples[i].truth_deg)) continue;
    dirs.push_back(*preds[i].body_dir);
    truth.push_back(d.samples[i].truth_deg);
    auto& cam = by_camera[d.samples[i].camera];
    cam.first.push_back(*preds[i].body_dir);
    cam.second.push_back(d.samples[i].truth_deg);
  }
  set.global = FitCalibration(dirs, truth, fit);
  if (by_camera.size() > 1) {
    for (const auto& [name, data] : by_camera) {
      if (static_cast<int>(data.first.size()) < a.min_camera_people) {
        spdlog::info("calibration: camera '{}' has {} people (< {}), uses the global fit", name,
                     data.first.size(), a.min_camera_people);
        continue;
      }
      set.per_camera[name] = FitCalibration(data.first, data.second, fit);
    }
  }
  spdlog::info(
      "calibration fitted on {} ({} people): sign {:+d}, offset {:+.1f} deg, pitch "
      "{:.0f} deg; MAE there {:.1f} -> {:.1f} deg",
      d.name, set.global.fitted_people, set.global.sign, set.global.offset_deg,
      set.global.pitch_deg, set.global.fitted_raw_mae_deg, set.global.fitted_mae_deg);
  return set;
}

nlohmann::ordered_json MetricsJson(const OrientationScore& s) {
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

nlohmann::ordered_json CalibrationJson(const AngleCalibration& c) {
  return {{"sign", c.sign}, {"offset_deg", c.offset_deg}, {"pitch_deg", c.pitch_deg}};
}

// Fig. 8a, 8b and the estimate-vs-truth scatter for one set of estimates ("raw" or
// "calibrated"); appends the files written to `written`.
void WritePlots(const std::string& dir, const std::string& tag, const Dataset& d,
                const std::vector<std::optional<double>>& est, const OrientationScore& s,
                std::vector<std::string>* written) {
  OrientationPlotConfig pc;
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
  WriteErrorHistogramPng(s.errors_deg, "Fig. 8a: distribution of absolute errors" + what, pc, a);
  WriteErrorPerAnglePng(truth, s.errors_deg,
                        "Fig. 8b: cumulation of absolute errors per angle" + what, pc, b);
  WriteEstimateScatterPng(truth, est_deg, "estimate vs ground truth" + what, pc, c);
  written->insert(written->end(), {a, b, c});
}

std::string FormatDeg(const std::optional<double>& v) {
  if (!v) return std::string();
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", *v);
  return std::string(b);
}

// One row per listed person: image,x,y,w,h,camera,truth_deg,estimate_deg,error_deg,
// calibrated_deg,calibrated_error_deg,problem (empty cell: no value).
void WritePerPerson(const std::string& path, const Dataset& d, const std::vector<Prediction>& preds,
                    const std::vector<std::optional<double>>& raw,
                    const std::vector<std::optional<double>>* cal) {
  std::ofstream out(path);
  if (!out) throw core::Error("--per-person: cannot write '" + path + "'");
  out << "image,x,y,w,h,camera,truth_deg,estimate_deg,error_deg,calibrated_deg,"
         "calibrated_error_deg,problem\n";
  for (size_t i = 0; i < d.samples.size(); ++i) {
    const auto& s = d.samples[i];
    auto err = [&](const std::optional<double>& e) -> std::optional<double> {
      if (!e || !std::isfinite(s.truth_deg)) return std::nullopt;
      return CircularErrorDeg(*e, s.truth_deg);
    };
    std::string problem = preds[i].problem;
    for (char& ch : problem) {
      if (ch == ',' || ch == '\n') ch = ';';
    }
    out << s.image << "," << s.box.x << "," << s.box.y << "," << s.box.w << "," << s.box.h << ","
        << s.camera << ","
        << FormatDeg(std::isfinite(s.truth_deg) ? std::optional<double>(s.truth_deg) : std::nullopt)
        << "," << FormatDeg(raw[i]) << "," << FormatDeg(err(raw[i])) << ","
        << (cal ? FormatDeg((*cal)[i]) : "") << "," << (cal ? FormatDeg(err((*cal)[i])) : "") << ","
        << problem << "\n";
  }
}

// The option checks that need no file but the TUD folder; returns the thread counts.
std::vector<int> CheckOptions(const OrientationEvalOptions& a) {
  if (a.list.empty() == a.tud.empty()) throw core::Error("eval orientation: give --list or --tud");
  if (!a.calibrate.empty() && !a.calibration.empty()) {
    throw core::Error(
        "eval orientation: --calibrate (fit) and --calibration (apply) exclude "
        "each other");
  }
  if (a.tud_sign != 1 && a.tud_sign != -1) throw core::Error("--tud-sign must be 1 or -1");
  if (!a.tud.empty() && !IsDir(a.tud)) throw core::Error("--tud '" + a.tud + "' is not a folder");
  return ParseThreads(a.threads);
}

// The calibration pass: the step on the calibration list at the last thread count, the fit,
// the same-list checks against the scored list and the optional save.
CalibrationSet FitCalibrationList(const Dataset& calib_list, const Dataset& scored,
                                  pose::PoseEstimator& pose, int threads,
                                  const OrientationEvalOptions& a) {
  OrientationStepTiming unused;
  SampleImages calib_images(calib_list.samples);
  const auto calib_preds = RunStep(calib_list, calib_images, pose, threads, &unused);
  LogProblems(calib_list.name, calib_preds);
  CalibrationSet calibration = FitOn(calib_list, calib_preds, a);
  CheckNotFittedOn(calibration, "--calibrate " + a.calibrate, scored);
  if (!a.save_calibration.empty()) {
    SaveCalibration(calibration, a.save_calibration);
    spdlog::info("calibration saved to {}", a.save_calibration);
  }
  return calibration;
}

std::vector<std::string> FloorFailures(const OrientationEvalOptions& a,
                                       const OrientationScore& gate) {
  std::vector<std::string> out;
  if (a.min_acc45 >= 0 && !(gate.accuracy_pct[1] >= a.min_acc45)) {
    out.push_back(fmt::format("Acc 45 {:.1f} % is below --min-acc45 {:.1f}", gate.accuracy_pct[1],
                              a.min_acc45));
  }
  if (a.max_mae >= 0 && !(gate.mae_deg <= a.max_mae)) {
    out.push_back(fmt::format("MAE {:.1f} deg is above --max-mae {:.1f}", gate.mae_deg, a.max_mae));
  }
  return out;
}

}  // namespace

nlohmann::ordered_json OrientationEvalResult::ToJson() const {
  nlohmann::ordered_json j = MetricsJson(raw);
  j["fps"] = timings.empty() ? 0.0 : std::round(timings.back().Fps() * 100) / 100;
  nlohmann::ordered_json by = nlohmann::ordered_json::object();
  for (const auto& t : timings) by[std::to_string(t.threads)] = std::round(t.Fps() * 100) / 100;
  j["fps_by_threads"] = by;
  j["source"] = source;
  j["pose_variant"] = pose_variant;
  j["miss_error_deg"] = miss_error_deg;
  if (calibrated) {
    nlohmann::ordered_json c = MetricsJson(*calibrated);
    c["calibration"] = CalibrationJson(calibration->global);
    c["fitted_on"] = calibration->fitted_on;
    nlohmann::ordered_json cams = nlohmann::ordered_json::object();
    for (const auto& [name, cc] : calibration->per_camera) cams[name] = CalibrationJson(cc);
    c["per_camera"] = cams;
    j["calibrated"] = c;
  }
  if (tud) {
    j["paper_table_iv"] = {{"acc22_5", PaperTableIv::kAcc22_5},
                           {"acc45", PaperTableIv::kAcc45},
                           {"mae_deg", PaperTableIv::kMaeDeg},
                           {"fps", PaperTableIv::kFps}};
  }
  j["plots"] = plots;
  return j;
}

OrientationEvalResult RunOrientationEvaluation(const OrientationEvalOptions& a) {
  const std::vector<int> threads = CheckOptions(a);
  const Dataset scored = LoadDataset(a.tud.empty() ? a.list : a.tud, a, false);
  std::optional<Dataset> calib_list;
  if (!a.calibrate.empty()) {
    calib_list = LoadDataset(a.calibrate, a, true);
    if (CanonicalPath(calib_list->file) == CanonicalPath(scored.file)) {
      throw core::Error("--calibrate '" + a.calibrate +
                        "' is the list being scored: calibrate on a different list");
    }
  }
  OrientationEvalResult r;
  if (!a.calibration.empty()) {
    r.calibration = LoadCalibration(a.calibration);
    CheckNotFittedOn(*r.calibration, a.calibration, scored);
  }

  pose::PoseConfig pc;
  pc.variant = a.variant;
  pc.min_pose_score = a.min_pose_score;
  auto pose = pose::PoseEstimator::Create(pc);

  // Scoring pass at the first thread count, then timing passes at the others.
  r.timings.resize(threads.size());
  SampleImages scored_images(scored.samples);  // decoded once, reused by every pass
  const std::vector<Prediction> preds =
      RunStep(scored, scored_images, *pose, threads[0], &r.timings[0]);
  for (size_t k = 1; k < threads.size(); ++k) {
    RunStep(scored, scored_images, *pose, threads[k], &r.timings[k]);
  }
  LogProblems(scored.name, preds);

  if (calib_list) {
    r.calibration = FitCalibrationList(*calib_list, scored, *pose, threads.back(), a);
  } else if (!a.save_calibration.empty()) {
    throw core::Error("--save-calibration needs --calibrate FILE");
  }

  ScoreConfig sc;
  sc.miss_error_deg = a.miss_error_deg;
  const auto truth = Truth(scored);
  const auto raw = Angles(scored, preds, nullptr);
  r.raw = ScoreOrientation(raw, truth, sc);
  std::vector<std::optional<double>> cal;
  if (r.calibration) {
    cal = Angles(scored, preds, &*r.calibration);
    r.calibrated = ScoreOrientation(cal, truth, sc);
  }

  if (!a.no_plots) {
    MakeDirs(a.plots);
    WritePlots(a.plots, "raw", scored, raw, r.raw, &r.plots);
    if (r.calibrated) WritePlots(a.plots, "calibrated", scored, cal, *r.calibrated, &r.plots);
  }
  if (!a.per_person.empty()) {
    WritePerPerson(a.per_person, scored, preds, raw, r.calibrated ? &cal : nullptr);
  }

  r.source = scored.name;
  r.tud = scored.tud;
  r.pose_variant = a.variant;
  r.miss_error_deg = a.miss_error_deg;
  r.floor_failures = FloorFailures(a, r.calibrated ? *r.calibrated : r.raw);
  return r;
}

}  // namespace p2cws::eval
