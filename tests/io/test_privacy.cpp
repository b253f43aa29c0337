// BlurFaces (io/privacy.h): a face that OpenCV's Haar face detector finds before is not found
// after, and the region's detail (variance of the Laplacian) falls below 5 % of what it was;
// the regions are where the contract says (face landmarks, else the top seventh of the box);
// nothing else changes; `off` changes nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <string>
#include <vector>

#include "core/paths.h"
#include "io/privacy.h"

namespace p2cws::io {
namespace {
namespace fs = std::filesystem;

// Debian: opencv-data installs the cascades; opencv-doc (the demo video's package) ships the
// same file gzipped.
std::string FaceCascade() {
  std::string plain = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
  if (fs::exists(plain)) return plain;
  const std::string gz =
      "/usr/share/doc/opencv-doc/opencv4/html/haarcascade_frontalface_default.xml.gz";
  if (!fs::exists(gz)) return "";
  std::string out = ::testing::TempDir() + "/haarcascade_frontalface_default.xml";
  if (std::system(("gzip -dc '" + gz + "' > '" + out + "'").c_str()) != 0) return "";
  return out;
}

// A football photograph (opencv-doc): the detector finds the player's face, 85 x 85 px.
const char* kFaceImage = "/usr/share/doc/opencv-doc/examples/data/messi5.jpg";

std::vector<cv::Rect> Faces(cv::CascadeClassifier& c, const cv::Mat& bgr) {
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::equalizeHist(gray, gray);
  std::vector<cv::Rect> faces;
  c.detectMultiScale(gray, faces, 1.1, 4, 0, cv::Size(24, 24));
  return faces;
}

double Iou(const cv::Rect& a, const cv::Rect& b) {
  const double i = (a & b).area();
  return i / (a.area() + b.area() - i);
}

double LaplacianVariance(const cv::Mat& bgr) {
  cv::Mat gray, lap;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::Laplacian(gray, lap, CV_64F);
  cv::Scalar mean, sd;
  cv::meanStdDev(lap, mean, sd);
  return sd[0] * sd[0];
}

// A pose whose face landmarks sit on `face` (nose in the middle, eyes a third down, ears at the
// sides, mouth three quarters down) and whose person box is the standing body below it.
core::Pose3D PoseOnFace(const cv::Rect& face) {
  core::Pose3D p;
  p.track_id = 1;
  const float x = face.x, y = face.y, w = face.width, h = face.height;
  auto put = [&](int i, float fx, float fy) {
    p.image[i].u_px = x + fx * w;
    p.image[i].v_px = y + fy * h;
    p.image[i].visibility = 0.9f;
  };
  put(core::kNose, 0.5f, 0.55f);
  put(core::kLeftEyeInner, 0.42f, 0.38f);
  put(core::kLeftEye, 0.35f, 0.38f);
  put(core::kLeftEyeOuter, 0.28f, 0.38f);
  put(core::kRightEyeInner, 0.58f, 0.38f);
  put(core::kRightEye, 0.65f, 0.38f);
  put(core::kRightEyeOuter, 0.72f, 0.38f);
  put(core::kLeftEar, 0.12f, 0.45f);
  put(core::kRightEar, 0.88f, 0.45f);
  put(core::kMouthLeft, 0.38f, 0.75f);
  put(core::kMouthRight, 0.62f, 0.75f);
  p.person_box = {x - w, y - 0.1 * h, 3.0 * w, 7.0 * h};
  return p;
}

TEST(Privacy, DetectedFaceIsNotFoundAfterBlurAndLosesItsDetail) {
  const std::string cascade_path = FaceCascade();
  if (cascade_path.empty() || !fs::exists(kFaceImage))
    GTEST_SKIP() << "needs opencv-doc (messi5.jpg, the Haar face cascade) or opencv-data";
  cv::CascadeClassifier cascade(cascade_path);
  ASSERT_FALSE(cascade.empty()) << cascade_path;
  cv::Mat img = cv::imread(kFaceImage);
  ASSERT_FALSE(img.empty());
  const std::vector<cv::Rect> before = Faces(cascade, img);
  ASSERT_FALSE(before.empty()) << "the detector finds no face in " << kFaceImage;
  const cv::Rect face =
      *std::max_element(before.begin(), before.end(),
                        [](const auto& a, const auto& b) { return a.area() < b.area(); });

  core::FrameResult r;
  r.poses.push_back(PoseOnFace(face));
  const double detail_before = LaplacianVariance(img(face));
  cv::Mat blurred = img.clone();
  BlurFaces(blurred, r, PrivacyConfig());

  for (const cv::Rect& f : Faces(cascade, blurred))
    EXPECT_LT(Iou(f, face), 0.3) << "a face is still found at " << f << " (was " << face << ")";
  const double detail_after = LaplacianVariance(blurred(face));
  EXPECT_LT(detail_after, 0.05 * detail_before)
      << "Laplacian variance " << detail_before << " -> " << detail_after;
  // Away from the face region the image is untouched.
  const std::vector<cv::Rect> regions = FaceRegions(r, PrivacyConfig(), img.size());
  ASSERT_EQ(regions.size(), 1u);
  EXPECT_TRUE((regions[0] & face) == face) << "the region " << regions[0] << " covers the face";
  cv::Mat outside = cv::Mat::ones(img.size(), CV_8U);
  outside(regions[0]).setTo(0);
  cv::Mat diff;
  cv::absdiff(img, blurred, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(diff & outside), 0);

  // Off: the same pixels.
  cv::Mat same = img.clone();
  PrivacyConfig off;
  off.faces = FacePrivacy::kOff;
  BlurFaces(same, r, off);
  EXPECT_EQ(cv::norm(same, img, cv::NORM_INF), 0.0);
}

TEST(Privacy, WithoutAPoseTheTopSeventhOfEveryPersonBoxIsBlurred) {
  core::FrameResult r;
  core::Track ped;  // no pose this frame
  ped.id = 4;
  ped.cls = core::ObjectClass::kPerson;
  ped.state = core::TrackState::kConfirmed;
  ped.box = {100, 50, 40, 140};
  r.tracks.push_back(ped);
  core::Track car = ped;  // vehicles have no face
  car.id = 5;
  car.cls = core::ObjectClass::kCar;
  car.box = {200, 100, 80, 60};
  r.tracks.push_back(car);
  core::Detection same;  // the track's own detection: not twice
  same.box = {101, 51, 40, 139};
  r.detections.push_back(same);
  core::Detection other;  // a person the tracker has not taken up yet
  other.box = {10, 20, 30, 70};
  r.detections.push_back(other);
  const std::vector<cv::Rect> regions = FaceRegions(r, PrivacyConfig(), {320, 240});
  // Box (100, 50, 40 x 140): y from 50 - 0.04 * 140 = 44.4 to 50 + 140 / 7 = 70, full width.
  // Detection (10, 20, 30 x 70): 20 - 2.8 = 17.2 to 30.
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_EQ(regions[0], cv::Rect(100, 44, 40, 26));
  EXPECT_EQ(regions[1], cv::Rect(10, 17, 30, 13));

  // The pixels inside change (a checkerboard becomes a smooth patch), the others do not.
  cv::Mat img(240, 320, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<cv::Vec3b>(y, x) =
          ((x / 2 + y / 2) % 2) ? cv::Vec3b(255, 255, 255) : cv::Vec3b(0, 0, 0);
  cv::Mat out = img.clone();
  BlurFaces(out, r, PrivacyConfig());
  EXPECT_LT(LaplacianVariance(out(regions[0])), 0.05 * LaplacianVariance(img(regions[0])));
  EXPECT_EQ(
      cv::norm(out(cv::Rect(100, 80, 40, 100)), img(cv::Rect(100, 80, 40, 100)), cv::NORM_INF),
      0.0);
}

}  // namespace
}  // namespace p2cws::io
