#include "intent/study.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "core/error.h"
#include "features/pcnc_csv.h"
#include "intent/metrics.h"
#include "intent/plot.h"

namespace p2cws::intent {
namespace {

using Clock = std::chrono::steady_clock;

// Table III of the paper (its test split, 149 windows): N_param, acc/F1 with and without state.
struct PaperCell {
  Arch arch;
  int layers, hidden;
  long params;
  double acc_so, f1_so, acc_sx, f1_sx;
};
const PaperCell kPaperTable3[] = {
    {Arch::kFfnn, 2, 32, 11522, .9060, .9054, .5235, .4818},
    {Arch::kFfnn, 2, 64, 23042, .9060, .9054, .4899, .4648},
    {Arch::kFfnn, 2, 128, 46082, .9060, .9054, .5436, .5467},
    {Arch::kFfnn, 3, 32, 12578, .9060, .9054, .5034, .4308},
    {Arch::kFfnn, 3, 64, 27202, .9060, .9054, .5101, .4511},
    {Arch::kFfnn, 3, 128, 62594, .9060, .9054, .5168, .5500},
    {Arch::kFfnn, 4, 32, 13634, .9060, .9054, .4899, .2830},
    {Arch::kFfnn, 4, 64, 31362, .9060, .9054, .5168, .4857},
    {Arch::kFfnn, 4, 128, 79106, .9060, .9054, .5436, .5854},
    {Arch::kGru, 2, 32, 14562, .9060, .9054, .5722, .5333},
    {Arch::kGru, 2, 64, 47554, .9128, .9128, .5034, .4219},
    {Arch::kGru, 2, 128, 168834, .9128, .9128, .5638, .5860},
    {Arch::kGru, 3, 32, 20898, .9128, .9128, .5168, .2800},
    {Arch::kGru, 3, 64, 72514, .9128, .9128, .5503, .5180},
    {Arch::kGru, 3, 128, 267906, .9128, .9128, .6040, .6380},
    {Arch::kGru, 4, 32, 27234, .9128, .9128, .5839, .4918},
    {Arch::kGru, 4, 64, 97474, .9128, .9128, .5973, .6250},
    {Arch::kGru, 4, 128, 366978, .9060, .9067, .5705, .6000},
    {Arch::kTransformer, 2, 32, 29394, .9128, .9116, .5705, .4921},
    {Arch::kTransformer, 2, 64, 36114, .9060, .9054, .4899, .4493},
    {Arch::kTransformer, 2, 128, 49554, .9060, .9054, .5101, .3048},
    {Arch::kTransformer, 3, 32, 44038, .9060, .9041, .5503, .4370},
    {Arch::kTransformer, 3, 64, 54118, .9060, .9054, .4966, .4361},
    {Arch::kTransformer, 3, 128, 74278, .9060, .9054, .4832, .2667},
    {Arch::kTransformer, 4, 32, 58682, .8859, .8811, .5570, .5147},
    {Arch::kTransformer, 4, 64, 72122, .9060, .9054, .4362, .3870},
    {Arch::kTransformer, 4, 128, 99002, .9060, .9054, .5302, .2391},
};

ModelSpec ReferenceSpec(Arch arch, int layers, int hidden) {
  ModelSpec s;
  s.arch = arch;
  s.layers = layers;
  s.hidden = hidden;
  s.heads = 4;
  s.dropout = arch == Arch::kTransformer ? 0.1f : 0.f;  // PyTorch's encoder default
  return s;
}

class Progress {
 public:
  Progress(int total, bool enabled)
      : total_(total), enabled_(enabled), tty_(isatty(2)), t0_(Clock::now()) {}
  void Step(const std::string& what) {
    ++done_;
    if (!enabled_) return;
    const double el = std::chrono::duration<double>(Clock::now() - t0_).count();
    const double eta = done_ ? el / done_ * (total_ - done_) : 0;
    const int width = 30, fill = total_ ? width * done_ / total_ : width;
    std::string bar(fill, '#');
    bar.resize(width, '.');
    char line[256];
    std::snprintf(line, sizeof(line), "[%s] %d/%d  %-34s elapsed %s  eta %s", bar.c_str(), done_,
                  total_, what.c_str(), Fmt(el).c_str(), Fmt(eta).c_str());
    if (tty_) {
      std::fprintf(stderr, "\r%s", line);
      if (done_ == total_) std::fprintf(stderr, "\n");
    } else if (done_ == total_ || done_ * 20 / total_ != (done_ - 1) * 20 / total_) {
      std::fprintf(stderr, "%s\n", line);
    }
    std::fflush(stderr);
  }

