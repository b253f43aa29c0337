// Loaders: the list CSV (video#frame references, bad rows kept as misses) and the TUD layout
// (hand-written .al + Hara CSV: several people per image, in order; malformed XML).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "core/error.h"
#include "core/paths.h"
#include "eval/orientation_dataset.h"

namespace p2cws::eval {
namespace {

std::string WriteFile(const std::string& name, const std::string& text) {
  std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string Dir(const std::string& path) { return path.substr(0, path.find_last_of('/')); }

TEST(ImageRef, VideoFramesAndPaths) {
  const ImageRef a = ParseImageRef("vtest.avi#120", "/nonexistent/lists");
  EXPECT_EQ(a.frame, 120);
  EXPECT_EQ(a.path, core::DemoVideo());  // the bundled video by name
  const ImageRef b = ParseImageRef("clips/cam1.mp4#0", "/data");
  EXPECT_EQ(b.path, "/data/clips/cam1.mp4");
  EXPECT_EQ(b.frame, 0);
  const ImageRef c = ParseImageRef("/abs/img.png", "/data");
  EXPECT_EQ(c.path, "/abs/img.png");
  EXPECT_EQ(c.frame, -1);
  EXPECT_THROW(ParseImageRef("vtest.avi#12x", ""), core::Error);
  EXPECT_THROW(ParseImageRef("vtest.avi#", ""), core::Error);
  EXPECT_THROW(LoadImageRef({"/nonexistent/x.png", -1}), core::Error);
}

TEST(OrientationList, ParsesRowsAndKeepsBadOnesAsMisses) {
  const std::string csv = WriteFile("orient_list.csv",
                                    "# a comment\n"
                                    "image,x,y,w,h,orientation_deg,camera\n"
                                    "vtest.avi#5,10,20,30,80,270,\n"
                                    "frames/a.png,1.5,2,3,4,-90,cam2\n"
                                    "\n"
                                    "vtest.avi#6,10,20,0,80,90,\n"
                                    "vtest.avi#7,10,20,30\n"
                                    "vtest.avi#8,ten,20,30,80,0,\n");
  const auto s = LoadOrientationList(csv);
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[0].frame, 5);
  EXPECT_EQ(s[0].camera, "vtest.avi");
  EXPECT_FLOAT_EQ(s[0].box.h, 80);
  EXPECT_DOUBLE_EQ(s[0].truth_deg, 270);
  EXPECT_TRUE(s[0].problem.empty()) << s[0].problem;
  EXPECT_EQ(s[1].image_path, Dir(csv) + "/frames/a.png");
  EXPECT_EQ(s[1].camera, "cam2");
  EXPECT_DOUBLE_EQ(s[1].truth_deg, 270);  // -90 wrapped
  EXPECT_NE(s[2].problem.find("positive"), std::string::npos) << s[2].problem;
  EXPECT_NE(s[3].problem.find("columns"), std::string::npos) << s[3].problem;
  EXPECT_NE(s[4].problem.find("'ten'"), std::string::npos) << s[4].problem;
  EXPECT_NE(s[4].where.find(":8"), std::string::npos) << s[4].where;  // file line numbers
  EXPECT_EQ(SampleKey(s[0]), "vtest.avi#5|10,20,30,80");
}

TEST(OrientationList, WrongHeaderOrMissingFileThrows) {
  const std::string csv = WriteFile("orient_badheader.csv", "img,x,y,w,h,deg\n");
  try {
    LoadOrientationList(csv);
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find(":1: header"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadOrientationList("/nonexistent/list.csv"), core::Error);
}

// Two test images: 00001 with three people, 00002 with one; the Hara CSV lists them in the same
// order. The third person of 00001 lacks x2 (a miss that stays in the list).
const char* kAl = R"(<?xml version="1.0" encoding="ISO-8859-1"?>
<annotationlist>
<!-- hand-written, in the layout of viewpoints_test.al -->
<annotation>
  <image><name>test/00001.png</name></image>
  <annorect><x1>10</x1><y1>20</y1><x2>60</x2><y2>170</y2>
    <silhouette><id>1</id></silhouette></annorect>
  <annorect><x1>200</x1><y1>25</y1><x2>150</x2><y2>180</y2>
    <silhouette><id>3</id></silhouette></annorect>
  <annorect><x1>300</x1><y1>30</y1><y2>190</y2><silhouette><id>7</id></silhouette></annorect>
</annotation>
<annotation>
  <image><name>./test/00002.png</name></image>
  <annorect score="0.5"><x1>5</x1><y1>6</y1><x2>45</x2><y2>126</y2>
    <silhouette><id>5</id></silhouette></annorect>
</annotation>
</annotationlist>
)";
const char* kHara =
    "name,angle\n"
    "test_00001,10.5\n"
    "test_00001,93\n"
    "test_00001,268\n"
    "test_00002,181\n"
    "val_00001,45\n";

TEST(TudLoader, SeveralPeoplePerImageInOrder) {
  const std::string al = WriteFile("viewpoints_test.al", kAl);
  const std::string csv = WriteFile("finalMeanAnnotationTUD.csv", kHara);
  TudLoadReport rep;
  const auto s = LoadTud(al, csv, {}, &rep);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(rep.images, 2);
  EXPECT_EQ(rep.people, 4);
  EXPECT_DOUBLE_EQ(s[0].truth_deg, 10.5);
  EXPECT_DOUBLE_EQ(s[1].truth_deg, 93);
  EXPECT_DOUBLE_EQ(s[2].truth_deg, 268);
  EXPECT_DOUBLE_EQ(s[3].truth_deg, 181);
  EXPECT_EQ(s[0].image_path, Dir(al) + "/test/00001.png");
  EXPECT_FLOAT_EQ(s[1].box.x, 150);  // x1 > x2 normalised
  EXPECT_FLOAT_EQ(s[1].box.w, 50);
  EXPECT_FLOAT_EQ(s[3].box.h, 120);
  EXPECT_EQ(s[1].tud_viewpoint, 3);
  EXPECT_TRUE(s[0].problem.empty());
  EXPECT_NE(s[2].problem.find("x2"), std::string::npos) << s[2].problem;  // kept, as a miss
  // Bins (id - 1) * 45: 10.5 ~ bin 1 (0), 93 ~ bin 3 (90), 268 ~ bin 7 (270), 181 ~ bin 5.
  EXPECT_EQ(rep.bin_checked, 4);
  EXPECT_EQ(rep.bin_agree, 4);
  EXPECT_EQ(rep.without_hara, 0);

  TudConvention mirrored;
  mirrored.sign = -1;
  mirrored.offset_deg = 180;
  EXPECT_DOUBLE_EQ(LoadTud(al, csv, mirrored)[1].truth_deg, 87);  // 180 - 93
  TudConvention bins;
  bins.bins_only = true;
  EXPECT_DOUBLE_EQ(LoadTud(al, "/nonexistent.csv", bins)[1].truth_deg, 90);
}

TEST(TudLoader, TooFewHaraAnglesMakeMisses) {
  const std::string al = WriteFile("viewpoints_short.al", kAl);
  const std::string csv = WriteFile("hara_short.csv", "name,angle\ntest_00001,10\n");
  TudLoadReport rep;
  const auto s = LoadTud(al, csv, {}, &rep);
  ASSERT_EQ(s.size(), 4u);  // nobody dropped
  EXPECT_EQ(rep.without_hara, 3);
  EXPECT_NE(s[1].problem.find("no Hara angle for person 2"), std::string::npos) << s[1].problem;
  EXPECT_TRUE(std::isnan(s[3].truth_deg));
}

TEST(TudLoader, MalformedXmlNamesTheLine) {
  const std::string al = WriteFile("viewpoints_bad.al",
                                   "<annotationlist>\n<annotation>\n<image><name>a.png</name>"
                                   "</image>\n<annorect><x1>1</x1></annotation>\n");
  const std::string csv = WriteFile("hara_bad.csv", kHara);
  try {
    LoadTud(al, csv, {});
    FAIL() << "malformed XML accepted";
  } catch (const core::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("viewpoints_bad.al:4"), std::string::npos) << m;
    EXPECT_NE(m.find("malformed XML"), std::string::npos) << m;
  }
  EXPECT_THROW(LoadTud(al, "/nonexistent/hara.csv", {}), core::Error);
  const std::string wrong_root = WriteFile("viewpoints_root.al", "<list></list>");
  EXPECT_THROW(LoadTud(wrong_root, csv, {}), core::Error);
}

}  // namespace
}  // namespace p2cws::eval
