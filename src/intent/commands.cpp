#include "intent/commands.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>

#include "core/error.h"
#include "features/pcnc_csv.h"

namespace p2cws::intent {
namespace {

std::vector<double> ParseHorizons(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size())
      throw core::Error("--horizons: '" + item + "' is not a number (expected e.g. 0.5,1,1.5)");
    out.push_back(v);
  }
  if (out.empty()) throw core::Error("--horizons: empty list");
  return out;
}

// The model and feature half of the recipe: preset values unless the flag was given (or there
// is no preset, then the flag's default).
void ResolveModelFlags(const TrainFlagValues& f, Preset* p) {
  const bool preset = f.Given("preset");
  if (f.Given("arch") || !preset) p->spec.arch = ParseArch(f.arch);
  if (f.Given("layers") || !preset) p->spec.layers = f.layers;
  if (f.Given("hidden") || !preset) p->spec.hidden = f.hidden;
  if (f.Given("heads") || !preset) p->spec.heads = f.heads;
  if (f.Given("dropout"))
    p->spec.dropout = f.dropout;
  else if (!preset)
    p->spec.dropout = p->spec.arch == Arch::kTransformer ? 0.1f : 0.f;
  if (f.Given("context") || !preset) p->protocol.context_s = f.context;
  if (f.Given("horizons") || !preset) p->protocol.horizons_s = ParseHorizons(f.horizons);
  if (f.Given("feature-mode")) p->features.mode = f.mode;
  features::ValidateFeatureConfig(p->features);
  if (f.Given("no-state")) p->features.with_state = !f.no_state;
  if (f.Given("no-pose")) p->features.pose = !f.no_pose;
  if (f.Given("location-onehot")) p->features.location_onehot = f.loc_onehot;
  if (f.Given("drop")) {
    p->features.drop.clear();
    std::stringstream ss(f.drop);
    std::string item;
    while (std::getline(ss, item, ',')) p->features.drop.push_back(item);
    features::ValidateFeatureConfig(p->features);
  }
}

// The training half: preset values unless the flag was given.
void ResolveTrainingFlags(const TrainFlagValues& f, TrainConfig* t) {
  if (f.Given("epochs")) t->epochs = f.epochs;
  if (f.Given("batch")) t->batch_size = f.batch;
  if (f.Given("lr")) t->lr = f.lr;
  if (f.Given("weight-decay")) t->weight_decay = f.weight_decay;
  if (f.Given("lr-step")) t->lr_step_epochs = f.lr_step;
  if (f.Given("lr-gamma")) t->lr_gamma = f.gamma;
  if (f.Given("clip")) t->clip_norm = f.clip;
  if (f.Given("seed")) t->seed = f.seed;
  if (f.Given("stride")) {
    if (f.stride != "reference" && f.stride != "dense")
      throw core::Error("--stride: '" + f.stride + "' (expected reference or dense)");
    t->stride = f.stride == "dense" ? WindowStride::kDense : WindowStride::kReference;
  }
  if (f.Given("select")) t->select = ParseSelectBy(f.select);
  if (f.Given("target")) {
    if (f.target != "state" && f.target != "change")
      throw core::Error("--target: '" + f.target + "' (expected state or change)");
    t->predict_change = f.target == "change";
  }
  if (f.Given("standardize")) t->standardize = f.standardize;
  if (f.Given("transition-weight")) t->transition_weight = f.transition_weight;
  if (f.Given("ensemble")) t->ensemble = f.ensemble;
  if (f.Given("threshold")) t->threshold = f.threshold;
  if (f.Given("threads")) t->threads = f.threads;
  t->verbose = f.verbose;
}

std::vector<features::PcncTrack> ReadTracks(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) return features::ReadPcncCsv(path);
  return features::ReadPcncDir(path);
}

// `intent eval --dump`: one row per window with its frames, state, and per horizon the label
// frame, label, P(crossing) and the decision.
void WriteEvalDump(const std::string& path, const std::vector<features::PcncTrack>& tracks,
                   const WindowSet& set, const std::vector<float>& probs, const ModelInfo& info) {
  std::ofstream o(path);
  if (!o) throw core::Error(path + ": cannot open for writing");
  o << "source,video,ped_id,first_frame,last_frame,last_state";
  for (double h : set.horizons_s)
    o << ",label_frame_" << HorizonKey(h) << ",label_" << HorizonKey(h) << ",p_" << HorizonKey(h)
      << ",pred_" << HorizonKey(h);
  o << '\n';
  for (int w = 0; w < set.size(); ++w) {
    const auto& win = set.windows[w];
    const auto& t = tracks[win.track];
    o << t.source << ',' << t.video << ',' << t.ped_id << ',' << t.rows[win.rows.front()].frame
      << ',' << t.rows[win.rows.back()].frame << ',' << set.last_state[w];
    for (int h = 0; h < set.H; ++h) {
      const float p = probs[static_cast<size_t>(w) * set.H + h];
      o << ',' << t.rows[win.label_rows[h]].frame << ',' << set.Label(w, h) << ',' << p << ','
        << Decide(p, set.last_state[w], info.thresholds[h], info.features.with_state);
    }
    o << '\n';
  }
}

