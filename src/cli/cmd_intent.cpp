// `p2cws intent train | eval | study | cv`: crossing-intention models of Section V (Table III,
// Fig. 9) on PCNC feature rows. The work of each subcommand is one function of
// src/intent/commands.h; this file parses and prints. Needs LibTorch (P2CWS_WITH_TORCH);
// without it the command is not registered.
#include "cli/command.h"

#ifdef P2CWS_HAVE_TORCH

#include <iostream>
#include <map>
#include <memory>

#include "core/paths.h"
#include "intent/commands.h"

namespace p2cws::cli {
namespace {

namespace in = p2cws::intent;

// Training flags shared by `train` and `cv`, bound to intent::TrainFlagValues; Values() records
// which of them were given (a preset fills the recipe first, every given flag overrides it).
struct TrainFlags {
  in::TrainFlagValues v;
  std::map<std::string, CLI::Option*> opt;

  void Add(CLI::App* cmd) {
    opt["preset"] = cmd->add_option(
        "--preset", v.preset, "Named recipe (best-state, best-nostate, paper); flags override it");
    opt["arch"] =
        cmd->add_option("--arch", v.arch, "ffnn | gru | transformer")->capture_default_str();
    opt["layers"] =
        cmd->add_option("--layers", v.layers, "Layers (Table III: 2-4)")->capture_default_str();
    opt["hidden"] =
        cmd->add_option("--hidden", v.hidden, "Hidden units / transformer d_ff (32, 64, 128)")
            ->capture_default_str();
    opt["heads"] =
        cmd->add_option("--heads", v.heads, "Transformer attention heads")->capture_default_str();
    opt["dropout"] =
        cmd->add_option("--dropout", v.dropout, "Dropout (transformer default 0.1, else 0)");
    opt["context"] = cmd->add_option("--context", v.context, "Context length c in seconds")
                         ->capture_default_str();
    opt["horizons"] = cmd->add_option("--horizons", v.horizons,
                                      "Horizons in seconds, comma separated (one head each)")
                          ->capture_default_str();
    opt["feature-mode"] =
        cmd->add_option(
               "--feature-mode", v.mode,
               "Which extractor made the CSV rows: pcnc (the released PCNC data) | metric (`p2cws "
               "extract --features metric`); recorded in the model, checked at run time")
            ->capture_default_str();
    opt["no-state"] =
        cmd->add_flag("--no-state", v.no_state, "Without the current-state input (50-d F_t)");
    opt["no-pose"] = cmd->add_flag("--no-pose", v.no_pose,
                                   "Drop the 42 pose values from F_t (beyond the paper)");
    opt["location-onehot"] =
        cmd->add_flag("--location-onehot", v.loc_onehot,
                      "e_loc one-hot (road, sidewalk, person, car, none, other)");
    opt["drop"] = cmd->add_option(
        "--drop", v.drop, "Scalar columns to leave out, comma separated (e.g. v_angle,n_group)");
    opt["epochs"] = cmd->add_option("--epochs", v.epochs, "Epochs")->capture_default_str();
    opt["batch"] = cmd->add_option("--batch", v.batch, "Batch size")->capture_default_str();
    opt["lr"] = cmd->add_option("--lr", v.lr, "AdamW learning rate")->capture_default_str();
    opt["weight-decay"] = cmd->add_option("--weight-decay", v.weight_decay, "AdamW weight decay")
                              ->capture_default_str();
    opt["lr-step"] =
        cmd->add_option("--lr-step", v.lr_step, "StepLR step in epochs")->capture_default_str();
    opt["lr-gamma"] =
        cmd->add_option("--lr-gamma", v.gamma, "StepLR factor")->capture_default_str();
    opt["clip"] =
        cmd->add_option("--clip", v.clip, "Gradient-norm clipping (0: off)")->capture_default_str();
    opt["seed"] = cmd->add_option("--seed", v.seed, "Seed")->capture_default_str();
    opt["stride"] = cmd->add_option("--stride", v.stride, "Training windows: reference | dense")
                        ->capture_default_str();
    opt["select"] =
        cmd->add_option("--select", v.select, "Epoch kept: val-accuracy | val-loss | last")
            ->capture_default_str();
    opt["target"] =
        cmd->add_option("--target", v.target, "Heads predict: state | change (needs state)")
            ->capture_default_str();
    opt["standardize"] =
        cmd->add_flag("--standardize", v.standardize, "z-score F_t with train statistics");
    opt["transition-weight"] = cmd->add_option("--transition-weight", v.transition_weight,
                                               "Loss weight of windows that change state")
                                   ->capture_default_str();
    opt["threshold"] = cmd->add_option("--threshold", v.threshold,
                                       "Decision threshold; with state: flip iff P(change) > t")
                           ->capture_default_str();
    opt["ensemble"] = cmd->add_option("--ensemble", v.ensemble, "Members (seeds seed, seed+1, ...)")
                          ->capture_default_str();
    opt["threads"] = cmd->add_option("--threads", v.threads, "LibTorch threads for training")
                         ->capture_default_str();
    opt["verbose"] = cmd->add_flag("--verbose", v.verbose, "Log every epoch");
  }

