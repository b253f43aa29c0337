// Issue 21's two-camera test on real video, at the association level: vtest.avi cut into two
// overlapping cameras (x 0-479 "north" and x 288-767 "east", sites/vtest-2cam.yaml from
// tools/make_vtest_2cam.py), each through its own pipeline on its camera's view (detection and
// tracking; pose, intention and warnings off), the two cameras' pedestrians associated on the
// ground plane by fuse::Associator, and the fused pedestrians compared with the single full view
// (sites/vtest.yaml) at every step:
//   * split persons: two fused pedestrians within 0.5 m of each other, made of different
//     cameras, where the full view has one pedestrian within 0.5 m of them (the issue: none);
//   * the number of pedestrians per step in the overlap, fused against full view;
//   * the number of distinct ids, fused against full view (ids surviving the walk through the
//     overlap keep this close).
// The fused runner (`run --input ID=URI`) is not built yet; this checks the association it will
// use on what the per-camera pipelines really produce.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <opencv2/videoio.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/test_paths.h"
#include "core/geometry2d.h"
#include "core/paths.h"
#include "fuse/associator.h"
#include "pipeline/pipeline.h"
#include "pipeline/pipeline_config.h"
#include "site/site.h"

namespace p2cws::fuse {
namespace {

struct CropCamera {
  std::string id;
  int x0 = 0;  // the crop's left edge in the full frame (tools/make_vtest_2cam.py)
  const site::Camera* camera = nullptr;
  std::unique_ptr<pipeline::Pipeline> pipeline;
};

// Pedestrians of a result worth comparing: confirmed, with a ground position.
std::vector<const core::PedestrianResult*> Confirmed(const core::FrameResult& r) {
  std::vector<const core::PedestrianResult*> out;
  for (const auto& p : r.pedestrians)
    if (p.ground_m && !p.tentative) out.push_back(&p);
  return out;
}

TEST(TwoCrops, FusedPedestriansMatchTheFullView) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const std::string src = P2CWS_SOURCE_DIR;
  const site::Site two = site::LoadSite(src + "/sites/vtest-2cam.yaml");
  pipeline::PipelineConfig base = pipeline::LoadRunConfig(src + "/sites/vtest.yaml", "");
  base.source_fps = 10;
  base.schedule.pose = false;
  base.intent.enabled = false;
  base.warn.enabled = false;
  auto full = pipeline::Pipeline::Create(base);
  std::vector<CropCamera> cams(2);
  cams[0].id = "north";
  cams[1].id = "east";
  cams[1].x0 = 288;
  for (auto& c : cams) {
    c.camera = two.FindCamera(c.id);
    ASSERT_NE(c.camera, nullptr) << c.id;
    pipeline::PipelineConfig pc = base;
    pc.site = c.camera->view;
    c.pipeline = pipeline::Pipeline::Create(pc);
  }
  const core::Polygon2d& north_fp = cams[0].camera->footprint_m;
  const core::Polygon2d& east_fp = cams[1].camera->footprint_m;
  auto in_overlap = [&](const cv::Point2d& p) {
    return core::PointInPolygon(north_fp, p) && core::PointInPolygon(east_fp, p);
  };

