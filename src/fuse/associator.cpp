#include "fuse/associator.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <set>

#include "core/geometry2d.h"

namespace p2cws::fuse {

bool SameGroup(core::ObjectClass a, core::ObjectClass b) {
  return (a == core::ObjectClass::kPerson) == (b == core::ObjectClass::kPerson);
}

double GroundSigmaM(const site::GroundPlane& g, const cv::Point2d& px, double sigma_px) {
  // Central differences of the homography: columns d(m)/du and d(m)/dv.
  const double h = 0.5;
  const cv::Point2d du = (g.ToM(px + cv::Point2d(h, 0)) - g.ToM(px - cv::Point2d(h, 0))) / (2 * h);
  const cv::Point2d dv = (g.ToM(px + cv::Point2d(0, h)) - g.ToM(px - cv::Point2d(0, h))) / (2 * h);
  // Largest singular value of [du dv]: sqrt of the largest eigenvalue of J^T J.
  const double a = du.dot(du), b = du.dot(dv), c = dv.dot(dv);
  const double mean = 0.5 * (a + c);
  const double dev = core::Hypot(0.5 * (a - c), b);
  return sigma_px * std::sqrt(mean + dev);
}

Associator::Associator(AssociatorConfig config) : config_(config) {}

bool Associator::Gated(const Observation& o, const cv::Point2d& pos_m, double sigma_m,
                       const cv::Point2d& vel_mps, bool has_vel, double* cost) const {
  const double d = core::Norm(o.ground_m - pos_m);
  if (d > config_.max_gate_m) return false;
  const double s = std::sqrt(o.sigma_m * o.sigma_m + sigma_m * sigma_m);
  const double nd = s > 0 ? d / s : (d > 0 ? INFINITY : 0.0);
  if (nd > config_.gate_sigma) return false;
  if (o.has_velocity && has_vel && core::Norm(o.velocity_mps - vel_mps) > config_.velocity_gate_mps)
    return false;
  *cost = nd;
  return true;
}

namespace {

// Inverse-variance mean of a set of observations.
struct Combined {
  cv::Point2d ground_m, velocity_mps;
  bool has_velocity = false;
  double sigma_m = 0;
  core::ObjectClass cls = core::ObjectClass::kPerson;
};

Combined Combine(const std::vector<const Observation*>& obs) {
  Combined c;
  double wsum = 0, vsum = 0, best_sigma = INFINITY;
  for (const Observation* o : obs) {
    const double w = 1.0 / std::max(1e-6, o->sigma_m * o->sigma_m);
    c.ground_m += w * o->ground_m;
    wsum += w;
    if (o->has_velocity) {
      c.velocity_mps += w * o->velocity_mps;
      vsum += w;
    }
    if (o->sigma_m < best_sigma) {
      best_sigma = o->sigma_m;
      c.cls = o->cls;
    }
  }
  c.ground_m *= 1.0 / wsum;
  c.has_velocity = vsum > 0;
  if (c.has_velocity) c.velocity_mps *= 1.0 / vsum;
  c.sigma_m = 1.0 / std::sqrt(wsum);
  return c;
}

}  // namespace

std::vector<FusedObject> Associator::Update(double t_s, const std::vector<Observation>& in) {
  // 0. Forget what nobody has seen for stale_s: a person there now is somebody new.
  for (auto it = objects_.begin(); it != objects_.end();)
    it = t_s - it->second.last_seen_s > config_.stale_s ? objects_.erase(it) : std::next(it);
  for (auto it = tracks_.begin(); it != tracks_.end();)
    it = t_s - it->second.last_seen_s > config_.stale_s ? tracks_.erase(it) : std::next(it);
  // 1. Tracks already linked keep their object unless they disagree with its other members for
  //    split_after_steps steps (two people who walked together and parted, or a wrong join).
  std::map<int64_t, std::vector<size_t>> members;  // fused id -> indices into `in`
  std::vector<size_t> unlinked;
  for (size_t i = 0; i < in.size(); ++i) {
    const Observation& o = in[i];
    auto it = tracks_.find({o.camera, o.track_id});
    if (it == tracks_.end() || !objects_.count(it->second.fused_id) ||
        !SameGroup(objects_[it->second.fused_id].cls, o.cls)) {
      unlinked.push_back(i);
      continue;
    }
    members[it->second.fused_id].push_back(i);
  }
  std::map<size_t, int64_t> split_from;  // a track that just left an object does not rejoin it
  for (auto& [id, idx] : members) {
    if (idx.size() < 2) continue;
    const Object& ob = objects_[id];
    size_t leave = idx.size();
    double leave_d = -1;
    for (size_t k = 0; k < idx.size(); ++k) {
      const size_t i = idx[k];
      // Agreement with the rest of the object (leave-one-out combination).
      std::vector<const Observation*> rest;
      for (size_t j : idx)
        if (j != i) rest.push_back(&in[j]);
      const Combined r = Combine(rest);
      double cost = 0;
      Track& tr = tracks_[{in[i].camera, in[i].track_id}];
      if (Gated(in[i], r.ground_m, r.sigma_m, r.velocity_mps, r.has_velocity, &cost)) {
        tr.disagree_steps = 0;
      } else if (++tr.disagree_steps >= config_.split_after_steps) {
        // Of the members that disagreed long enough, the one farthest from where the object
        // was leaves (one per step, so the object keeps at least one member).
        const double d = core::Norm(in[i].ground_m - ob.ground_m) / std::max(1e-6, in[i].sigma_m);
        if (d > leave_d) {
          leave_d = d;
          leave = k;
        }
      }
    }
    if (leave < idx.size()) {
      const size_t i = idx[leave];
      tracks_[{in[i].camera, in[i].track_id}].disagree_steps = 0;
      unlinked.push_back(i);
      split_from[i] = id;
      idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(leave));
    }
  }
  // Two tracks of one camera in one object (a tracker's duplicate): the nearer one stays.
  for (auto& [id, idx] : members) {
    std::map<std::string, size_t> by_camera;
    std::vector<size_t> keep;
    const Object& ob = objects_[id];
    for (size_t i : idx) {
      auto [it, fresh] = by_camera.emplace(in[i].camera, i);
      if (fresh) continue;
      const double d_old = core::Norm(in[it->second].ground_m - ob.ground_m);
      const double d_new = core::Norm(in[i].ground_m - ob.ground_m);
      if (d_new < d_old) {
        unlinked.push_back(it->second);
        it->second = i;
      } else {
        unlinked.push_back(i);
      }
    }
    keep.reserve(by_camera.size());
    for (const auto& kv : by_camera) keep.push_back(kv.second);
    idx = keep;
  }
  // 2. Unlinked tracks join an existing object, cheapest pair first (greedy: objects at one
  //    intersection are few and the gate is tight).
  struct Pair {
    double cost;
    size_t obs;
    int64_t id;
  };
  std::vector<Pair> pairs;
  for (size_t i : unlinked) {
    const Observation& o = in[i];
    for (const auto& [id, ob] : objects_) {
      if (!SameGroup(ob.cls, o.cls)) continue;
      if (auto sf = split_from.find(i); sf != split_from.end() && sf->second == id) continue;
      const cv::Point2d predicted =
          ob.ground_m + (ob.has_velocity ? (t_s - ob.last_seen_s) : 0.0) * ob.velocity_mps;
      double cost = 0;
      if (Gated(o, predicted, ob.sigma_m, ob.velocity_mps, ob.has_velocity, &cost))
        pairs.push_back({cost, i, id});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.cost != b.cost ? a.cost < b.cost : (a.obs != b.obs ? a.obs < b.obs : a.id < b.id);
  });
  std::set<size_t> placed;
  auto camera_taken = [&](int64_t id, const std::string& camera) {
    for (size_t j : members[id])
      if (in[j].camera == camera) return true;
    return false;
  };
  for (const Pair& p : pairs) {
    if (placed.count(p.obs) || camera_taken(p.id, in[p.obs].camera)) continue;
    members[p.id].push_back(p.obs);
    placed.insert(p.obs);
  }
  // 3. The rest start objects, two cameras' new tracks of one person together.
  std::vector<size_t> rest;
  for (size_t i : unlinked)
    if (!placed.count(i)) rest.push_back(i);
  std::vector<Pair> new_pairs;  // (cost, a, b as id)
  for (size_t x = 0; x < rest.size(); ++x) {
    for (size_t y = x + 1; y < rest.size(); ++y) {
      const Observation &a = in[rest[x]], &b = in[rest[y]];
      if (a.camera == b.camera || !SameGroup(a.cls, b.cls)) continue;
      double cost = 0;
      if (Gated(a, b.ground_m, b.sigma_m, b.velocity_mps, b.has_velocity, &cost))
        new_pairs.push_back({cost, rest[x], static_cast<int64_t>(rest[y])});
    }
  }
  std::sort(new_pairs.begin(), new_pairs.end(), [](const Pair& a, const Pair& b) {
    return a.cost != b.cost ? a.cost < b.cost : (a.obs != b.obs ? a.obs < b.obs : a.id < b.id);
  });
  for (const Pair& p : new_pairs) {
    const auto b = static_cast<size_t>(p.id);
    if (placed.count(p.obs) || placed.count(b)) continue;
    members[next_id_++] = {p.obs, b};
    placed.insert(p.obs);
    placed.insert(b);
  }
  for (size_t i : rest)
    if (!placed.count(i)) members[next_id_++] = {i};
  // 4. Objects of different cameras that agree for merge_after_steps steps in a row merge into
  //    the older one (ids are increasing: the smaller is older).
  std::map<std::pair<int64_t, int64_t>, int> agree;
  std::set<int64_t> merged;
  for (auto a = members.begin(); a != members.end(); ++a) {
    if (a->second.empty() || merged.count(a->first)) continue;
    for (auto b = std::next(a); b != members.end(); ++b) {
      if (b->second.empty() || merged.count(b->first)) continue;
      std::set<std::string> cams_a, cams_b;
      std::vector<const Observation*> oa, ob;
      for (size_t i : a->second) {
        cams_a.insert(in[i].camera);
        oa.push_back(&in[i]);
      }
      bool disjoint = true;
      for (size_t i : b->second) {
        disjoint = disjoint && !cams_a.count(in[i].camera);
        ob.push_back(&in[i]);
      }
      if (!disjoint || !SameGroup(in[a->second.front()].cls, in[b->second.front()].cls)) continue;
      const Combined ca = Combine(oa), cb = Combine(ob);
      Observation probe;
      probe.ground_m = ca.ground_m;
      probe.velocity_mps = ca.velocity_mps;
      probe.has_velocity = ca.has_velocity;
      probe.sigma_m = ca.sigma_m;
      double cost = 0;
      if (!Gated(probe, cb.ground_m, cb.sigma_m, cb.velocity_mps, cb.has_velocity, &cost)) continue;
      const std::pair<int64_t, int64_t> key{a->first, b->first};
      const auto prev = agree_steps_.find(key);
      const int n = (prev == agree_steps_.end() ? 0 : prev->second) + 1;
      if (n < config_.merge_after_steps) {
        agree[key] = n;
        continue;
      }
      a->second.insert(a->second.end(), b->second.begin(), b->second.end());
      b->second.clear();
      objects_.erase(b->first);
      merged.insert(b->first);
    }
  }
  agree_steps_ = std::move(agree);  // a pair that did not agree this step starts again
  // 5. Update links and objects; drop the stale.
  std::vector<FusedObject> out;
  for (auto& [id, idx] : members) {
    if (idx.empty()) continue;
    std::vector<const Observation*> obs;
    FusedObject f;
    f.id = id;
    for (size_t i : idx) {
      obs.push_back(&in[i]);
      Track& tr = tracks_[{in[i].camera, in[i].track_id}];
      if (tr.fused_id != id) tr.disagree_steps = 0;
      tr.fused_id = id;
      tr.last_seen_s = t_s;
      f.members.push_back({in[i].camera, in[i].track_id, in[i].box});
    }
    const Combined c = Combine(obs);
    Object& ob = objects_[id];
    ob.cls = c.cls;
    ob.ground_m = c.ground_m;
    ob.has_velocity = c.has_velocity;
    ob.velocity_mps = c.velocity_mps;
    ob.sigma_m = c.sigma_m;
    ob.last_seen_s = t_s;
    f.cls = c.cls;
    f.ground_m = c.ground_m;
    f.velocity_mps = c.velocity_mps;
    f.has_velocity = c.has_velocity;
    f.sigma_m = c.sigma_m;
    std::sort(f.members.begin(), f.members.end(), [](const Member& a, const Member& b) {
      return a.camera != b.camera ? a.camera < b.camera : a.track_id < b.track_id;
    });
    out.push_back(std::move(f));
  }
  return out;  // std::map order: sorted by id
}

}  // namespace p2cws::fuse
