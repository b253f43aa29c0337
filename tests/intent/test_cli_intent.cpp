// `p2cws intent` end to end through the binary (P2CWS_BIN): train -> model file -> eval --json,
// and the bad-input paths (missing column, text in a numeric cell, a window request longer
// than every track, an incompatible model file) as clear errors with a non-zero exit.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_paths.h"
#include "features/pcnc_csv.h"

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
  CmdResult t = Exec("intent train --data " + root_.string() +
               " --arch ffnn --layers 2 --hidden 8 --epochs 2 --context 0.5 --horizons 0.5,1.5 --out " + model);
  ASSERT_EQ(t.code, 0) << t.out;
  ASSERT_TRUE(fs::exists(model));
  CmdResult e = Exec("intent eval --model " + model + " --data " + (root_ / "val").string() + " --json");
  ASSERT_EQ(e.code, 0) << e.out;
  const auto j = nlohmann::json::parse(e.out);
  for (const char* h : {"0.5", "1.5"}) {
    ASSERT_TRUE(j["horizons"].contains(h)) << e.out;
    const auto& m = j["horizons"][h];
    for (const char* key : {"windows", "accuracy", "f1", "copy_state_accuracy", "majority_accuracy",
                            "transition_windows", "transition_accuracy"})
      EXPECT_TRUE(m.contains(key)) << key;
    EXPECT_GT(m["windows"].get<int>(), 0);
    EXPECT_GE(m["copy_state_accuracy"].get<double>(), 0.5);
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
  ASSERT_EQ(Exec("intent train --data " + root_.string() + " --arch gru --layers 1 --hidden 4 "
                 "--epochs 1 --out " + model).code, 0);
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
