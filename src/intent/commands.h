// The work behind `p2cws intent train | eval | study | cv` (paper Section V, Table III, Fig. 9;
// docs/INTENTION.md), one function per subcommand: each reads the PCNC feature rows, builds the
// windows, trains or loads a model, evaluates it, writes the files it was asked for and returns
// what the command prints (Text(), and Json() for `--json`).
//
// Training recipes come from TrainFlagValues: a named preset (presets.h) fills the recipe first
// and every flag the user gave overrides it; without a preset the flags' defaults are the
// recipe. Torch-free header (LibTorch stays inside src/intent/*.cpp); the library, and so these
// commands, exist only in builds with P2CWS_WITH_TORCH.
//
// Errors: core::Error for a bad flag value (the message names the flag, e.g. "--stride: ..."),
// a missing or malformed CSV or model file (the message names the file and line), a window
// request no track fits, or an output file that cannot be written.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "intent/crossval.h"
#include "intent/metrics.h"
#include "intent/presets.h"
#include "intent/study.h"
#include "intent/trainer.h"

namespace p2cws::intent {

// The training flags shared by `train` and `cv`, with their command-line defaults. `given`
// holds the names (without "--") of the flags given on the command line, e.g. "arch".
struct TrainFlagValues {
  std::string drop, preset, arch = "gru", horizons = "1.5", stride = "reference", mode = "pcnc",
                            select = "val-accuracy", target = "state";
  int layers = 2, hidden = 64, heads = 4, epochs = 10, batch = 4, lr_step = 5, ensemble = 1,
      threads = 1;
  double context = 0.5, lr = 1e-4, weight_decay = 1e-4, gamma = 0.1, clip = 0.1;
  float dropout = 0.f, transition_weight = 1.f, threshold = 0.5f;
  uint64_t seed = 42;
  bool no_state = false, standardize = false, verbose = false, no_pose = false, loc_onehot = false;
  std::set<std::string> given;

  bool Given(const std::string& name) const { return given.count(name) > 0; }
};

// The recipe the flags describe (preset first, then the given flags). Throws core::Error on
// an unknown preset, architecture, stride, select or target, or malformed horizons.
Preset ResolveTrainFlags(const TrainFlagValues& flags);

// One line about a model: "gru 2x64, with state, c 0.5 s (T 15), horizons 1.5".
std::string DescribeModel(const ModelInfo& info);
// Per horizon: windows, accuracy, F1, confusion, copy-state and majority baselines,
// transitions, NLL, keyed by HorizonKey().
nlohmann::json MetricsJson(const std::vector<HorizonMetrics>& metrics);
// The same as a fixed-width table with a header line.
void WriteMetricsTable(const std::vector<HorizonMetrics>& metrics, std::ostream& out);

// ---- intent train: train on DIR/train, early-stop on DIR/val, save the model.
struct TrainCommandOptions {
  std::string data_dir;  // holds train/ and val/
  std::string out;       // model file to write
  TrainFlagValues flags;
};
struct TrainCommandResult {
  std::string out, data_dir;
  ModelInfo info;
  int64_t parameters = 0;  // per member
  int train_windows = 0;
  TrainReport report;
  std::vector<HorizonMetrics> val;  // the saved model on DIR/val
  std::string Text() const;
};
TrainCommandResult TrainCommand(const TrainCommandOptions& options);

// ---- intent eval: a saved model on a folder of CSVs (or one CSV).
struct EvalCommandOptions {
  std::string model, data;
  std::string dump;  // CSV of every window (frames, state, labels, P, decision); empty: none
};
struct EvalCommandResult {
  std::string model, data;
  ModelInfo info;
  size_t tracks = 0;
  std::vector<HorizonMetrics> metrics;
  nlohmann::json Json() const;
  std::string Text() const;
};
EvalCommandResult EvalCommand(const EvalCommandOptions& options);

// ---- intent study: Table III and Fig. 9 (study.h).
struct StudyCommandOptions {
  StudyConfig study;
  std::string only = "all";  // all | table3 | fig9
  int threads = 1;           // LibTorch threads per training
};
struct StudyCommandResult {
  StudySummary summary;
  std::string out_dir;
  std::string Text() const;
};
StudyCommandResult StudyCommand(const StudyCommandOptions& options);

// ---- intent cv: grouped k-fold cross-validation by video on DIR/train (crossval.h).
struct CrossValCommandOptions {
  std::string data_dir;  // holds train/ (and val/ when the recipe selects on validation)
  int folds = 8;
  std::string dump;  // CSV of every out-of-fold window; empty: none
  TrainFlagValues flags;
};
struct CrossValCommandResult {
  std::string data_dir;
  int folds = 0;
  Preset recipe;
  CrossValResult cv;
  nlohmann::json Json() const;
  std::string Text() const;
};
CrossValCommandResult CrossValCommand(const CrossValCommandOptions& options);

}  // namespace p2cws::intent
