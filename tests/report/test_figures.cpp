// The figures' numbers (hand-computed) and their SVG (well-formed XML, bars where expected).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "report/figures.h"
#include "report/svg_chart.h"
#include "report_test_db.h"

namespace p2cws::report {
namespace {

using testing::kHourMs;
using testing::kJan1Ms;
using testing::TestDir;

ConflictRow Row(const std::string& level, int64_t start_unix_ms = kJan1Ms) {
  ConflictRow r;
  r.rsu_id = "rsu-a";
  r.camera = "main";
  r.max_level = level;
  r.maneuver = "straight";
  r.start_unix_ms = start_unix_ms;
  return r;
}

ConflictRow WithPet(const std::string& level, std::optional<double> pet) {
  ConflictRow r = Row(level);
  r.pet_s = pet;
  return r;
}

// python3's XML parser accepts every file (what a browser needs of an SVG).
bool ParsesAsXml(const std::vector<std::string>& files) {
  std::string cmd =
      "python3 -c \"import sys, xml.dom.minidom\nfor f in sys.argv[1:]: "
      "xml.dom.minidom.parse(f)\"";
  for (const auto& f : files) cmd += " '" + f + "'";
  return std::system(cmd.c_str()) == 0;
}

TEST(ReportFigures, PetHistogramBinsByHand) {
  // Bins of 0.25 s over [0, 5): 20 bins; a value on a bin edge belongs to the bin above.
  std::vector<ConflictRow> rows = {
      WithPet("warning", 0.0),          WithPet("imminent", 0.24), WithPet("warning", 0.25),
      WithPet("advisory", 0.99),        WithPet("imminent", 1.0),  WithPet("warning", 1.49),
      WithPet("advisory", 4.99),        WithPet("warning", 5.0),   WithPet("warning", 7.2),
      WithPet("warning", std::nullopt), WithPet("warning", -0.1)};
  const Histogram h = MakeHistogram(rows, &ConflictRow::pet_s, 0, 5, 0.25);
  ASSERT_EQ(h.bins.size(), 20u);
  EXPECT_EQ(h.BinTotal(0), 2);  // 0.0, 0.24
  EXPECT_EQ(h.bins[0][1], 1);   // warning 0.0
  EXPECT_EQ(h.bins[0][2], 1);   // imminent 0.24
  EXPECT_EQ(h.BinTotal(1), 1);  // 0.25
  EXPECT_EQ(h.BinTotal(2), 0);
  EXPECT_EQ(h.BinTotal(3), 1);  // 0.99
  EXPECT_EQ(h.bins[3][0], 1);
  EXPECT_EQ(h.BinTotal(4), 1);  // 1.0
  EXPECT_EQ(h.bins[4][2], 1);
  EXPECT_EQ(h.BinTotal(5), 1);   // 1.49
  EXPECT_EQ(h.BinTotal(19), 1);  // 4.99
  EXPECT_EQ(h.above, 2);         // 5.0, 7.2
  EXPECT_EQ(h.missing, 1);
  EXPECT_EQ(h.below, 1);
  int total = 0;
  for (size_t i = 0; i < h.bins.size(); ++i) total += h.BinTotal(i);
  EXPECT_EQ(total, 7);
}

TEST(ReportFigures, TtcHistogramReadsMinTtc) {
  std::vector<ConflictRow> rows(3, Row("warning"));
  rows[0].min_ttc_s = 1.6;  // bin 6 of 0.25 s
  rows[1].min_ttc_s = 5.9;  // bin 23, the last of [0, 6)
  rows[2].pet_s = 1.6;      // no TTC
  const Histogram h = MakeHistogram(rows, &ConflictRow::min_ttc_s, 0, 6, 0.25);
  ASSERT_EQ(h.bins.size(), 24u);
  EXPECT_EQ(h.BinTotal(6), 1);
  EXPECT_EQ(h.BinTotal(23), 1);
  EXPECT_EQ(h.missing, 1);
}

TEST(ReportFigures, ConflictsPerHourOfDayByLevel) {
  const std::vector<ConflictRow> rows = {
      Row("advisory", kJan1Ms + 8 * kHourMs + 10 * 60000),       // 08:10
      Row("warning", kJan1Ms + 9 * kHourMs - 1),                 // 08:59:59.999
      Row("imminent", kJan1Ms + 9 * kHourMs),                    // 09:00
      Row("warning", kJan1Ms + 24 * kHourMs + 8 * kHourMs + 1),  // next day, 08:00
      Row("advisory", kJan1Ms - 1),                              // 2025-12-31 23:59
      Row("bogus", kJan1Ms + 8 * kHourMs)};                      // not a level: not counted
  const auto c = CountByHourAndLevel(rows);
  EXPECT_EQ(c[8], (LevelCounts{1, 2, 0}));
  EXPECT_EQ(c[9], (LevelCounts{0, 0, 1}));
  EXPECT_EQ(c[23], (LevelCounts{1, 0, 0}));
  EXPECT_EQ(c[0], (LevelCounts{0, 0, 0}));
  EXPECT_EQ(CountByLevel(rows), (LevelCounts{2, 2, 1}));
}

TEST(ReportFigures, SeverityByCrosswalkAndManeuver) {
  std::vector<ConflictRow> rows = {Row("warning"), Row("imminent"), Row("advisory"),
                                   Row("warning")};
  rows[0].crosswalk_id = "north";
  rows[1].crosswalk_id = "north";
  rows[2].crosswalk_id = "east";
  rows[1].maneuver = "left";
  rows[2].maneuver = "left";
  rows[3].maneuver = "reverse";  // not in the schema's list: its own column
  const CategoryCounts cw = CountByCrosswalk(rows);
  EXPECT_EQ(cw.names, (std::vector<std::string>{"(none)", "east", "north"}));
  EXPECT_EQ(cw.counts[0], (LevelCounts{0, 1, 0}));
  EXPECT_EQ(cw.counts[1], (LevelCounts{1, 0, 0}));
  EXPECT_EQ(cw.counts[2], (LevelCounts{0, 1, 1}));
  const CategoryCounts m = CountByManeuver(rows);
  EXPECT_EQ(m.names, (std::vector<std::string>{"straight", "left", "right", "unknown", "reverse"}));
  EXPECT_EQ(m.counts[0], (LevelCounts{0, 1, 0}));
  EXPECT_EQ(m.counts[1], (LevelCounts{1, 0, 1}));
  EXPECT_EQ(m.counts[2], (LevelCounts{0, 0, 0}));
  EXPECT_EQ(m.counts[4], (LevelCounts{0, 1, 0}));
}

TEST(ReportFigures, VolumesSumTheWholeViewRowsPerBucket) {
  const int64_t b0 = kJan1Ms, b1 = kJan1Ms + 900000;
  const std::vector<CountRow> counts = {{"rsu-a", "main", b0, "", 10, 20, 0},
                                        {"rsu-a", "main", b0, "cw1", 4, 2, 3},
                                        {"rsu-b", "main", b0, "", 1, 2, 0},
                                        {"rsu-a", "side", b1, "", 5, 7, 0},
                                        {"rsu-a", "main", b1, "", 3, 1, 0}};
  const Volumes v = VolumesPer15Min(counts);
  EXPECT_EQ(v.bucket_unix_ms, (std::vector<int64_t>{b0, b1}));
  EXPECT_EQ(v.pedestrians, (std::vector<int64_t>{11, 8}));  // cw1's row not added
  EXPECT_EQ(v.vehicles, (std::vector<int64_t>{22, 8}));
}

TEST(ReportFigures, MedianAndMostSevere) {
  std::vector<ConflictRow> rows = {WithPet("warning", 2.0), WithPet("imminent", 1.5),
                                   WithPet("imminent", 0.5), WithPet("advisory", 0.1),
                                   WithPet("warning", std::nullopt)};
  for (size_t i = 0; i < rows.size(); ++i) rows[i].conflict_id = static_cast<int64_t>(i);
  EXPECT_DOUBLE_EQ(Median(rows, &ConflictRow::pet_s).value_or(-1), (0.5 + 1.5) / 2);  // 4 known
  EXPECT_FALSE(Median(rows, &ConflictRow::min_ttc_s).has_value());
  const auto top = MostSevere(rows, 4);
  ASSERT_EQ(top.size(), 4u);
  EXPECT_EQ(top[0]->conflict_id, 2);  // imminent, PET 0.5
  EXPECT_EQ(top[1]->conflict_id, 1);  // imminent, PET 1.5
  EXPECT_EQ(top[2]->conflict_id, 0);  // warning, PET 2.0
  EXPECT_EQ(top[3]->conflict_id, 4);  // warning, PET unknown
}

TEST(ReportFigures, NiceTicks) {
  EXPECT_EQ(NiceTicks(0, 7), (std::vector<double>{0, 2, 4, 6, 8}));
  EXPECT_EQ(NiceTicks(0, 0), (std::vector<double>{0, 1}));
  EXPECT_EQ(NiceTicks(0, 1, 5, true), (std::vector<double>{0, 1}));
  EXPECT_EQ(NiceTicks(0, 5, 10), (std::vector<double>{0, 0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5}));
}

TEST(ReportFigures, SvgIsWellFormedAndHasTheBars) {
  const std::string dir = TestDir("svg");
  std::vector<ConflictRow> rows = {Row("advisory", kJan1Ms + 8 * kHourMs),
                                   Row("warning", kJan1Ms + 8 * kHourMs)};
  rows[0].crosswalk_id = "<north & \"east\">";  // escaped, or the XML breaks
  rows[0].pet_s = 1.1;
  const std::vector<std::pair<std::string, std::string>> svgs = {
      {"hour.svg", HourOfDaySvg(CountByHourAndLevel(rows))},
      {"pet.svg", HistogramFigureSvg(MakeHistogram(rows, &ConflictRow::pet_s, 0, 5, 0.25), "PET",
                                     "PET (s)", " s", FigureConfig{}.pet_markers)},
      {"cw.svg", CategorySvg(CountByCrosswalk(rows), "by crosswalk", "crosswalk")},
      {"vol.svg", VolumesSvg(VolumesPer15Min({{"r", "c", kJan1Ms, "", 3, 4, 0},
                                              {"r", "c", kJan1Ms + 3 * 900000, "", 5, 1, 0}}))},
      {"empty.svg", HourOfDaySvg(CountByHourAndLevel({}))},
      {"empty_vol.svg", VolumesSvg(Volumes{})}};
  std::vector<std::string> files;
  for (const auto& [name, svg] : svgs) {
    files.push_back(dir + "/" + name);
    std::ofstream(files.back()) << svg;
  }
  EXPECT_TRUE(ParsesAsXml(files));
  const std::string& hour = svgs[0].second;
  EXPECT_NE(hour.find("<title>8: advisory 1</title>"), std::string::npos);
  EXPECT_NE(hour.find("<title>8: warning 1</title>"), std::string::npos);
  EXPECT_EQ(hour.find("<title>9:"), std::string::npos);
  EXPECT_NE(svgs[1].second.find("<title>[1, 1.25): advisory 1</title>"), std::string::npos);
  EXPECT_NE(svgs[1].second.find("pet_serious_s"), std::string::npos);  // the marked threshold
  EXPECT_NE(svgs[2].second.find("&lt;north &amp; &quot;east&quot;&gt;"), std::string::npos);
  // Buckets 0 and 3 with none between: two separate points, not one line through a gap.
  EXPECT_EQ(svgs[3].second.find("<polyline"), std::string::npos);
  EXPECT_NE(svgs[3].second.find("<circle"), std::string::npos);
}

}  // namespace
}  // namespace p2cws::report
