// ReadMotSeqInfo: frameRate / seqLength of a hand-made MOT16 sequence folder (<seq>/seqinfo.ini
// beside <seq>/det/det.txt), values already known winning, unreadable values and a missing file
// falling back to "unknown".
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "track/mot_format.h"

namespace p2cws::track {
namespace {

namespace fs = std::filesystem;

// A sequence folder <tmp>/<name>/ with det/det.txt and, unless `ini` is null, seqinfo.ini;
// returns the det.txt path.
std::string MakeSequence(const std::string& name, const char* ini) {
  const fs::path seq = fs::path(::testing::TempDir()) / ("p2cws_seqinfo_" + name);
  fs::remove_all(seq);
  fs::create_directories(seq / "det");
  std::ofstream(seq / "det" / "det.txt") << "1,-1,100,100,40,100,0.9\n";
  if (ini) std::ofstream(seq / "seqinfo.ini") << ini;
  return (seq / "det" / "det.txt").string();
}

TEST(MotSeqInfo, ReadsFrameRateAndLength) {
  const std::string det = MakeSequence("good",
                                       "[Sequence]\n"
                                       "name=MOT16-02\n"
                                       "imDir=img1\n"
                                       "frameRate=25\n"
                                       "seqLength=600\n"
                                       "imWidth=1920\n"
                                       "imHeight=1080\n"
                                       "imExt=.jpg\n");
  const MotSeqInfo info = ReadMotSeqInfo(det);
  EXPECT_TRUE(info.found);
  EXPECT_DOUBLE_EQ(info.frame_rate, 25.0);
  EXPECT_EQ(info.length, 600);
  EXPECT_TRUE(info.warnings.empty());
  EXPECT_NE(info.path.find("/det/../seqinfo.ini"), std::string::npos) << info.path;
}

TEST(MotSeqInfo, CrlfAndFractionalRate) {
  const MotSeqInfo info =
      ReadMotSeqInfo(MakeSequence("crlf", "[Sequence]\r\nframeRate=29.97\r\nseqLength=42\r\n"));
  EXPECT_DOUBLE_EQ(info.frame_rate, 29.97);
  EXPECT_EQ(info.length, 42);
}

TEST(MotSeqInfo, KnownValuesWin) {
  const std::string det = MakeSequence("known", "frameRate=25\nseqLength=600\n");
  MotSeqInfo known;
  known.frame_rate = 14;  // e.g. --fps 14
  const MotSeqInfo info = ReadMotSeqInfo(det, known);
  EXPECT_DOUBLE_EQ(info.frame_rate, 14.0);
  EXPECT_EQ(info.length, 600);
}

TEST(MotSeqInfo, UnreadableValueIsSkippedWithAWarning) {
  const std::string det = MakeSequence("bad",
                                       "[Sequence]\n"
                                       "frameRate=fast\n"
                                       "seqLength=\n");
  const MotSeqInfo info = ReadMotSeqInfo(det);
  EXPECT_TRUE(info.found);
  EXPECT_LE(info.frame_rate, 0);  // unknown: the caller's fallback applies
  EXPECT_LE(info.length, 0);
  ASSERT_EQ(info.warnings.size(), 2u);
  EXPECT_EQ(info.warnings[0], info.path + ": ignoring unreadable 'frameRate=fast'");
  EXPECT_EQ(info.warnings[1], info.path + ": ignoring unreadable 'seqLength='");
}

TEST(MotSeqInfo, MissingFileLeavesEverythingUnknown) {
  const MotSeqInfo info = ReadMotSeqInfo(MakeSequence("none", nullptr));
  EXPECT_FALSE(info.found);
  EXPECT_LE(info.frame_rate, 0);
  EXPECT_LE(info.length, 0);
  EXPECT_TRUE(info.warnings.empty());
}

}  // namespace
}  // namespace p2cws::track
