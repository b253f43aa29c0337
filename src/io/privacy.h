// BlurFaces — privacy by default for every image P2CWS lets out of the unit (the annotated
// video, the conflict clips, the dashboard's live view, the camera frame of the conflict
// record): each person's face is made unrecognisable before anything is drawn on the frame.
//
// Where a face is:
//   * a person with a pose this frame (FrameResult::poses): the box around BlazePose's face
//     landmarks 0-10 (nose, eyes, ears, mouth), grown by `landmark_margin` and to at least
//     `min_head_fraction` of the person box's height (landmarks of a distant person span a few
//     pixels; a head is about 1/7 of a standing adult);
//   * every other person (and cyclist) box of the frame — a confirmed, tentative or lost track,
//     or a detection that no pose and no track covers —: the top `head_fraction` of the box,
//     full width, `head_margin` of the height above it too (the box's top edge often cuts the
//     hair).
// How: the region is shrunk to at most `cells` x `cells` cell averages (pixelation, INTER_AREA)
// and stretched back bilinearly, then a Gaussian of `smooth_sigma_frac` of the region size
// smooths the cell seams. What is left is a few colour gradients: no detail to recognise or to
// sharpen back (tests/io/test_privacy.cpp: a Haar face detector finds the face before and not
// after; the Laplacian variance of the region drops below 5 %).
//
// Threads: a pure function of its inputs; call it on the thread that owns `bgr`.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/types.h"

namespace p2cws::io {

enum class FacePrivacy { kOff, kBlur };
const char* FacePrivacyName(FacePrivacy f);  // "off", "blur"

// `privacy: {faces: blur | off}` (docs/SITE.md, docs/SERVICE.md). Blur is the default
// everywhere, `p2cws run` included.
struct PrivacyConfig {
  FacePrivacy faces = FacePrivacy::kBlur;
  float landmark_margin = 0.6f;     // grow the face landmarks' box by this of its size each side
  float min_head_fraction = 0.16f;  // the face region's side: at least this of the box height
  float head_fraction = 1.0f / 7;   // without a pose: the top of the box this high (head)
  float head_margin = 0.04f;        // ... and this of the box height above the box
  int cells = 5;                    // the region is pixelated into at most cells x cells
  float smooth_sigma_frac = 0.15f;  // Gaussian sigma after pixelation, of the region's side
  int min_region_px = 6;            // regions are at least this wide and high
};

// The image regions (pixels, clipped to `image_size`) BlurFaces blurs for `r`.
std::vector<cv::Rect> FaceRegions(const core::FrameResult& r, const PrivacyConfig& config,
                                  cv::Size image_size);

// Blurs every face region of `r` in `bgr` (in place; nothing when faces is off).
void BlurFaces(cv::Mat& bgr, const core::FrameResult& r, const PrivacyConfig& config);

}  // namespace p2cws::io
