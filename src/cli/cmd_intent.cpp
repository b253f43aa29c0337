// `p2cws intent train | eval | study | cv`: crossing-intention models of Section V (Table III,
// Fig. 9) on PCNC feature rows. Needs LibTorch (P2CWS_WITH_TORCH); without it the command is
// not registered.
#include "cli/command.h"

#ifdef P2CWS_HAVE_TORCH

#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/paths.h"
#include "features/pcnc_csv.h"
#include "intent/crossval.h"
#include "intent/metrics.h"
#include "intent/presets.h"
#include "intent/study.h"
#include "intent/trainer.h"

namespace p2cws::cli {
namespace {

namespace in = p2cws::intent;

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

// Training flags shared by `train` and `cv`; a preset fills the recipe first, and every flag
// given on the command line overrides it.
struct TrainFlags {
  std::string drop, preset, arch = "gru", horizons = "1.5", stride = "reference", mode = "pcnc",
                            select = "val-accuracy", target = "state";
  int layers = 2, hidden = 64, heads = 4, epochs = 10, batch = 4, lr_step = 5, ensemble = 1,
      threads = 1;
  double context = 0.5, lr = 1e-4, weight_decay = 1e-4, gamma = 0.1, clip = 0.1;
  float dropout = 0.f, transition_weight = 1.f, threshold = 0.5f;
  uint64_t seed = 42;
  bool no_state = false, standardize = false, verbose = false, no_pose = false, loc_onehot = false;
  std::map<std::string, CLI::Option*> opt;

  void Add(CLI::App* cmd) {
    opt["preset"] = cmd->add_option(
        "--preset", preset, "Named recipe (best-state, best-nostate, paper); flags override it");
    opt["arch"] =
        cmd->add_option("--arch", arch, "ffnn | gru | transformer")->capture_default_str();
    opt["layers"] =
        cmd->add_option("--layers", layers, "Layers (Table III: 2-4)")->capture_default_str();
    opt["hidden"] =
        cmd->add_option("--hidden", hidden, "Hidden units / transformer d_ff (32, 64, 128)")
            ->capture_default_str();
    opt["heads"] =
        cmd->add_option("--heads", heads, "Transformer attention heads")->capture_default_str();
    opt["dropout"] =
        cmd->add_option("--dropout", dropout, "Dropout (transformer default 0.1, else 0)");
    opt["context"] =
        cmd->add_option("--context", context, "Context length c in seconds")->capture_default_str();
    opt["horizons"] = cmd->add_option("--horizons", horizons,
                                      "Horizons in seconds, comma separated (one head each)")
                          ->capture_default_str();
    opt["feature-mode"] =
        cmd->add_option(
               "--feature-mode", mode,
               "Which extractor made the CSV rows: pcnc (the released PCNC data) | metric (`p2cws "
               "extract --features metric`); recorded in the model, checked at run time")
            ->capture_default_str();
    opt["no-state"] =
        cmd->add_flag("--no-state", no_state, "Without the current-state input (50-d F_t)");
    opt["no-pose"] =
        cmd->add_flag("--no-pose", no_pose, "Drop the 42 pose values from F_t (beyond the paper)");
    opt["location-onehot"] =
        cmd->add_flag("--location-onehot", loc_onehot,
                      "e_loc one-hot (road, sidewalk, person, car, none, other)");
    opt["drop"] = cmd->add_option(
        "--drop", drop, "Scalar columns to leave out, comma separated (e.g. v_angle,n_group)");
    opt["epochs"] = cmd->add_option("--epochs", epochs, "Epochs")->capture_default_str();
    opt["batch"] = cmd->add_option("--batch", batch, "Batch size")->capture_default_str();
    opt["lr"] = cmd->add_option("--lr", lr, "AdamW learning rate")->capture_default_str();
    opt["weight-decay"] = cmd->add_option("--weight-decay", weight_decay, "AdamW weight decay")
                              ->capture_default_str();
    opt["lr-step"] =
        cmd->add_option("--lr-step", lr_step, "StepLR step in epochs")->capture_default_str();
    opt["lr-gamma"] = cmd->add_option("--lr-gamma", gamma, "StepLR factor")->capture_default_str();
    opt["clip"] =
        cmd->add_option("--clip", clip, "Gradient-norm clipping (0: off)")->capture_default_str();
    opt["seed"] = cmd->add_option("--seed", seed, "Seed")->capture_default_str();
    opt["stride"] = cmd->add_option("--stride", stride, "Training windows: reference | dense")
                        ->capture_default_str();
    opt["select"] =
        cmd->add_option("--select", select, "Epoch kept: val-accuracy | val-loss | last")
            ->capture_default_str();
    opt["target"] =
        cmd->add_option("--target", target, "Heads predict: state | change (needs state)")
            ->capture_default_str();
    opt["standardize"] =
        cmd->add_flag("--standardize", standardize, "z-score F_t with train statistics");
    opt["transition-weight"] = cmd->add_option("--transition-weight", transition_weight,
                                               "Loss weight of windows that change state")
                                   ->capture_default_str();
    opt["threshold"] = cmd->add_option("--threshold", threshold,
                                       "Decision threshold; with state: flip iff P(change) > t")
                           ->capture_default_str();
    opt["ensemble"] = cmd->add_option("--ensemble", ensemble, "Members (seeds seed, seed+1, ...)")
                          ->capture_default_str();
    opt["threads"] = cmd->add_option("--threads", threads, "LibTorch threads for training")
                         ->capture_default_str();
    opt["verbose"] = cmd->add_flag("--verbose", verbose, "Log every epoch");
  }
  bool Given(const std::string& name) const { return opt.at(name)->count() > 0; }

