#include "nn/model.h"

#include <pthreadpool.h>
#include <xnnpack.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>
#include <set>

#include "core/error.h"
#include "nn/depthwise.h"
#include "nn/pointwise.h"

namespace p2cws::nn {

Backend ParseBackend(const std::string& name, const std::string& where) {
  if (name == "xnnpack") return Backend::kXnnpack;
  if (name == "opencv") return Backend::kOpenCv;
  throw core::Error(where + ": backend '" + name + "' is not one of xnnpack, opencv");
}

const char* BackendName(Backend backend) {
  return backend == Backend::kXnnpack ? "xnnpack" : "opencv";
}

size_t Model::OutputCount(int index) const {
  size_t n = 1;
  for (int64_t d : output_dims_.at(index)) n *= static_cast<size_t>(d);
  return n;
}

int Model::FindOutput(const std::string& name) const {
  for (size_t i = 0; i < output_names_.size(); ++i) {
    if (output_names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

void SetInputFromImage(const cv::Mat& image, float scale, bool swap_rb, float* dst, int height,
                       int width) {
  if (image.type() != CV_8UC3 || image.rows != height || image.cols != width) {
    throw core::Error("nn: input image must be " + std::to_string(width) + "x" +
                      std::to_string(height) + " 8-bit BGR/RGB, got " + std::to_string(image.cols) +
                      "x" + std::to_string(image.rows) + " type " + std::to_string(image.type()));
  }
  const int c0 = swap_rb ? 2 : 0, c2 = swap_rb ? 0 : 2;
  for (int y = 0; y < height; ++y) {
    const uint8_t* s = image.ptr<uint8_t>(y);
    float* d = dst + static_cast<size_t>(y) * width * 3;
    for (int x = 0; x < width; ++x, s += 3, d += 3) {
      d[0] = s[c0] * scale;
      d[1] = s[1] * scale;
      d[2] = s[c2] * scale;
    }
  }
}

namespace {

// 64-byte aligned float storage with XNNPACK's read-past-the-end slack.
class Buffer {
 public:
  explicit Buffer(size_t floats) {
    const size_t bytes = ((floats * sizeof(float) + XNN_EXTRA_BYTES + 63) / 64) * 64;
    p_ = static_cast<float*>(std::aligned_alloc(64, bytes));
    if (!p_) throw core::Error("nn: out of memory");
    std::memset(p_, 0, bytes);
  }
  ~Buffer() { std::free(p_); }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  float* get() const { return p_; }

 private:
  float* p_ = nullptr;
};

const char* StatusName(xnn_status s) {
  switch (s) {
    case xnn_status_success:
      return "success";
    case xnn_status_uninitialized:
      return "uninitialized";
    case xnn_status_invalid_parameter:
      return "invalid parameter";
    case xnn_status_invalid_state:
      return "invalid state";
    case xnn_status_unsupported_parameter:
      return "unsupported parameter";
    case xnn_status_unsupported_hardware:
      return "unsupported hardware";
    case xnn_status_out_of_memory:
      return "out of memory";
  }
  return "unknown";
}

void InitXnnpack() {
  static std::once_flag once;
  static xnn_status status = xnn_status_uninitialized;
  std::call_once(once, [] { status = xnn_initialize(nullptr); });
  if (status != xnn_status_success) {
    throw core::Error(std::string("nn: XNNPACK cannot initialise on this CPU: ") +
                      StatusName(status));
  }
}

// --- XNNPACK -------------------------------------------------------------------------------------

class XnnpackModel : public Model {
 public:
  XnnpackModel(const std::string& path, const ModelOptions& o) {
    InitXnnpack();
    path_ = path;
    backend_ = Backend::kXnnpack;
    LowerOptions lo;
    lo.batch = o.batch;
    graph_ = LowerToNhwc(ReadOnnx(path), lo);
    if (o.optimize) Optimize(&graph_);
    RemoveUnused(&graph_);
    EliminateConcat(&graph_, o.concat);
    const auto& in = graph_.values[graph_.input].shape;
    batch_ = o.batch;
    in_h_ = static_cast<int>(in[1]);
    in_w_ = static_cast<int>(in[2]);
    in_c_ = static_cast<int>(in[3]);
    output_names_ = graph_.output_names;
    output_dims_ = graph_.output_onnx_dims;
    if (o.num_threads > 1) {
      pool_ = pthreadpool_create(static_cast<size_t>(o.num_threads));
      if (!pool_)
        throw core::Error(path + ": cannot create a pool of " + std::to_string(o.num_threads) +
                          " threads");
    }
    try {
      // Resolved by Model::Load: a set this CPU has.
      isa_ = o.isa.value_or(Isa::kBaseline);
      const bool ours = isa_ != Isa::kBaseline;
      Build(o.own_pointwise && ours, o.own_depthwise && ours);
      if (pointwise_.empty() && depthwise_.empty()) isa_ = Isa::kBaseline;
    } catch (...) {
      Release();
      throw;
    }
  }

  ~XnnpackModel() override { Release(); }

  float* Input() override { return buffers_.at(graph_.input)->get(); }

  void Run() override {
    for (const Step& s : steps_) {
      if (s.pointwise) {
        RunPointwise(*s.pointwise);
        continue;
      }
      if (s.depthwise) {
        RunDepthwise(*s.depthwise);
        continue;
      }
      const xnn_status st =
          s.runtime ? xnn_invoke_runtime(s.runtime) : xnn_run_operator(s.copy, pool_);
      if (st != xnn_status_success) {
        throw core::Error(path_ + ": XNNPACK run failed: " + StatusName(st));
      }
    }
  }

  int PointwiseSteps() const override { return static_cast<int>(pointwise_.size()); }
  Isa KernelIsa() const override { return isa_; }
  int DepthwiseSteps() const override { return static_cast<int>(depthwise_.size()); }
  int FusedAdds() const override {
    return static_cast<int>(std::count_if(pointwise_.begin(), pointwise_.end(),
                                          [](const auto& p) { return p->residual != nullptr; }));
  }

  const float* Output(int index) const override {
    return buffers_.at(graph_.outputs.at(index))->get();
  }

 private:
  // A 1x1 convolution run by nn::PointwiseWeights, with the residual Add it feeds when fused.
  struct PointwiseStep {
    PointwiseWeights weights;
    const float* x = nullptr;
    const float* residual = nullptr;  // null: no Add fused
    float* y = nullptr;
    size_t pixels = 0;
    float out_min = 0, out_max = 0;
  };
  // A depthwise convolution run by nn::DepthwiseWeights.
  struct DepthwiseStep {
    DepthwiseWeights weights;
    const float* x = nullptr;
    float* y = nullptr;
    size_t rows = 0;  // output rows of the whole batch
    float out_min = 0, out_max = 0;
  };
  struct Step {
    xnn_runtime_t runtime = nullptr;           // a segment, or
    xnn_operator_t copy = nullptr;             // one piece of a concatenation, or
    const PointwiseStep* pointwise = nullptr;  // a 1x1 convolution of ours, or
    const DepthwiseStep* depthwise = nullptr;  // a depthwise convolution of ours
  };
  // How Build treats each node.
  enum class Role { kXnnpack, kConcat, kPointwise, kAbsorbed, kDepthwise };
  struct PointwisePlan {
    size_t conv = 0;  // the Conv node
    uint32_t x = 0;   // its input
    uint32_t residual = kNoValue;
    uint32_t y = 0;  // the Conv's output, or the fused Add's
    float out_min = 0, out_max = 0;
  };

  static void PointwiseTask(void* context, size_t begin, size_t count) {
    const auto* s = static_cast<const PointwiseStep*>(context);
    s->weights.Run(s->x, s->residual, s->y, begin, begin + count, s->out_min, s->out_max);
  }

  void RunPointwise(const PointwiseStep& s) {
    const size_t threads = pool_ ? pthreadpool_get_threads_count(pool_) : 1;
    if (threads <= 1 || s.pixels < 16) {
      s.weights.Run(s.x, s.residual, s.y, 0, s.pixels, s.out_min, s.out_max);
      return;
    }
    // About four pieces per thread, each a multiple of the kernel's 16-row step.
    const size_t tile = std::max<size_t>(16, (s.pixels / (4 * threads) + 15) / 16 * 16);
    pthreadpool_parallelize_1d_tile_1d(pool_, &XnnpackModel::PointwiseTask,
                                       const_cast<PointwiseStep*>(&s), s.pixels, tile, 0);
  }

  // Pieces of a depthwise step for the pool's threads: piece i runs rows [i * rows / parts,
  // (i + 1) * rows / parts) on strip i, so no two threads share a strip.
  struct DepthwiseJob {
    const DepthwiseStep* step;
    float* const* strips;
    size_t parts;
  };
  static void DepthwiseTask(void* context, size_t i) {
    const auto* j = static_cast<const DepthwiseJob*>(context);
    const DepthwiseStep& s = *j->step;
    s.weights.Run(s.x, s.y, i * s.rows / j->parts, (i + 1) * s.rows / j->parts, s.out_min,
                  s.out_max, j->strips[i]);
  }

  void RunDepthwise(const DepthwiseStep& s) {
    const size_t parts = std::min(strip_ptrs_.size(), s.rows);
    if (parts <= 1) {
      s.weights.Run(s.x, s.y, 0, s.rows, s.out_min, s.out_max, strip_ptrs_[0]);
      return;
    }
    DepthwiseJob job{&s, strip_ptrs_.data(), parts};
    pthreadpool_parallelize_1d(pool_, &XnnpackModel::DepthwiseTask, &job, parts, 0);
  }

  // Which 1x1 convolutions run on our kernels, and which Adds fold into them: an unclamped
  // convolution whose only consumer is an Add of a same-shape run-time value. The fused step
  // runs at the Add's place (the residual is ready there; the convolution's input was ready
  // before), and the convolution's own output is never materialised.
  // Depthwise convolutions our kernels take run as host steps of their own.
  std::vector<Role> PlanHostSteps(bool pointwise, bool depthwise,
                                  std::map<size_t, PointwisePlan>* plans) const {
    std::vector<Role> role(graph_.nodes.size(), Role::kXnnpack);
    for (size_t i = 0; i < graph_.nodes.size(); ++i) {
      const NhwcNode& n = graph_.nodes[i];
      if (n.dead) continue;
      if (n.kind == OpKind::kConcat) role[i] = Role::kConcat;
      if (depthwise && DepthwiseKernelsPrefer(graph_, n)) role[i] = Role::kDepthwise;
    }
    if (!pointwise) return role;
    for (size_t i = 0; i < graph_.nodes.size(); ++i) {
      const NhwcNode& n = graph_.nodes[i];
      if (n.dead || !PointwiseKernelsTake(n) || role[i] != Role::kXnnpack) continue;
      PointwisePlan p;
      p.conv = i;
      p.x = n.inputs[0];
      p.y = n.output;
      p.out_min = n.out_min;
      p.out_max = n.out_max;
      size_t at = i;
      const auto consumers = graph_.Consumers(n.output);
      const bool unclamped = std::isinf(n.out_min) && n.out_min < 0 && std::isinf(n.out_max);
      if (unclamped && consumers.size() == 1 && !graph_.values[n.output].graph_output) {
        const NhwcNode& add = graph_.nodes[consumers[0].first];
        const uint32_t other = add.inputs.size() == 2 ? add.inputs[1 - consumers[0].second] : 0;
        if (add.kind == OpKind::kAdd && add.inputs.size() == 2 && other != n.output &&
            !graph_.values[other].IsStatic() &&
            graph_.values[other].shape == graph_.values[n.output].shape &&
            role[consumers[0].first] == Role::kXnnpack) {
          at = consumers[0].first;
          p.residual = other;
          p.y = add.output;
          p.out_min = add.out_min;
          p.out_max = add.out_max;
          role[i] = Role::kAbsorbed;
        }
      }
      role[at] = Role::kPointwise;
      (*plans)[at] = p;
    }
    return role;
  }

  [[noreturn]] void Fail(const NhwcNode& n, const char* what, xnn_status st) const {
    throw core::Error(path_ + ": XNNPACK rejects node '" + n.name + "' (" + OpKindName(n.kind) +
                      "): " + what + ": " + StatusName(st));
  }

  void Release() {
    for (Step& s : steps_) {
      if (s.runtime) xnn_delete_runtime(s.runtime);
      if (s.copy) xnn_delete_operator(s.copy);
    }
    steps_.clear();
    if (pool_) pthreadpool_destroy(pool_);
    pool_ = nullptr;
  }

  // Host steps (Concat nodes, and 1x1 convolutions on our kernels) cut the node list into
  // segments, each one XNNPACK runtime; values that cross a cut (and the graph's input and
  // outputs) live in buffers owned here, set up once.
  void Build(bool own_pointwise, bool own_depthwise) {
    std::map<size_t, PointwisePlan> plans;
    const std::vector<Role> role = PlanHostSteps(own_pointwise, own_depthwise, &plans);
    std::vector<int> seg_of(graph_.nodes.size(), -1);
    std::vector<size_t> hosts;
    int seg = 0;
    for (size_t i = 0; i < graph_.nodes.size(); ++i) {
      if (graph_.nodes[i].dead || role[i] == Role::kAbsorbed) continue;
      if (role[i] != Role::kXnnpack) {
        hosts.push_back(i);
        seg_of[i] = seg++;  // runs after segment `seg`
      } else {
        seg_of[i] = seg;
      }
    }
    const int segments = seg + 1;
    // Boundary values: used outside the segment that produces them.
    const size_t nv = graph_.values.size();
    std::vector<int> produced_in(nv, -2);  // -2 none, -1 host (graph input / host step)
    std::vector<std::set<int>> used_in(nv);
    std::vector<bool> boundary(nv, false);
    // Steps: segment s is 2s, the host step after it 2s + 1; a value lives from the step that
    // writes it to the last step that reads it.
    std::vector<std::pair<int, int>> life(nv, {-1, -1});
    std::vector<bool> pinned(nv, false);
    produced_in[graph_.input] = -1;
    for (size_t i = 0; i < graph_.nodes.size(); ++i) {
      const NhwcNode& n = graph_.nodes[i];
      if (n.dead || role[i] == Role::kAbsorbed) continue;
      const bool host = role[i] != Role::kXnnpack;
      std::vector<uint32_t> inputs = n.inputs;
      uint32_t output = n.output;
      if (role[i] == Role::kPointwise) {
        const PointwisePlan& p = plans.at(i);
        inputs = {p.x};
        if (p.residual != kNoValue) inputs.push_back(p.residual);
        output = p.y;
      }
      const int step = host ? 2 * seg_of[i] + 1 : 2 * seg_of[i];
      produced_in[output] = host ? -1 : seg_of[i];
      life[output].first = step;
      for (uint32_t v : inputs) {
        if (graph_.values[v].IsStatic()) continue;
        used_in[v].insert(host ? -1 : seg_of[i]);
        life[v].second = std::max(life[v].second, step);
      }
      // A concatenation writes its constant pieces once, at Build: its buffer is its own.
      if (role[i] == Role::kConcat) {
        for (uint32_t v : n.inputs) pinned[output] = pinned[output] || graph_.values[v].IsStatic();
      }
    }
    std::vector<uint32_t> order;  // boundary values by first step
    for (size_t v = 0; v < nv; ++v) {
      if (graph_.values[v].IsStatic() || produced_in[v] == -2) continue;
      boundary[v] = graph_.values[v].graph_input || graph_.values[v].graph_output ||
                    produced_in[v] == -1 || used_in[v].size() > 1 ||
                    (used_in[v].size() == 1 && *used_in[v].begin() != produced_in[v]);
      if (boundary[v]) order.push_back(static_cast<uint32_t>(v));
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](uint32_t a, uint32_t b) { return life[a].first < life[b].first; });
    PlaceBuffers(order, life, pinned);
    size_t next_host = 0;
    for (int s = 0; s < segments; ++s) {
      BuildSegment(s, seg_of, role, boundary);
      if (next_host < hosts.size()) {
        const size_t h = hosts[next_host++];
        if (role[h] == Role::kConcat) {
          BuildConcat(graph_.nodes[h]);
        } else if (role[h] == Role::kDepthwise) {
          BuildDepthwise(graph_.nodes[h]);
        } else {
          BuildPointwise(plans.at(h));
        }
      }
    }
    // One strip per pool thread (DepthwiseJob), each as large as the largest step needs.
    size_t strip = 0;
    for (const auto& d : depthwise_) strip = std::max(strip, d->weights.StripFloats());
    if (strip > 0) {
      const size_t threads = pool_ ? pthreadpool_get_threads_count(pool_) : 1;
      for (size_t t = 0; t < std::max<size_t>(threads, 1); ++t) {
        storage_.push_back(std::make_unique<Buffer>(strip));
        strip_ptrs_.push_back(storage_.back()->get());
      }
    }
  }

  void BuildDepthwise(const NhwcNode& n) {
    const DepthwiseShape shape = DepthwiseShapeOf(graph_, n);
    auto step = std::make_unique<DepthwiseStep>(
        DepthwiseStep{DepthwiseWeights(graph_.Data(n.inputs[1]).data(),
                                       graph_.Data(n.inputs[2]).data(), shape, isa_),
                      buffers_.at(n.inputs[0])->get(), buffers_.at(n.output)->get(),
                      graph_.values[n.output].shape[0] * shape.out_h, n.out_min, n.out_max});
    Step s;
    s.depthwise = step.get();
    steps_.push_back(s);
    depthwise_.push_back(std::move(step));
  }

  // Boundary values share buffers when their lives do not overlap (a value read in a step and
  // one written in it never share: XNNPACK may interleave the two). Keeping the working set
  // this small is what keeps a layer's input in cache for the next one: one buffer per value
  // made BlazePose full 3 % slower than XNNPACK's own planner with the same kernels. The input
  // (the caller fills it once, may Run() again), the outputs and concatenations with constant
  // pieces keep buffers of their own. Best fit among free slots; a slot grows if none fits.
  void PlaceBuffers(const std::vector<uint32_t>& order,
                    const std::vector<std::pair<int, int>>& life, const std::vector<bool>& pinned) {
    struct Slot {
      size_t floats = 0;
      int free_after = 0;  // the last step its current value is read in
      bool own = false;
      std::vector<uint32_t> values;
    };
    std::vector<Slot> slots;
    for (uint32_t v : order) {
      const NhwcValue& val = graph_.values[v];
      const bool own = pinned[v] || val.graph_input || val.graph_output;
      const size_t need = val.Count();
      int best = -1;
      if (!own) {
        for (size_t k = 0; k < slots.size(); ++k) {
          const Slot& sl = slots[k];
          if (sl.own || sl.free_after >= life[v].first) continue;
          if (best < 0) {
            best = static_cast<int>(k);
            continue;
          }
          const Slot& b = slots[static_cast<size_t>(best)];
          const bool fits = sl.floats >= need, best_fits = b.floats >= need;
          if ((fits && (!best_fits || sl.floats < b.floats)) ||
              (!fits && !best_fits && sl.floats > b.floats))
            best = static_cast<int>(k);
        }
      }
      if (best < 0) {
        slots.emplace_back();
        best = static_cast<int>(slots.size() - 1);
      }
      Slot& sl = slots[static_cast<size_t>(best)];
      sl.floats = std::max(sl.floats, need);
      sl.free_after =
          own ? std::numeric_limits<int>::max() : std::max(life[v].second, life[v].first);
      sl.own = own;
      sl.values.push_back(v);
    }
    for (const Slot& sl : slots) {
      storage_.push_back(std::make_unique<Buffer>(sl.floats));
      for (uint32_t v : sl.values) buffers_[v] = storage_.back().get();
    }
  }

  void BuildPointwise(const PointwisePlan& p) {
    const NhwcNode& conv = graph_.nodes[p.conv];
    const auto& y_shape = graph_.values[p.y].shape;
    const size_t cout = y_shape.back();
    const size_t cin = graph_.values[p.x].shape.back();
    auto step = std::make_unique<PointwiseStep>(PointwiseStep{
        PointwiseWeights(graph_.Data(conv.inputs[1]).data(), graph_.Data(conv.inputs[2]).data(),
                         cout, cin, isa_),
        buffers_.at(p.x)->get(), p.residual == kNoValue ? nullptr : buffers_.at(p.residual)->get(),
        buffers_.at(p.y)->get(), graph_.values[p.y].Count() / cout, p.out_min, p.out_max});
    Step s;
    s.pointwise = step.get();
    steps_.push_back(s);
    pointwise_.push_back(std::move(step));
  }

  void BuildSegment(int s, const std::vector<int>& seg_of, const std::vector<Role>& role,
                    const std::vector<bool>& boundary) {
    std::vector<size_t> nodes;
    for (size_t i = 0; i < graph_.nodes.size(); ++i) {
      if (!graph_.nodes[i].dead && seg_of[i] == s && role[i] == Role::kXnnpack) nodes.push_back(i);
    }
    if (nodes.empty()) return;
    // Values of this segment, external ones first (their ids are 0..k-1).
    std::vector<uint32_t> ext;
    std::set<uint32_t> produced_here, seen;
    for (size_t i : nodes) produced_here.insert(graph_.nodes[i].output);
    auto visit = [&](uint32_t v) {
      if (seen.insert(v).second && boundary[v]) ext.push_back(v);
    };
    for (size_t i : nodes) {
      for (uint32_t v : graph_.nodes[i].inputs) visit(v);
      visit(graph_.nodes[i].output);
    }
    xnn_subgraph_t sg = nullptr;
    xnn_status st = xnn_create_subgraph(static_cast<uint32_t>(ext.size()), 0, &sg);
    if (st != xnn_status_success)
      throw core::Error(path_ + ": XNNPACK subgraph: " + StatusName(st));
    std::map<uint32_t, uint32_t> id;
    std::vector<xnn_external_value> externals;
    try {
      for (size_t e = 0; e < ext.size(); ++e) {
        const uint32_t v = ext[e];
        const auto& shape = graph_.values[v].shape;
        const uint32_t flags =
            produced_here.count(v) ? XNN_VALUE_FLAG_EXTERNAL_OUTPUT : XNN_VALUE_FLAG_EXTERNAL_INPUT;
        uint32_t xid = 0;
        st = xnn_define_tensor_value(sg, xnn_datatype_fp32, shape.size(), shape.data(), nullptr,
                                     static_cast<uint32_t>(e), flags, &xid);
        if (st != xnn_status_success)
          throw core::Error(path_ + ": XNNPACK external value '" + graph_.values[v].name +
                            "': " + StatusName(st));
        id[v] = xid;
        externals.push_back({xid, buffers_.at(v)->get()});
      }
      for (uint32_t v : seen) {
        if (id.count(v)) continue;
        const NhwcValue& val = graph_.values[v];
        uint32_t xid = 0;
        st = xnn_define_tensor_value(sg, xnn_datatype_fp32, val.shape.size(), val.shape.data(),
                                     val.IsStatic() ? graph_.Data(v).data() : nullptr,
                                     XNN_INVALID_VALUE_ID, 0, &xid);
        if (st != xnn_status_success)
          throw core::Error(path_ + ": XNNPACK value '" + val.name + "': " + StatusName(st));
        id[v] = xid;
      }
      for (size_t i : nodes) Define(sg, graph_.nodes[i], id);
      xnn_runtime_t rt = nullptr;
      st = xnn_create_runtime_v2(sg, pool_, pool_ ? XNN_FLAG_YIELD_WORKERS : 0, &rt);
      if (st != xnn_status_success)
        throw core::Error(path_ + ": XNNPACK runtime: " + StatusName(st));
      steps_.push_back({rt, nullptr});
      st = xnn_setup_runtime(rt, externals.size(), externals.data());
      if (st != xnn_status_success) throw core::Error(path_ + ": XNNPACK setup: " + StatusName(st));
    } catch (...) {
      xnn_delete_subgraph(sg);
      throw;
    }
    xnn_delete_subgraph(sg);
  }

  void Define(xnn_subgraph_t sg, const NhwcNode& n, const std::map<uint32_t, uint32_t>& id) {
    auto in = [&](size_t k) { return id.at(n.inputs.at(k)); };
    const uint32_t out = id.at(n.output);
    xnn_status st = xnn_status_success;
    switch (n.kind) {
      case OpKind::kConv:
        st = xnn_define_convolution_2d(sg, n.pad_top, n.pad_right, n.pad_bottom, n.pad_left,
                                       n.kernel_h, n.kernel_w, n.stride_h, n.stride_w, n.dilation_h,
                                       n.dilation_w, n.groups, n.group_in, n.group_out, n.out_min,
                                       n.out_max, in(0), in(1), in(2), out, 0);
        break;
      case OpKind::kDepthwiseConv:
        st = xnn_define_depthwise_convolution_2d(
            sg, n.pad_top, n.pad_right, n.pad_bottom, n.pad_left, n.kernel_h, n.kernel_w,
            n.stride_h, n.stride_w, n.dilation_h, n.dilation_w, n.depth_multiplier, n.channels,
            n.out_min, n.out_max, in(0), in(1), in(2), out, 0);
        break;
      case OpKind::kClamp:
        st = xnn_define_clamp(sg, n.out_min, n.out_max, in(0), out, 0);
        break;
      case OpKind::kAdd:
        st = xnn_define_add2(sg, n.out_min, n.out_max, in(0), in(1), out, 0);
        break;
      case OpKind::kMul:
        st = xnn_define_multiply2(sg, n.out_min, n.out_max, in(0), in(1), out, 0);
        break;
      case OpKind::kSigmoid:
        st = xnn_define_sigmoid(sg, in(0), out, 0);
        break;
      case OpKind::kHardSwish:
        st = xnn_define_hardswish(sg, in(0), out, 0);
        break;
      case OpKind::kMaxPool:
        st = xnn_define_max_pooling_2d(sg, n.pad_top, n.pad_right, n.pad_bottom, n.pad_left,
                                       n.kernel_h, n.kernel_w, n.stride_h, n.stride_w, n.dilation_h,
                                       n.dilation_w, n.out_min, n.out_max, in(0), out, 0);
        break;
      case OpKind::kPad:
        st = xnn_define_static_constant_pad(sg, n.pre.data(), n.post.data(), n.pad_value, in(0),
                                            out, 0);
        break;
      case OpKind::kResize: {
        const uint32_t flags = n.resize_mode == ResizeMode::kAsymmetric
                                   ? XNN_FLAG_TENSORFLOW_LEGACY_MODE
                               : n.resize_mode == ResizeMode::kAlignCorners ? XNN_FLAG_ALIGN_CORNERS
                                                                            : 0;
        st = xnn_define_static_resize_bilinear_2d(sg, n.new_h, n.new_w, in(0), out, flags);
        break;
      }
      case OpKind::kGlobalAvgPool:
        st = xnn_define_global_average_pooling_2d(sg, n.out_min, n.out_max, in(0), out, 0);
        break;
      case OpKind::kReshape: {
        const auto& shape = graph_.values[n.output].shape;
        st = xnn_define_static_reshape(sg, shape.size(), shape.data(), in(0), out, 0);
        break;
      }
      case OpKind::kConcat:
        break;  // host step
    }
    if (st != xnn_status_success) Fail(n, "define", st);
  }

  // y[:, :, :, offset_i : offset_i + c_i] = x_i: one strided copy operator per run-time piece;
  // constant pieces are written once here.
  void BuildConcat(const NhwcNode& n) {
    float* y = buffers_.at(n.output)->get();
    const size_t total = graph_.values[n.output].shape.back();
    const size_t pixels = graph_.values[n.output].Count() / total;
    size_t offset = 0;
    for (uint32_t x : n.inputs) {
      const size_t c = graph_.values[x].shape.back();
      if (graph_.values[x].IsStatic()) {
        const float* d = graph_.Data(x).data();
        for (size_t p = 0; p < pixels; ++p)
          std::memcpy(y + p * total + offset, d + p * c, c * sizeof(float));
      } else {
        xnn_operator_t op = nullptr;
        xnn_status st = xnn_create_copy_nc_x32(c, c, total, 0, &op);
        if (st != xnn_status_success) Fail(n, "copy", st);
        steps_.push_back({nullptr, op});
        st = xnn_setup_copy_nc_x32(op, pixels, buffers_.at(x)->get(), y + offset, pool_);
        if (st != xnn_status_success) Fail(n, "copy setup", st);
      }
      offset += c;
    }
  }

  NhwcGraph graph_;  // owns the static weights the runtimes point at
  pthreadpool_t pool_ = nullptr;
  Isa isa_ = Isa::kBaseline;  // our kernels' set
  std::vector<std::unique_ptr<Buffer>> storage_;
  std::map<uint32_t, Buffer*> buffers_;  // every boundary value's buffer (shared: PlaceBuffers)
  std::vector<std::unique_ptr<PointwiseStep>> pointwise_;
  std::vector<std::unique_ptr<DepthwiseStep>> depthwise_;
  std::vector<float*> strip_ptrs_;  // depthwise scratch, one per pool thread (in storage_)
  std::vector<Step> steps_;
};

// --- OpenCV DNN ----------------------------------------------------------------------------------

class OpenCvModel : public Model {
 public:
  OpenCvModel(const std::string& path, const ModelOptions& o) {
    path_ = path;
    backend_ = Backend::kOpenCv;
    batch_ = o.batch;
    // The declared input and outputs, read the same way as for XNNPACK.
    const OnnxGraph g = ReadOnnx(path);
    if (g.inputs.size() != 1 || g.inputs[0].dims.size() != 4 || g.inputs[0].dims[0] != 1) {
      throw core::Error(path + ": the graph must have one input [1, C, H, W]");
    }
    in_c_ = static_cast<int>(g.inputs[0].dims[1]);
    in_h_ = static_cast<int>(g.inputs[0].dims[2]);
    in_w_ = static_cast<int>(g.inputs[0].dims[3]);
    for (const auto& out : g.outputs) {
      output_names_.push_back(out.name);
      std::vector<int64_t> d = out.dims;
      d[0] *= batch_;
      output_dims_.push_back(d);
    }
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
    try {
      net_ = cv::dnn::readNetFromONNX(path);
    } catch (const cv::Exception& e) {
      throw core::Error(path + ": OpenCV DNN cannot load it: " + e.msg);
    }
    if (net_.empty()) throw core::Error(path + ": OpenCV DNN loaded an empty network");
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    if (o.num_threads > 0) cv::setNumThreads(o.num_threads);
    input_.resize(InputCount());
    for (int i = 0; i < NumOutputs(); ++i) outputs_.emplace_back(OutputCount(i));
    const int dims[4] = {1, in_c_, in_h_, in_w_};
    blob_.create(4, dims, CV_32F);
  }

  float* Input() override { return input_.data(); }

  void Run() override {
    const size_t plane = static_cast<size_t>(in_h_) * in_w_;
    for (int b = 0; b < batch_; ++b) {
      const float* src = input_.data() + b * plane * in_c_;
      float* dst = blob_.ptr<float>();
      for (size_t p = 0; p < plane; ++p)
        for (int c = 0; c < in_c_; ++c) dst[c * plane + p] = src[p * in_c_ + c];
      net_.setInput(blob_);
      try {
        net_.forward(outs_, output_names_);
      } catch (const cv::Exception& e) {
        throw core::Error(path_ + ": OpenCV DNN run failed: " + e.msg);
      }
      for (int i = 0; i < NumOutputs(); ++i) {
        const size_t per = outputs_[i].size() / batch_;
        if (outs_[i].total() != per || outs_[i].type() != CV_32F) {
          throw core::Error(path_ + ": OpenCV output '" + output_names_[i] + "' has " +
                            std::to_string(outs_[i].total()) + " values, expected " +
                            std::to_string(per));
        }
        std::memcpy(outputs_[i].data() + b * per, outs_[i].ptr<float>(), per * sizeof(float));
      }
    }
  }

  const float* Output(int index) const override { return outputs_.at(index).data(); }

 private:
  cv::dnn::Net net_;
  cv::Mat blob_;
  std::vector<cv::Mat> outs_;
  std::vector<float> input_;
  std::vector<std::vector<float>> outputs_;
};

}  // namespace

std::unique_ptr<Model> Model::Load(const std::string& path, const ModelOptions& options) {
  if (options.num_threads < 0) throw core::Error(path + ": num_threads must be >= 0");
  if (options.batch < 1) throw core::Error(path + ": batch must be >= 1");
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw core::Error(path + ": model file not found or unreadable");
  if (options.backend == Backend::kXnnpack) {
    // The kernel set: the caller's, else P2CWS_NN_ISA (P2CWS_NN_OWN_KERNELS=0 = baseline), else
    // the CPU's best (nn/isa.h); one the CPU lacks is refused here, before any weight is packed.
    ModelOptions o = options;
    if (!o.isa) o.isa = SelectedIsa();
    if (!CpuHas(*o.isa)) {
      throw core::Error(path + ": kernel set " + IsaName(*o.isa) +
                        " asked for, but this CPU's best is " + IsaName(BestIsa()));
    }
    return std::make_unique<XnnpackModel>(path, o);
  }
  return std::make_unique<OpenCvModel>(path, options);
}

}  // namespace p2cws::nn