// `intent cv --dump`: one row per out-of-fold window with its fold, labels and probabilities.
void WriteCrossValDump(const std::string& path, const CrossValResult& r) {
  std::ofstream o(path);
  if (!o) throw core::Error(path + ": cannot open for writing");
  o << "fold,video,track_in_fold,last_row,last_state";
  for (double h : r.windows.horizons_s) o << ",label_" << HorizonKey(h);
  for (double h : r.windows.horizons_s) o << ",p_" << HorizonKey(h);
  o << '\n';
  for (int w = 0; w < r.windows.size(); ++w) {
    const auto& win = r.windows.windows[w];
    o << r.fold[w] << ',' << r.windows.group[w] << ',' << win.track << ',' << win.rows.back() << ','
      << r.windows.last_state[w];
    for (int h = 0; h < r.windows.H; ++h) o << ',' << r.windows.Label(w, h);
    for (int h = 0; h < r.windows.H; ++h)
      o << ',' << r.probs[static_cast<size_t>(w) * r.windows.H + h];
    o << '\n';
  }
}

}  // namespace

Preset ResolveTrainFlags(const TrainFlagValues& flags) {
  Preset p;
  p.name = "custom";
  if (flags.Given("preset")) p = GetPreset(flags.preset);
  ResolveModelFlags(flags, &p);
  ResolveTrainingFlags(flags, &p.train);
  return p;
}

std::string DescribeModel(const ModelInfo& i) {
  std::ostringstream s;
  s << ArchName(i.spec.arch) << ' ' << i.spec.layers << 'x' << i.spec.hidden
    << (i.features.with_state ? ", with state" : ", without state") << ", c "
    << i.protocol.context_s << " s (T " << i.context_rows << "), horizons";
  for (double h : i.protocol.horizons_s) s << ' ' << HorizonKey(h);
  if (i.predict_change) s << ", change heads";
  if (i.members > 1) s << ", ensemble of " << i.members;
  return s.str();
}

nlohmann::json MetricsJson(const std::vector<HorizonMetrics>& ms) {
  nlohmann::json hj = nlohmann::json::object();
  for (const auto& m : ms) {
    hj[HorizonKey(m.horizon_s)] = {
        {"windows", m.windows()},
        {"accuracy", m.model.Accuracy()},
        {"f1", m.model.F1()},
        {"copy_state_accuracy", m.copy_state.Accuracy()},
        {"majority_accuracy", m.majority.Accuracy()},
        {"transition_windows", m.transition_windows()},
        {"transition_accuracy", m.transition_accuracy()},
        {"confusion",
         {{"tp", m.model.tp}, {"tn", m.model.tn}, {"fp", m.model.fp}, {"fn", m.model.fn}}},
        {"copy_state_f1", m.copy_state.F1()},
        {"majority_f1", m.majority.F1()},
        {"majority_label", m.majority_label},
        {"nll", m.nll}};
  }
  return hj;
}

void WriteMetricsTable(const std::vector<HorizonMetrics>& ms, std::ostream& o) {
  char line[400];
  std::snprintf(line, sizeof(line),
                "%-7s %7s | %8s %6s %5s %5s %5s %5s | %10s %6s | %8s | %11s %8s\n", "horizon",
                "windows", "accuracy", "F1", "TP", "TN", "FP", "FN", "copy-state", "F1", "majority",
                "transitions", "accuracy");
  o << line;
  for (const auto& m : ms) {
    std::snprintf(
        line, sizeof(line),
        "%-7s %7lld | %8.4f %6.4f %5lld %5lld %5lld %5lld | %10.4f %6.4f | %8.4f | %11lld %8.4f\n",
        (HorizonKey(m.horizon_s) + " s").c_str(), static_cast<long long>(m.windows()),
        m.model.Accuracy(), m.model.F1(), static_cast<long long>(m.model.tp),
        static_cast<long long>(m.model.tn), static_cast<long long>(m.model.fp),
        static_cast<long long>(m.model.fn), m.copy_state.Accuracy(), m.copy_state.F1(),
        m.majority.Accuracy(), static_cast<long long>(m.transition_windows()),
        m.transition_accuracy());
    o << line;
  }
}

// ---- train

