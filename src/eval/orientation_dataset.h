// Labelled orientation data sets: the project's list CSV and the TUD Multiview Pedestrians layout
// with Hara et al.'s continuous re-annotation. Ground truth comes out in the paper's angle
// convention (orientation/orientation.h).
//
// List CSV (header required, '#' lines and blank lines ignored; an optional 7th column names
// the camera for per-camera calibration):
//   image,x,y,w,h,orientation_deg[,camera]
//   vtest.avi#120,331,248,38,95,270
// `image` is a path relative to the CSV's folder (or absolute), or `<video>#<frame>` (0-based
// frame index). A `<video>` whose file name is that of core::DemoVideo() (vtest.avi) and that
// does not exist beside the CSV resolves to core::DemoVideo(). The default camera of a video
// frame is the video's file name, otherwise "default".
//
// TUD (Andriluka et al., CVPR 2010; Hara et al. 2017): `viewpoints_test.al` is XML,
// annotationlist > annotation > image/name + annorect{x1,y1,x2,y2,silhouette/id}, one annorect
// per person; `finalMeanAnnotationTUD.csv` has a header row then `<folder>_<stem>,<degrees>`
// per person, in the order of that image's annorects; the image is `<folder>/<stem>.png`
// ("val" names the `validate` folder). Hara's degrees become paper degrees by
// `paper = sign * hara + offset_deg` (TudConvention; default identity — docs/ORIENTATION.md
// explains why and how to check it on the validation split).
//
// Errors: an unreadable file, a missing header or malformed XML throws core::Error naming the file
// and line. A single bad person (unparsable row, box missing, no Hara angle for it) does not
// throw: the sample carries a `problem` and is scored as a miss, so it stays in the denominator.
#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/types.h"

namespace p2cws::eval {

struct OrientationSample {
  std::string image;       // as written in the source (for messages and keys)
  std::string image_path;  // resolved file: an image, or the video of a frame reference
  int frame = -1;          // >= 0: 0-based frame of the video `image_path`
  core::BoxTlwhPx box;     // the person, frame pixels
  double truth_deg = 0;    // ground truth, paper convention; NaN when unknown (a miss)
  std::string camera = "default";
  std::string where;      // "file:line" of the annotation
  std::string problem;    // non-empty: unusable, scored as a miss; says why
  int tud_viewpoint = 0;  // TUD 8-bin silhouette id (1..8), 0 when absent
};

// A reference to one image: a file or a frame of a video.
struct ImageRef {
  std::string path;
  int frame = -1;  // >= 0: video frame
};

// Parses `path` or `<video>#<frame>`, relative paths taken from `base_dir` (may be empty).
// Throws core::Error on a malformed frame number.
ImageRef ParseImageRef(const std::string& text, const std::string& base_dir);

// Reads the image or the video frame (8-bit BGR). Throws core::Error naming the file when it
// cannot be read or the frame is past the end.
cv::Mat LoadImageRef(const ImageRef& ref);

// Serves the images of a sample list: each video is decoded once, sequentially, keeping only
// the frames the samples need; image files are read on demand (the last one is cached, since
// consecutive samples usually share it). Get() returns an empty Mat and sets `error` when the
// image cannot be read.
class SampleImages {
 public:
  explicit SampleImages(const std::vector<OrientationSample>& samples);
  cv::Mat Get(const OrientationSample& sample, std::string* error);

 private:
  struct VideoFrames {
    bool loaded = false;
    std::string error;
    std::map<int, cv::Mat> frames;
  };
  std::map<std::string, std::vector<int>> wanted_;  // video -> frames needed
  std::map<std::string, VideoFrames> videos_;
  std::string last_path_;
  cv::Mat last_image_;
  std::string last_error_;
};

std::vector<OrientationSample> LoadOrientationList(const std::string& csv_path);

struct TudConvention {
  int sign = 1;  // paper = sign * hara + offset_deg
  double offset_deg = 0;
  bool bins_only = false;  // ignore Hara's CSV; use the 8-bin id: hara = (id - 1) * 45
};

// Nominal Hara angle of TUD's 8-bin silhouette id 1..8 ((id - 1) * 45, the binning PedRecNet's
// TUD evaluation uses); NaN for ids outside 1..8.
double TudBinCentreHaraDeg(int viewpoint_id);

// What the TUD loader checked, for the log.
struct TudLoadReport {
  int images = 0, people = 0;
  int without_hara = 0;  // annorects with no Hara angle left for their image (misses)
  int unused_hara = 0;   // Hara angles of .al images beyond their annorect count
  int bin_checked = 0;   // people with both a Hara angle and a silhouette id
  int bin_agree = 0;     // ... whose Hara angle lies within 22.5 deg of the bin centre
  std::vector<std::string> warnings;
};

// `al_path` is e.g. DIR/viewpoints_test.al; `hara_csv` DIR/finalMeanAnnotationTUD.csv (ignored
// with bins_only). Images resolve against the .al file's folder. `report` may be null.
std::vector<OrientationSample> LoadTud(const std::string& al_path, const std::string& hara_csv,
                                       const TudConvention& convention,
                                       TudLoadReport* report = nullptr);

// A stable identity of a labelled person (image reference + box rounded to pixels), used to
// refuse scoring on the people a calibration was fitted on.
std::string SampleKey(const OrientationSample& s);

}  // namespace p2cws::eval
