// `p2cws intent` end to end through the binary (P2CWS_BIN): train -> model file -> eval --json,
// and the bad-input paths (missing column, text in a numeric cell, a window request longer
// than every track, an incompatible model file) as clear errors with a non-zero exit.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/test_paths.h"
#include "features/pcnc_csv.h"
#include "intent/dataset.h"
#include "intent/intent_model.h"
#include "intent/trainer.h"

namespace {

namespace fs = std::filesystem;
namespace ft = p2cws::features;

struct CmdResult {
  int code = -1;
  std::string out;
};

CmdResult Exec(const std::string& args) {
  const char* bin = std::getenv("P2CWS_BIN");
  CmdResult r;
  if (!bin) return r;
  const std::string cmd = std::string(bin) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Two pedestrians per split who walk into the road after 2 s.
void WriteSplit(const fs::path& dir, int video0) {
  fs::create_directories(dir);
  for (int p = 0; p < 2; ++p) {
    ft::PcncTrack t{"", std::to_string(video0 + p), "1", {}};
    for (int f = 0; f < 150; ++f) {
      ft::PcncRow r;
      r.frame = f;
      r.values.fill(0.1f);
      r.values[ft::kColPSpeed] = 0.01f * f;
      r.values[ft::kColVAngle] = f % 7 ? 0.5f : NAN;
      r.crossing = f >= 60 + 10 * p;
      t.rows.push_back(r);
    }
    ft::WritePcncCsv((dir / ("V" + std::to_string(video0 + p) + "_P1.csv")).string(), {t});
  }
}

class IntentCli : public ::testing::Test {
 protected:
  void SetUp() override {
    P2CWS_REQUIRE_BINARY();
    root_ = fs::temp_directory_path() / ("p2cws_cli_intent_" + std::to_string(::getpid()));
    WriteSplit(root_ / "train", 1);
    WriteSplit(root_ / "val", 11);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

TEST_F(IntentCli, TrainThenEvalJson) {
  const std::string model = (root_ / "m.p2int").string();
  CmdResult t =
      Exec("intent train --data " + root_.string() +
           " --arch ffnn --layers 2 --hidden 8 --epochs 2 --context 0.5 --horizons 0.5,1.5 --out " +
           model);
  ASSERT_EQ(t.code, 0) << t.out;
  ASSERT_TRUE(fs::exists(model));
  const std::string dump = (root_ / "windows.csv").string();
  CmdResult e = Exec("intent eval --model " + model + " --data " + (root_ / "val").string() +
                     " --json --dump " + dump);
  ASSERT_EQ(e.code, 0) << e.out;
  const auto j = nlohmann::json::parse(e.out);

  // The model's own probabilities, from the library on the same model file and windows.
  namespace in = p2cws::intent;
  const in::IntentModel m = in::IntentModel::Load(model);
  const auto set = in::BuildWindowSet(ft::ReadPcncDir((root_ / "val").string()), m.info().protocol,
                                      in::WindowStride::kReference, m.info().features);
  const auto probs = in::Predict(m, set);
  ASSERT_EQ(set.H, 2);

  // Every window of the dump: last_state (col 5), then per horizon label_frame, label, p, pred.
  std::ifstream in_dump(dump);
  std::string line;
  std::getline(in_dump, line);  // header
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in_dump, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    ASSERT_EQ(cells.size(), 6u + 4 * 2) << line;
    rows.push_back(cells);
  }
  ASSERT_EQ(static_cast<int>(rows.size()), set.size());
  const char* keys[] = {"0.5", "1.5"};
  for (int h = 0; h < 2; ++h) {
    ASSERT_TRUE(j["horizons"].contains(keys[h])) << e.out;
    const auto& jm = j["horizons"][keys[h]];
    // The confusion of the model, copy-state and the labels' majority, counted here.
    int64_t tp = 0, tn = 0, fp = 0, fn = 0, copy_right = 0, positives = 0, changes = 0,
            changes_right = 0;
    for (size_t w = 0; w < rows.size(); ++w) {
      const int state = std::stoi(rows[w][5]);
      const int label = std::stoi(rows[w][6 + 4 * h + 1]);
      const float p = std::stof(rows[w][6 + 4 * h + 2]);
      const int pred = std::stoi(rows[w][6 + 4 * h + 3]);
      EXPECT_NEAR(p, probs[w * set.H + h], 1e-5) << "window " << w;
      EXPECT_EQ(pred, p > 0.5f ? 1 : 0) << "window " << w;  // no state input: argmax
      tp += label && pred;
      tn += !label && !pred;
      fp += !label && pred;
      fn += label && !pred;
      copy_right += state == label;
      positives += label;
      changes += state != label;
      changes_right += state != label && pred == label;
    }
    const double n = static_cast<double>(rows.size());
    EXPECT_EQ(jm["windows"].get<int64_t>(), static_cast<int64_t>(rows.size()));
    EXPECT_EQ(jm["confusion"]["tp"].get<int64_t>(), tp);
    EXPECT_EQ(jm["confusion"]["tn"].get<int64_t>(), tn);
    EXPECT_EQ(jm["confusion"]["fp"].get<int64_t>(), fp);
    EXPECT_EQ(jm["confusion"]["fn"].get<int64_t>(), fn);
    EXPECT_DOUBLE_EQ(jm["accuracy"].get<double>(), (tp + tn) / n);
    EXPECT_DOUBLE_EQ(jm["f1"].get<double>(),
                     (2 * tp + fp + fn) ? 2.0 * tp / (2 * tp + fp + fn) : 0);
    EXPECT_DOUBLE_EQ(jm["copy_state_accuracy"].get<double>(), copy_right / n);
    EXPECT_DOUBLE_EQ(jm["majority_accuracy"].get<double>(),
                     std::max<int64_t>(positives, rows.size() - positives) / n);
    EXPECT_EQ(jm["transition_windows"].get<int64_t>(), changes);
    if (changes > 0) {
      EXPECT_DOUBLE_EQ(jm["transition_accuracy"].get<double>(),
                       static_cast<double>(changes_right) / changes);
    }
    // Each pedestrian starts crossing once: the windows that end before the start with a label
    // after it change state, so the transition numbers are exercised.
    EXPECT_GT(changes, 0);
  }
  // A multi-task window needs a label row for every horizon, so both heads share the windows.
  EXPECT_EQ(j["horizons"]["0.5"]["windows"], j["horizons"]["1.5"]["windows"]);
}

TEST_F(IntentCli, BadInputsAreClearErrors) {
  // Missing column.
  const fs::path bad = root_ / "bad";
  fs::create_directories(bad);
  {
    std::ifstream in(root_ / "val" / "V11_P1.csv");
    std::string header, line;
    std::getline(in, header);
    std::ofstream out(bad / "nocol.csv");
    out << header.substr(0, header.rfind(",e_loc")) + ",crossing\n";
  }
  const std::string model = (root_ / "m.p2int").string();
  ASSERT_EQ(Exec("intent train --data " + root_.string() +
                 " --arch gru --layers 1 --hidden 4 "
                 "--epochs 1 --out " +
                 model)
                .code,
            0);
  CmdResult r = Exec("intent eval --model " + model + " --data " + bad.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("nocol.csv"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("e_loc"), std::string::npos) << r.out;

  // Text in a numeric cell.
  fs::remove(bad / "nocol.csv");
  {
    std::ifstream in(root_ / "val" / "V11_P1.csv");
    std::string all((std::istreambuf_iterator<char>(in)), {});
    const size_t line3 = all.find('\n', all.find('\n') + 1) + 1;
    const size_t cell = all.find(",0.100000001,", line3);
    all.replace(cell, 13, ",oops,");
    std::ofstream(bad / "text.csv") << all;
  }
  r = Exec("intent eval --model " + model + " --data " + bad.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("text.csv: line 3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("'oops' is not a number"), std::string::npos) << r.out;

  // A window request longer than every track (150 frames < 30 * (3 + 2.5) - 3 + 1).
  r = Exec("intent train --data " + root_.string() + " --context 3 --horizons 2.5 --out " +
           (root_ / "x.p2int").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("no window"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("163 frames"), std::string::npos) << r.out;

  // Not a model file.
  r = Exec("intent eval --model " + (root_ / "val" / "V11_P1.csv").string() + " --data " +
           (root_ / "val").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("not a P2CWS intention model"), std::string::npos) << r.out;
}

}  // namespace