  Associator assoc;
  cv::VideoCapture cap(core::DemoVideo());
  cv::Mat img;
  int steps = 0, split = 0, same_camera_close = 0, full_close = 0, fused_two_cameras = 0;
  double count_diff = 0, full_count = 0;
  std::set<int64_t> fused_ids, full_ids;
  constexpr int kFrames = 300;  // 30 s: the demo's crossings and the walk through the overlap
  for (int i = 0; i < kFrames && cap.read(img); ++i) {
    const int64_t t_us = static_cast<int64_t>(i) * 100000;
    const core::FrameResult rf = full->Process({img.clone(), i, t_us});
    std::vector<Observation> obs;
    for (auto& c : cams) {
      const cv::Mat crop = img(cv::Rect(c.x0, 0, 480, 576)).clone();
      const core::FrameResult r = c.pipeline->Process({crop, i, t_us});
      for (const core::PedestrianResult* p : Confirmed(r)) {
        Observation o;
        o.camera = c.id;
        o.track_id = p->track_id;
        o.ground_m = *p->ground_m;
        o.velocity_mps = p->velocity_mps;
        o.has_velocity = true;
        const cv::Point2d foot(p->box.x + p->box.w / 2, p->box.y + p->box.h);
        o.sigma_m = std::max(0.15, GroundSigmaM(*c.camera->view->ground, foot, 3.0));
        o.box = p->box;
        obs.push_back(o);
      }
    }
    const std::vector<FusedObject> fused = assoc.Update(static_cast<double>(t_us) * 1e-6, obs);
    const std::vector<const core::PedestrianResult*> fv = Confirmed(rf);
    ++steps;
    for (const auto* p : fv) full_ids.insert(p->track_id);
    for (const auto& f : fused) {
      fused_ids.insert(f.id);
      std::set<std::string> by;
      for (const auto& m : f.members) by.insert(m.camera);
      if (by.size() == 2) ++fused_two_cameras;
    }
    // Split persons: two fused objects within 0.5 m, made of different cameras (no camera in
    // both: association could have joined them), where the full view has exactly one
    // pedestrian within 0.5 m of their midpoint. Two close objects that share a camera are that
    // camera seeing two tracks there (its crop cut a person, or the full view's detector merged
    // two people): counted apart, not an association failure.
    for (size_t a = 0; a < fused.size(); ++a) {
      for (size_t b = a + 1; b < fused.size(); ++b) {
        if (core::Hypot(fused[a].ground_m.x - fused[b].ground_m.x,
                        fused[a].ground_m.y - fused[b].ground_m.y) > 0.5)
          continue;
        bool share = false;
        for (const auto& ma : fused[a].members)
          for (const auto& mb : fused[b].members) share = share || ma.camera == mb.camera;
        const cv::Point2d mid = 0.5 * (fused[a].ground_m + fused[b].ground_m);
        int near = 0;
        for (const auto* p : fv)
          if (core::Hypot(p->ground_m->x - mid.x, p->ground_m->y - mid.y) <= 0.5) ++near;
        if (near != 1) continue;
        if (share) {
          ++same_camera_close;
        } else {
          ++split;
          if (std::getenv("P2CWS_DEBUG_SPLIT"))
            std::printf("step %d: fused %lld ~ %lld, %.2f m apart\n", i,
                        static_cast<long long>(fused[a].id), static_cast<long long>(fused[b].id),
                        core::Hypot(fused[a].ground_m.x - fused[b].ground_m.x,
                                    fused[a].ground_m.y - fused[b].ground_m.y));
        }
      }
    }
    for (size_t a = 0; a < fv.size(); ++a)
      for (size_t b = a + 1; b < fv.size(); ++b)
        if (core::Hypot(fv[a]->ground_m->x - fv[b]->ground_m->x,
                        fv[a]->ground_m->y - fv[b]->ground_m->y) <= 0.5)
          ++full_close;
    int nf = 0, nu = 0;
    for (const auto* p : fv) nf += in_overlap(*p->ground_m) ? 1 : 0;
    for (const auto& f : fused) nu += in_overlap(f.ground_m) ? 1 : 0;
    count_diff += std::abs(nu - nf);
    full_count += nf;
  }
  ASSERT_EQ(steps, kFrames);
  const double mean_full = full_count / steps, mean_abs_diff = count_diff / steps;
  std::printf(
      "two crops, %d steps: split persons %d, one camera's two tracks at one full-view person %d "
      "(full view: %d pairs within 0.5 m); pedestrians in the overlap per step: full view %.2f, "
      "|fused - full| %.2f on average; fused object-steps seen by both cameras %d; distinct ids "
      "fused %zu, full view %zu\n",
      steps, split, same_camera_close, full_close, mean_full, mean_abs_diff, fused_two_cameras,
      fused_ids.size(), full_ids.size());
  EXPECT_GT(fused_two_cameras, 0);  // the overlap is used: some persons are seen by both
  EXPECT_EQ(split, 0);              // the criterion
  // "Close to the full view's": within one pedestrian on average in the overlap, and the ids
  // within 50 % (each crop loses people at its cut edge, where half a person is seen).
  EXPECT_LE(mean_abs_diff, 1.0) << "mean full " << mean_full;
  EXPECT_LE(static_cast<double>(fused_ids.size()), 1.5 * static_cast<double>(full_ids.size()));
  EXPECT_GE(static_cast<double>(fused_ids.size()), 0.5 * static_cast<double>(full_ids.size()));
}

}  // namespace
}  // namespace p2cws::fuse
