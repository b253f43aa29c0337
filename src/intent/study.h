// `p2cws intent study`: regenerates the paper's intention study on the released PCNC data.
//
//   Table III: FFNN / GRU / Transformer x 2-4 layers x 32/64/128 hidden, with and without the
//              state input, c = 0.5 s, h = 1.5 s, reference training scheme; accuracy and F1 on
//              val beside the paper's numbers (its test split) and copy-state / majority on the
//              same val windows.  -> table3.md, table3.csv
//   Fig. 9   : each architecture at its best size, context 0.5-3 s x horizon 0.5-2 s, single-task
//              (one model per horizon) and multi-task (one model, four heads), with (SO) and
//              without (SX) state.  -> fig9_<arch>_<ST|MT>.png, fig9.csv, fig9.md
// Torch-free header.
#pragma once

#include <string>
#include <vector>

#include "intent/trainer.h"

namespace p2cws::intent {

struct StudyConfig {
  std::string data_dir;  // holds train/ and val/
  std::string out_dir;
  int seeds = 1;  // trainings per cell (seeds 42, 43, ...); the mean is reported
  bool table3 = true;
  bool fig9 = true;
  std::vector<double> fig9_contexts{0.5, 1.0, 1.5, 2.0, 2.5, 3.0};
  std::vector<double> fig9_horizons{0.5, 1.0, 1.5, 2.0};
  // Fig. 9 sizes: the paper's best per architecture (FFNN 4x128, GRU 3x128, Transformer 2x32),
  // or, with fig9_from_table, the best of this run's Table III (mean of with/without accuracy).
  bool fig9_from_table = false;
  TrainConfig train;  // the reference scheme by default
  bool progress = true;
};

struct StudySummary {
  int trainings = 0;
  double seconds = 0;
};

StudySummary RunStudy(const StudyConfig& config);

}  // namespace p2cws::intent