 private:
  static std::string Fmt(double s) {
    char b[32];
    std::snprintf(b, sizeof(b), "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
    return b;
  }
  int total_, done_ = 0;
  bool enabled_, tty_;
  Clock::time_point t0_;
};

struct Split {
  std::vector<features::PcncTrack> train, val;
};

// Window sets cached by (context, horizons, state).
class WindowCache {
 public:
  explicit WindowCache(const Split& s) : split_(s) {}
  std::pair<const WindowSet*, const WindowSet*> Get(double c, const std::vector<double>& hs,
                                                    bool state) {
    auto key = std::make_tuple(c, hs, state);
    auto it = cache_.find(key);
    if (it == cache_.end()) {
      WindowProtocol p;
      p.context_s = c;
      p.horizons_s = hs;
      features::FeatureConfig f;
      f.with_state = state;
      auto tr = BuildWindowSet(split_.train, p, WindowStride::kReference, f);
      auto va = BuildWindowSet(split_.val, p, WindowStride::kReference, f);
      it = cache_.emplace(key, std::make_pair(std::move(tr), std::move(va))).first;
    }
    return {&it->second.first, &it->second.second};
  }

 private:
  const Split& split_;
  std::map<std::tuple<double, std::vector<double>, bool>, std::pair<WindowSet, WindowSet>> cache_;
};

struct CellResult {
  std::vector<double> acc, f1;       // per horizon, mean over seeds
  std::vector<HorizonMetrics> last;  // metrics of the last seed (for baselines / windows)
};

CellResult TrainCell(const WindowSet& tr, const WindowSet& va, const ModelSpec& spec, bool state,
                     double c, const std::vector<double>& hs, const StudyConfig& cfg) {
  CellResult r;
  r.acc.assign(hs.size(), 0.0);
  r.f1.assign(hs.size(), 0.0);
  WindowProtocol p;
  p.context_s = c;
  p.horizons_s = hs;
  features::FeatureConfig f;
  f.with_state = state;
  for (int s = 0; s < cfg.seeds; ++s) {
    TrainConfig tc = cfg.train;
    tc.seed = cfg.train.seed + s;
    const IntentModel m = Train(tr, &va, spec, f, p, tc);
    r.last = Evaluate(va, Predict(m, va), m.info().thresholds, state);
    for (size_t h = 0; h < hs.size(); ++h) {
      r.acc[h] += r.last[h].model.Accuracy() / cfg.seeds;
      r.f1[h] += r.last[h].model.F1() / cfg.seeds;
    }
  }
  return r;
}

std::string F4(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.4f", v);
  return b;
}

namespace fs = std::filesystem;

// What Table III and Fig. 9 of one study run share.
struct StudyRun {
  StudyRun(const StudyConfig& config, const Split& split, int trainings)
      : cfg(config), cache(split), progress(trainings, config.progress) {}
  const StudyConfig& cfg;
  WindowCache cache;
  Progress progress;
  StudySummary summary;
  nlohmann::json record;
  // Best size per architecture for Fig. 9 (paper's by default).
  std::map<Arch, std::pair<int, int>> best_size = {
      {Arch::kFfnn, {4, 128}}, {Arch::kGru, {3, 128}}, {Arch::kTransformer, {2, 32}}};
};

// Trainings of the whole study, seeds included (the progress bar's total).
int StudyTrainings(const StudyConfig& cfg) {
  const int n_table = cfg.table3 ? 27 * 2 : 0;
  const int n_fig = cfg.fig9 ? 3 * 2 * static_cast<int>(cfg.fig9_contexts.size()) *
                                   (static_cast<int>(cfg.fig9_horizons.size()) + 1)
                             : 0;
  return (n_table + n_fig) * cfg.seeds;
}

// One Table III row, ours (with state: so, without: sx) beside the paper's: CSV and Markdown.
void WriteTable3Row(const PaperCell& cell, int64_t n_params, const CellResult& so,
                    const CellResult& sx, std::ostream& csv, std::ostream& md) {
  csv << ArchName(cell.arch) << ',' << cell.layers << ',' << cell.hidden << ',' << n_params << ','
      << cell.params << ',' << F4(so.acc[0]) << ',' << F4(so.f1[0]) << ',' << F4(sx.acc[0]) << ','
      << F4(sx.f1[0]) << ',' << F4(cell.acc_so) << ',' << F4(cell.f1_so) << ',' << F4(cell.acc_sx)
      << ',' << F4(cell.f1_sx) << '\n';
  md << "| " << ArchName(cell.arch) << " | " << cell.layers << " | " << cell.hidden << " | "
     << n_params << " / " << cell.params << " | " << F4(so.acc[0]) << " | " << F4(so.f1[0]) << " | "
     << F4(sx.acc[0]) << " | " << F4(sx.f1[0]) << " | " << F4(cell.acc_so) << " | "
     << F4(cell.f1_so) << " | " << F4(cell.acc_sx) << " | " << F4(cell.f1_sx) << " |\n";
}

// table3.md: the baselines on the val windows (`b`), then the table (`rows`).
void WriteTable3Md(const StudyConfig& cfg, const HorizonMetrics& b, const std::string& rows) {
  std::ofstream mdf(fs::path(cfg.out_dir) / "table3.md");
  mdf << "# Table III on PCNC val (c = 0.5 s, h = 1.5 s, " << b.windows() << " windows, "
      << cfg.seeds << " seed(s) per cell)\n\n"
      << "Baselines on the same val windows: copy-state " << F4(b.copy_state.Accuracy()) << " (F1 "
      << F4(b.copy_state.F1()) << "), majority ("
      << (b.majority_label ? "crossing" : "not crossing") << ") " << F4(b.majority.Accuracy())
      << " (F1 " << F4(b.majority.F1()) << "); " << b.transition_windows()
      << " windows change state between the last context row and the label.\n"
      << "The paper's columns are on its test split (149 windows), ours on val: compare trends, "
         "not digits.\n\n"
      << rows;
}

// Table III: every paper cell with and without state; with fig9_from_table, the best size per
// architecture for Fig. 9.
void RunTable3(StudyRun* run) {
  const StudyConfig& cfg = run->cfg;
  const double c = 0.5;
  const std::vector<double> hs{1.5};
  std::ofstream csv(fs::path(cfg.out_dir) / "table3.csv");
  csv << "arch,layers,hidden,n_params,paper_n_params,acc_state,f1_state,acc_nostate,f1_nostate,"
         "paper_acc_state,paper_f1_state,paper_acc_nostate,paper_f1_nostate\n";
  std::ostringstream md;
  const auto [tr_so, va_so] = run->cache.Get(c, hs, true);
  const auto [tr_sx, va_sx] = run->cache.Get(c, hs, false);
  std::map<Arch, double> best_score;
  std::vector<HorizonMetrics> baseline;
  md << "| Architecture | N_layer | N_hidden | N_param (ours / paper) | with state: Acc | F1 | "
        "without state: Acc | F1 | paper with: Acc | F1 | paper without: Acc | F1 |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PaperCell& cell : kPaperTable3) {
    const ModelSpec spec = ReferenceSpec(cell.arch, cell.layers, cell.hidden);
    const std::string tag = std::string(ArchName(cell.arch)) + " l" + std::to_string(cell.layers) +
                            " h" + std::to_string(cell.hidden);
    const CellResult so = TrainCell(*tr_so, *va_so, spec, true, c, hs, cfg);
    for (int s = 0; s < cfg.seeds; ++s) run->progress.Step("table3 " + tag + " SO");
    const CellResult sx = TrainCell(*tr_sx, *va_sx, spec, false, c, hs, cfg);
    for (int s = 0; s < cfg.seeds; ++s) run->progress.Step("table3 " + tag + " SX");
    run->summary.trainings += 2 * cfg.seeds;
    baseline = so.last;
    const int64_t n_params = CountParameters(spec, 51, tr_so->T, 1);
    WriteTable3Row(cell, n_params, so, sx, csv, md);
    const double score = 0.5 * (so.acc[0] + sx.acc[0]);
    if (!best_score.count(cell.arch) || score > best_score[cell.arch]) {
      best_score[cell.arch] = score;
      if (cfg.fig9_from_table) run->best_size[cell.arch] = {cell.layers, cell.hidden};
    }
  }
  const HorizonMetrics& b = baseline.at(0);
  WriteTable3Md(cfg, b, md.str());
  run->record["table3"] = {{"val_windows", b.windows()},
                           {"copy_state_accuracy", b.copy_state.Accuracy()},
                           {"majority_accuracy", b.majority.Accuracy()}};
}

// One Fig. 9 panel (an architecture at one size, single- or multi-task): accuracy
// acc[state][horizon][context] and the copy-state baseline copy[horizon][context].
struct Fig9Panel {
  Arch arch;
  int layers, hidden;
  bool multi;
  std::string mode;  // ST or MT
  std::map<bool, std::vector<std::vector<double>>> acc;
  std::vector<std::vector<double>> copy;
};

// Trains every (state, context, horizon job) of the panel; one fig9.csv row per horizon.
void TrainFig9Panel(StudyRun* run, Fig9Panel* panel, std::ostream& csv) {
  const StudyConfig& cfg = run->cfg;
  const ModelSpec spec = ReferenceSpec(panel->arch, panel->layers, panel->hidden);
  const bool multi = panel->multi;
  auto& acc = panel->acc;
  auto& copy = panel->copy;
  copy.assign(cfg.fig9_horizons.size(), {});
  for (bool state : {true, false}) {
    acc[state].assign(cfg.fig9_horizons.size(), {});
    for (double c : cfg.fig9_contexts) {
      std::vector<std::vector<double>> jobs;
      if (multi)
        jobs.push_back(cfg.fig9_horizons);
      else
        for (double h : cfg.fig9_horizons) jobs.push_back({h});
      for (const auto& hs : jobs) {
        const auto [tr, va] = run->cache.Get(c, hs, state);
        const CellResult r = TrainCell(*tr, *va, spec, state, c, hs, cfg);
        run->summary.trainings += cfg.seeds;
        char tag[96];
        std::snprintf(tag, sizeof(tag), "fig9 %s %s %s c%.1f%s", ArchName(panel->arch),
                      panel->mode.c_str(), state ? "SO" : "SX", c,
                      multi ? "" : (" h" + HorizonKey(hs[0])).c_str());
        for (int s = 0; s < cfg.seeds; ++s) run->progress.Step(tag);
        for (size_t k = 0; k < hs.size(); ++k) {
          const size_t hi = std::find(cfg.fig9_horizons.begin(), cfg.fig9_horizons.end(), hs[k]) -
                            cfg.fig9_horizons.begin();
          acc[state][hi].push_back(r.acc[k]);
          if (state) copy[hi].push_back(r.last[k].copy_state.Accuracy());
          csv << ArchName(panel->arch) << ',' << panel->layers << ',' << panel->hidden << ','
              << panel->mode << ',' << (state ? "SO" : "SX") << ',' << c << ',' << hs[k] << ','
              << r.last[k].windows() << ',' << F4(r.acc[k]) << ',' << F4(r.f1[k]) << ','
              << F4(r.last[k].copy_state.Accuracy()) << ',' << F4(r.last[k].majority.Accuracy())
              << '\n';
        }
      }
    }
  }
}

// fig9_<arch>_<mode>.png: accuracy over context length, one line per state and horizon, and
// the copy-state baselines.
void PlotFig9Panel(const StudyConfig& cfg, const Fig9Panel& panel) {
  const std::string& mode = panel.mode;
  std::vector<PlotSeries> series;
  for (bool state : {true, false})
    for (size_t hi = 0; hi < cfg.fig9_horizons.size(); ++hi)
      series.push_back(
          {mode + "-" + (state ? "SO" : "SX") + "-" + HorizonKey(cfg.fig9_horizons[hi]),
           cfg.fig9_contexts, panel.acc.at(state)[hi], static_cast<int>(hi), !state, false});
  for (size_t hi = 0; hi < cfg.fig9_horizons.size(); ++hi)
    series.push_back({"copy-state-" + HorizonKey(cfg.fig9_horizons[hi]), cfg.fig9_contexts,
                      panel.copy[hi], static_cast<int>(hi), false, true});
  PlotSpec ps;
  ps.title = std::string(ArchName(panel.arch)) + " (" + std::to_string(panel.layers) + "x" +
             std::to_string(panel.hidden) + ") " + (panel.multi ? "multi-task" : "single task") +
             " - PCNC val";
  ps.x_label = "context length (s)";
  ps.y_label = "accuracy";
  ps.y_min = 0.3;
  ps.y_max = 1.0;
  const std::string png =
      (fs::path(cfg.out_dir) / ("fig9_" + std::string(ArchName(panel.arch)) + "_" + mode + ".png"))
          .string();
  WriteLinePlot(png, ps, series);
}

// The panel's section of fig9.md: one row per context length.
void WriteFig9PanelMd(const StudyConfig& cfg, const Fig9Panel& panel, std::ostream& md) {
  md << "## " << ArchName(panel.arch) << " " << panel.layers << "x" << panel.hidden << " "
     << panel.mode << "\n\n| c (s) |";
  for (bool state : {true, false})
    for (double h : cfg.fig9_horizons)
      md << ' ' << (state ? "SO " : "SX ") << HorizonKey(h) << " |";
  for (double h : cfg.fig9_horizons) md << " copy " << HorizonKey(h) << " |";
  md << "\n|---|";
  for (size_t k = 0; k < 3 * cfg.fig9_horizons.size(); ++k) md << "---|";
  md << '\n';
  for (size_t ci = 0; ci < cfg.fig9_contexts.size(); ++ci) {
    md << "| " << cfg.fig9_contexts[ci] << " |";
    for (bool state : {true, false})
      for (size_t hi = 0; hi < cfg.fig9_horizons.size(); ++hi)
        md << ' ' << F4(panel.acc.at(state)[hi][ci]) << " |";
    for (size_t hi = 0; hi < cfg.fig9_horizons.size(); ++hi)
      md << ' ' << F4(panel.copy[hi][ci]) << " |";
    md << '\n';
  }
  md << '\n';
}

// Fig. 9: each architecture at its size in run->best_size, single- and multi-task.
void RunFig9(StudyRun* run) {
  const StudyConfig& cfg = run->cfg;
  const Arch archs[] = {Arch::kFfnn, Arch::kGru, Arch::kTransformer};
  std::ofstream csv(fs::path(cfg.out_dir) / "fig9.csv");
  csv << "arch,layers,hidden,mode,state,context_s,horizon_s,val_windows,accuracy,f1,"
         "copy_state_accuracy,majority_accuracy\n";
  std::ostringstream md;
  md << "# Fig. 9 on PCNC val: accuracy by context length and horizon\n\n";
  for (Arch arch : archs) {
    const auto [layers, hidden] = run->best_size[arch];
    for (bool multi : {false, true}) {
      Fig9Panel panel{arch, layers, hidden, multi, multi ? "MT" : "ST", {}, {}};
      TrainFig9Panel(run, &panel, csv);
      PlotFig9Panel(cfg, panel);
      WriteFig9PanelMd(cfg, panel, md);
    }
  }
  std::ofstream(fs::path(cfg.out_dir) / "fig9.md") << md.str();
}

}  // namespace

StudySummary RunStudy(const StudyConfig& cfg) {
  const auto t0 = Clock::now();
  if (cfg.seeds < 1) throw core::Error("study: --seeds must be >= 1");
  Split split;
  split.train = features::ReadPcncDir((fs::path(cfg.data_dir) / "train").string());
  split.val = features::ReadPcncDir((fs::path(cfg.data_dir) / "val").string());
  std::error_code ec;
  fs::create_directories(cfg.out_dir, ec);
  if (ec) throw core::Error(cfg.out_dir + ": cannot create: " + ec.message());
  StudyRun run(cfg, split, StudyTrainings(cfg));
  run.record["train_config"] = nlohmann::json::parse(TrainConfigJson(cfg.train));
  run.record["seeds"] = cfg.seeds;
  if (cfg.table3) RunTable3(&run);
  if (cfg.fig9) RunFig9(&run);
  run.summary.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  run.record["trainings"] = run.summary.trainings;
  run.record["seconds"] = run.summary.seconds;
  std::ofstream(fs::path(cfg.out_dir) / "study.json") << run.record.dump(2) << '\n';
  return run.summary;
}

}  // namespace p2cws::intent