  in::Preset Resolve() const {
    in::Preset p;
    p.name = "custom";
    if (Given("preset")) p = in::GetPreset(preset);
    if (Given("arch") || !Given("preset")) p.spec.arch = in::ParseArch(arch);
    if (Given("layers") || !Given("preset")) p.spec.layers = layers;
    if (Given("hidden") || !Given("preset")) p.spec.hidden = hidden;
    if (Given("heads") || !Given("preset")) p.spec.heads = heads;
    if (Given("dropout"))
      p.spec.dropout = dropout;
    else if (!Given("preset"))
      p.spec.dropout = p.spec.arch == in::Arch::kTransformer ? 0.1f : 0.f;
    if (Given("context") || !Given("preset")) p.protocol.context_s = context;
    if (Given("horizons") || !Given("preset")) p.protocol.horizons_s = ParseHorizons(horizons);
    if (Given("feature-mode")) p.features.mode = mode;
    features::ValidateFeatureConfig(p.features);
    if (Given("no-state")) p.features.with_state = !no_state;
    if (Given("no-pose")) p.features.pose = !no_pose;
    if (Given("location-onehot")) p.features.location_onehot = loc_onehot;
    if (Given("drop")) {
      p.features.drop.clear();
      std::stringstream ss(drop);
      std::string item;
      while (std::getline(ss, item, ',')) p.features.drop.push_back(item);
      features::ValidateFeatureConfig(p.features);
    }
    auto& t = p.train;
    if (Given("epochs")) t.epochs = epochs;
    if (Given("batch")) t.batch_size = batch;
    if (Given("lr")) t.lr = lr;
    if (Given("weight-decay")) t.weight_decay = weight_decay;
    if (Given("lr-step")) t.lr_step_epochs = lr_step;
    if (Given("lr-gamma")) t.lr_gamma = gamma;
    if (Given("clip")) t.clip_norm = clip;
    if (Given("seed")) t.seed = seed;
    if (Given("stride")) {
      if (stride != "reference" && stride != "dense")
        throw core::Error("--stride: '" + stride + "' (expected reference or dense)");
      t.stride = stride == "dense" ? in::WindowStride::kDense : in::WindowStride::kReference;
    }
    if (Given("select")) t.select = in::ParseSelectBy(select);
    if (Given("target")) {
      if (target != "state" && target != "change")
        throw core::Error("--target: '" + target + "' (expected state or change)");
      t.predict_change = target == "change";
    }
    if (Given("standardize")) t.standardize = standardize;
    if (Given("transition-weight")) t.transition_weight = transition_weight;
    if (Given("ensemble")) t.ensemble = ensemble;
    if (Given("threshold")) t.threshold = threshold;
    if (Given("threads")) t.threads = threads;
    t.verbose = verbose;
    return p;
  }
};

std::string Describe(const in::ModelInfo& i) {
  std::ostringstream s;
  s << in::ArchName(i.spec.arch) << ' ' << i.spec.layers << 'x' << i.spec.hidden
    << (i.features.with_state ? ", with state" : ", without state") << ", c "
    << i.protocol.context_s << " s (T " << i.context_rows << "), horizons";
  for (double h : i.protocol.horizons_s) s << ' ' << in::HorizonKey(h);
  if (i.predict_change) s << ", change heads";
  if (i.members > 1) s << ", ensemble of " << i.members;
  return s.str();
}

nlohmann::json MetricsJson(const std::vector<in::HorizonMetrics>& ms) {
  nlohmann::json hj = nlohmann::json::object();
  for (const auto& m : ms) {
    hj[in::HorizonKey(m.horizon_s)] = {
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

void PrintMetrics(const std::vector<in::HorizonMetrics>& ms, std::ostream& o) {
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
        (in::HorizonKey(m.horizon_s) + " s").c_str(), static_cast<long long>(m.windows()),
        m.model.Accuracy(), m.model.F1(), static_cast<long long>(m.model.tp),
        static_cast<long long>(m.model.tn), static_cast<long long>(m.model.fp),
        static_cast<long long>(m.model.fn), m.copy_state.Accuracy(), m.copy_state.F1(),
        m.majority.Accuracy(), static_cast<long long>(m.transition_windows()),
        m.transition_accuracy());
    o << line;
  }
}

std::vector<features::PcncTrack> ReadTracks(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) return features::ReadPcncCsv(path);
  return features::ReadPcncDir(path);
}

CommandRegistrar reg("intent", [](CLI::App& app) {
  auto* intent = app.add_subcommand("intent", "Crossing-intention models (paper Section V)");
  intent->require_subcommand(1);

  // ---- train
  {
    auto* cmd =
        intent->add_subcommand("train", "Train a model on DIR/train, early-stop on DIR/val");
    auto flags = std::make_shared<TrainFlags>();
    auto data = std::make_shared<std::string>(core::DataDir() + "/pcnc");
    auto out = std::make_shared<std::string>();
    cmd->add_option("--data", *data, "Folder with train/ and val/ CSV folders")
        ->capture_default_str();
    cmd->add_option("--out", *out, "Model file to write")->required();
    flags->Add(cmd);
    cmd->callback([flags, data, out] {
      const in::Preset recipe = flags->Resolve();
      const auto train_tracks = features::ReadPcncDir(*data + "/train");
      const auto val_tracks = features::ReadPcncDir(*data + "/val");
      const auto train =
          in::BuildWindowSet(train_tracks, recipe.protocol, recipe.train.stride, recipe.features);
      const auto val = in::BuildWindowSet(val_tracks, recipe.protocol, in::WindowStride::kReference,
                                          recipe.features);
      in::TrainReport report;
      in::IntentModel model = in::Train(train, &val, recipe.spec, recipe.features, recipe.protocol,
                                        recipe.train, &report);
      {
        auto j = nlohmann::json::parse(model.info().training_json);
        j["preset"] = recipe.name;
        j["data"] = *data;
        model.mutable_info().training_json = j.dump();
      }
      model.Save(*out);
      std::cout << "model: " << *out << "  (" << Describe(model.info()) << ", "
                << model.NumParameters() << " parameters per member)\n"
                << "trained on " << train.size() << " windows in " << report.seconds
                << " s; kept epoch";
      for (int e : report.best_epoch) std::cout << ' ' << e;
      std::cout << "\nval (" << *data << "/val):\n";
      PrintMetrics(in::Evaluate(val, in::Predict(model, val), model.info().thresholds,
                                model.info().features.with_state),
                   std::cout);
    });
  }

  // ---- eval
  {
    auto* cmd = intent->add_subcommand("eval", "Evaluate a model on a folder of CSVs (any split)");
    auto model_path = std::make_shared<std::string>();
    auto data = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    auto dump = std::make_shared<std::string>();
    cmd->add_option("--model", *model_path, "Model file from `intent train`")->required();
    cmd->add_option("--data", *data, "Folder of PCNC CSVs (or one CSV)")->required();
    cmd->add_flag("--json", *json, "Print one JSON object");
    cmd->add_option("--dump", *dump, "Write every window (frames, state, labels, P) as CSV");
    cmd->callback([model_path, data, json, dump] {
      const in::IntentModel model = in::IntentModel::Load(*model_path);
      const auto tracks = ReadTracks(*data);
      const auto set = in::BuildWindowSet(tracks, model.info().protocol,
                                          in::WindowStride::kReference, model.info().features);
      const auto probs = in::Predict(model, set);
      const auto ms =
          in::Evaluate(set, probs, model.info().thresholds, model.info().features.with_state);
      if (!dump->empty()) {
        std::ofstream o(*dump);
        if (!o) throw core::Error(*dump + ": cannot open for writing");
        o << "source,video,ped_id,first_frame,last_frame,last_state";
        for (double h : set.horizons_s)
          o << ",label_frame_" << in::HorizonKey(h) << ",label_" << in::HorizonKey(h) << ",p_"
            << in::HorizonKey(h) << ",pred_" << in::HorizonKey(h);
        o << '\n';
        for (int w = 0; w < set.size(); ++w) {
          const auto& win = set.windows[w];
          const auto& t = tracks[win.track];
          o << t.source << ',' << t.video << ',' << t.ped_id << ','
            << t.rows[win.rows.front()].frame << ',' << t.rows[win.rows.back()].frame << ','
            << set.last_state[w];
          for (int h = 0; h < set.H; ++h) {
            const float p = probs[static_cast<size_t>(w) * set.H + h];
            o << ',' << t.rows[win.label_rows[h]].frame << ',' << set.Label(w, h) << ',' << p << ','
              << in::Decide(p, set.last_state[w], model.info().thresholds[h],
                            model.info().features.with_state);
          }
          o << '\n';
        }
      }
      if (*json) {
        nlohmann::json j;
        j["model"] = *model_path;
        j["data"] = *data;
        j["horizons"] = MetricsJson(ms);
        std::cout << j.dump(2) << '\n';
        return;
      }
      std::cout << "model: " << *model_path << "  (" << Describe(model.info()) << ")\n"
                << "data:  " << *data << "  (" << tracks.size() << " tracks)\n";
      PrintMetrics(ms, std::cout);
    });
  }

  // ---- study
  {
    auto* cmd = intent->add_subcommand("study", "Regenerate Table III and Fig. 9 on train/val");
    auto cfg = std::make_shared<in::StudyConfig>();
    cfg->data_dir = core::DataDir() + "/pcnc";
    auto only = std::make_shared<std::string>("all");
    auto threads = std::make_shared<int>(1);
    cmd->add_option("--data", cfg->data_dir, "Folder with train/ and val/")->capture_default_str();
    cmd->add_option("--out", cfg->out_dir, "Output folder (Markdown, CSV, PNG)")->required();
    cmd->add_option("--seeds", cfg->seeds, "Trainings per cell, averaged")->capture_default_str();
    cmd->add_option("--only", *only, "all | table3 | fig9")->capture_default_str();
    cmd->add_flag("--fig9-from-table", cfg->fig9_from_table,
                  "Fig. 9 at this run's best Table III sizes instead of the paper's");
    cmd->add_option("--threads", *threads, "LibTorch threads per training")->capture_default_str();
    cmd->callback([cfg, only, threads] {
      if (*only != "all" && *only != "table3" && *only != "fig9")
        throw core::Error("--only: '" + *only + "' (expected all, table3 or fig9)");
      cfg->table3 = *only != "fig9";
      cfg->fig9 = *only != "table3";
      cfg->train.threads = *threads;
      const auto s = in::RunStudy(*cfg);
      std::cout << "study: " << s.trainings << " trainings in " << s.seconds << " s -> "
                << cfg->out_dir << "\n";
    });
  }

  // ---- cv
  {
    auto* cmd = intent->add_subcommand(
        "cv", "Grouped k-fold cross-validation by video on DIR/train (out-of-fold metrics)");
    auto flags = std::make_shared<TrainFlags>();
    auto data = std::make_shared<std::string>(core::DataDir() + "/pcnc");
    auto folds = std::make_shared<int>(8);
    auto json = std::make_shared<bool>(false);
    auto dump = std::make_shared<std::string>();
    cmd->add_option("--data", *data, "Folder with train/ (and val/ for --select val-*)")
        ->capture_default_str();
    cmd->add_option("--folds", *folds, "Folds (videos dealt round-robin)")->capture_default_str();
    cmd->add_option("--dump", *dump, "Write every out-of-fold window (labels, state, P) as CSV");
    cmd->add_flag("--json", *json, "Print one JSON object");
    flags->Add(cmd);
    cmd->callback([flags, data, folds, json, dump] {
      const in::Preset recipe = flags->Resolve();
      const auto tracks = features::ReadPcncDir(*data + "/train");
      std::vector<features::PcncTrack> val;
      const bool use_val = recipe.train.select != in::SelectBy::kLastEpoch;
      if (use_val) val = features::ReadPcncDir(*data + "/val");
      const auto r = in::CrossValidate(tracks, use_val ? &val : nullptr, *folds, recipe.spec,
                                       recipe.features, recipe.protocol, recipe.train);
      if (!dump->empty()) {
        std::ofstream o(*dump);
        if (!o) throw core::Error(*dump + ": cannot open for writing");
        o << "fold,video,track_in_fold,last_row,last_state";
        for (double h : r.windows.horizons_s) o << ",label_" << in::HorizonKey(h);
        for (double h : r.windows.horizons_s) o << ",p_" << in::HorizonKey(h);
        o << '\n';
        for (int w = 0; w < r.windows.size(); ++w) {
          const auto& win = r.windows.windows[w];
          o << r.fold[w] << ',' << r.windows.group[w] << ',' << win.track << ',' << win.rows.back()
            << ',' << r.windows.last_state[w];
          for (int h = 0; h < r.windows.H; ++h) o << ',' << r.windows.Label(w, h);
          for (int h = 0; h < r.windows.H; ++h)
            o << ',' << r.probs[static_cast<size_t>(w) * r.windows.H + h];
          o << '\n';
        }
      }
      if (*json) {
        nlohmann::json j;
        j["data"] = *data + "/train";
        j["folds"] = *folds;
        j["recipe"] = nlohmann::json::parse(in::TrainConfigJson(recipe.train));
        j["horizons"] = MetricsJson(r.pooled);
        std::cout << j.dump(2) << '\n';
        return;
      }
      in::ModelInfo info;
      info.spec = recipe.spec;
      info.features = recipe.features;
      info.protocol = recipe.protocol;
      info.context_rows = recipe.protocol.ContextRows();
      info.predict_change = recipe.train.predict_change;
      info.members = recipe.train.ensemble;
      std::cout << "cv: " << *folds << " folds by video over " << *data << "/train  ("
                << Describe(info) << ")\n";
      PrintMetrics(r.pooled, std::cout);
    });
  }
});

}  // namespace
}  // namespace p2cws::cli

#endif  // P2CWS_HAVE_TORCH