  in::TrainFlagValues Values() const {
    in::TrainFlagValues out = v;
    out.given.clear();
    for (const auto& [name, option] : opt) {
      if (option->count() > 0) out.given.insert(name);
    }
    return out;
  }
};

void AddTrain(CLI::App* intent) {
  auto* cmd = intent->add_subcommand("train", "Train a model on DIR/train, early-stop on DIR/val");
  auto flags = std::make_shared<TrainFlags>();
  auto o = std::make_shared<in::TrainCommandOptions>();
  o->data_dir = core::DataDir() + "/pcnc";
  cmd->add_option("--data", o->data_dir, "Folder with train/ and val/ CSV folders")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Model file to write")->required();
  flags->Add(cmd);
  cmd->callback([flags, o] {
    o->flags = flags->Values();
    std::cout << in::TrainCommand(*o).Text();
  });
}

void AddEval(CLI::App* intent) {
  auto* cmd = intent->add_subcommand("eval", "Evaluate a model on a folder of CSVs (any split)");
  auto o = std::make_shared<in::EvalCommandOptions>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--model", o->model, "Model file from `intent train`")->required();
  cmd->add_option("--data", o->data, "Folder of PCNC CSVs (or one CSV)")->required();
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->add_option("--dump", o->dump, "Write every window (frames, state, labels, P) as CSV");
  cmd->callback([o, json] {
    const auto r = in::EvalCommand(*o);
    std::cout << (*json ? r.Json().dump(2) + '\n' : r.Text());
  });
}

void AddStudy(CLI::App* intent) {
  auto* cmd = intent->add_subcommand("study", "Regenerate Table III and Fig. 9 on train/val");
  auto o = std::make_shared<in::StudyCommandOptions>();
  o->study.data_dir = core::DataDir() + "/pcnc";
  cmd->add_option("--data", o->study.data_dir, "Folder with train/ and val/")
      ->capture_default_str();
  cmd->add_option("--out", o->study.out_dir, "Output folder (Markdown, CSV, PNG)")->required();
  cmd->add_option("--seeds", o->study.seeds, "Trainings per cell, averaged")->capture_default_str();
  cmd->add_option("--only", o->only, "all | table3 | fig9")->capture_default_str();
  cmd->add_flag("--fig9-from-table", o->study.fig9_from_table,
                "Fig. 9 at this run's best Table III sizes instead of the paper's");
  cmd->add_option("--threads", o->threads, "LibTorch threads per training")->capture_default_str();
  cmd->callback([o] { std::cout << in::StudyCommand(*o).Text(); });
}

void AddCrossVal(CLI::App* intent) {
  auto* cmd = intent->add_subcommand(
      "cv", "Grouped k-fold cross-validation by video on DIR/train (out-of-fold metrics)");
  auto flags = std::make_shared<TrainFlags>();
  auto o = std::make_shared<in::CrossValCommandOptions>();
  auto json = std::make_shared<bool>(false);
  o->data_dir = core::DataDir() + "/pcnc";
  cmd->add_option("--data", o->data_dir, "Folder with train/ (and val/ for --select val-*)")
      ->capture_default_str();
  cmd->add_option("--folds", o->folds, "Folds (videos dealt round-robin)")->capture_default_str();
  cmd->add_option("--dump", o->dump, "Write every out-of-fold window (labels, state, P) as CSV");
  cmd->add_flag("--json", *json, "Print one JSON object");
  flags->Add(cmd);
  cmd->callback([flags, o, json] {
    o->flags = flags->Values();
    const auto r = in::CrossValCommand(*o);
    std::cout << (*json ? r.Json().dump(2) + '\n' : r.Text());
  });
}

CommandRegistrar reg("intent", [](CLI::App& app) {
  auto* intent = app.add_subcommand("intent", "Crossing-intention models (paper Section V)");
  intent->require_subcommand(1);
  AddTrain(intent);
  AddEval(intent);
  AddStudy(intent);
  AddCrossVal(intent);
});

}  // namespace
}  // namespace p2cws::cli

#endif  // P2CWS_HAVE_TORCH