TrainCommandResult TrainCommand(const TrainCommandOptions& options) {
  const Preset recipe = ResolveTrainFlags(options.flags);
  const auto train_tracks = features::ReadPcncDir(options.data_dir + "/train");
  const auto val_tracks = features::ReadPcncDir(options.data_dir + "/val");
  const auto train =
      BuildWindowSet(train_tracks, recipe.protocol, recipe.train.stride, recipe.features);
  const auto val =
      BuildWindowSet(val_tracks, recipe.protocol, WindowStride::kReference, recipe.features);
  TrainCommandResult r;
  IntentModel model =
      Train(train, &val, recipe.spec, recipe.features, recipe.protocol, recipe.train, &r.report);
  {
    auto j = nlohmann::json::parse(model.info().training_json);
    j["preset"] = recipe.name;
    j["data"] = options.data_dir;
    model.mutable_info().training_json = j.dump();
  }
  model.Save(options.out);
  r.out = options.out;
  r.data_dir = options.data_dir;
  r.info = model.info();
  r.parameters = model.NumParameters();
  r.train_windows = train.size();
  r.val =
      Evaluate(val, Predict(model, val), model.info().thresholds, model.info().features.with_state);
  return r;
}

std::string TrainCommandResult::Text() const {
  std::ostringstream o;
  o << "model: " << out << "  (" << DescribeModel(info) << ", " << parameters
    << " parameters per member)\n"
    << "trained on " << train_windows << " windows in " << report.seconds << " s; kept epoch";
  for (int e : report.best_epoch) o << ' ' << e;
  o << "\nval (" << data_dir << "/val):\n";
  WriteMetricsTable(val, o);
  return o.str();
}

// ---- eval

EvalCommandResult EvalCommand(const EvalCommandOptions& options) {
  const IntentModel model = IntentModel::Load(options.model);
  const auto tracks = ReadTracks(options.data);
  const auto set = BuildWindowSet(tracks, model.info().protocol, WindowStride::kReference,
                                  model.info().features);
  const auto probs = Predict(model, set);
  EvalCommandResult r;
  r.model = options.model;
  r.data = options.data;
  r.info = model.info();
  r.tracks = tracks.size();
  r.metrics = Evaluate(set, probs, r.info.thresholds, r.info.features.with_state);
  if (!options.dump.empty()) WriteEvalDump(options.dump, tracks, set, probs, r.info);
  return r;
}

nlohmann::json EvalCommandResult::Json() const {
  nlohmann::json j;
  j["model"] = model;
  j["data"] = data;
  j["horizons"] = MetricsJson(metrics);
  return j;
}

std::string EvalCommandResult::Text() const {
  std::ostringstream o;
  o << "model: " << model << "  (" << DescribeModel(info) << ")\n"
    << "data:  " << data << "  (" << tracks << " tracks)\n";
  WriteMetricsTable(metrics, o);
  return o.str();
}

// ---- study

StudyCommandResult StudyCommand(const StudyCommandOptions& options) {
  const std::string& only = options.only;
  if (only != "all" && only != "table3" && only != "fig9")
    throw core::Error("--only: '" + only + "' (expected all, table3 or fig9)");
  StudyConfig cfg = options.study;
  cfg.table3 = only != "fig9";
  cfg.fig9 = only != "table3";
  cfg.train.threads = options.threads;
  StudyCommandResult r;
  r.summary = RunStudy(cfg);
  r.out_dir = cfg.out_dir;
  return r;
}

std::string StudyCommandResult::Text() const {
  std::ostringstream o;
  o << "study: " << summary.trainings << " trainings in " << summary.seconds << " s -> " << out_dir
    << "\n";
  return o.str();
}

// ---- cv

CrossValCommandResult CrossValCommand(const CrossValCommandOptions& options) {
  CrossValCommandResult r;
  r.recipe = ResolveTrainFlags(options.flags);
  r.data_dir = options.data_dir;
  r.folds = options.folds;
  const auto tracks = features::ReadPcncDir(options.data_dir + "/train");
  std::vector<features::PcncTrack> val;
  const bool use_val = r.recipe.train.select != SelectBy::kLastEpoch;
  if (use_val) val = features::ReadPcncDir(options.data_dir + "/val");
  r.cv = CrossValidate(tracks, use_val ? &val : nullptr, options.folds, r.recipe.spec,
                       r.recipe.features, r.recipe.protocol, r.recipe.train);
  if (!options.dump.empty()) WriteCrossValDump(options.dump, r.cv);
  return r;
}

nlohmann::json CrossValCommandResult::Json() const {
  nlohmann::json j;
  j["data"] = data_dir + "/train";
  j["folds"] = folds;
  j["recipe"] = nlohmann::json::parse(TrainConfigJson(recipe.train));
  j["horizons"] = MetricsJson(cv.pooled);
  return j;
}

std::string CrossValCommandResult::Text() const {
  ModelInfo info;
  info.spec = recipe.spec;
  info.features = recipe.features;
  info.protocol = recipe.protocol;
  info.context_rows = recipe.protocol.ContextRows();
  info.predict_change = recipe.train.predict_change;
  info.members = recipe.train.ensemble;
  std::ostringstream o;
  o << "cv: " << folds << " folds by video over " << data_dir << "/train  (" << DescribeModel(info)
    << ")\n";
  WriteMetricsTable(cv.pooled, o);
  return o.str();
}

}  // namespace p2cws::intent
