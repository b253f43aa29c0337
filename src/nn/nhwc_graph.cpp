#include "nn/nhwc_graph.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "core/error.h"

namespace p2cws::nn {

const char* OpKindName(OpKind kind) {
  switch (kind) {
    case OpKind::kConv:
      return "Conv";
    case OpKind::kDepthwiseConv:
      return "DepthwiseConv";
    case OpKind::kClamp:
      return "Clamp";
    case OpKind::kAdd:
      return "Add";
    case OpKind::kMul:
      return "Mul";
    case OpKind::kSigmoid:
      return "Sigmoid";
    case OpKind::kHardSwish:
      return "HardSwish";
    case OpKind::kMaxPool:
      return "MaxPool";
    case OpKind::kPad:
      return "Pad";
    case OpKind::kResize:
      return "Resize";
    case OpKind::kGlobalAvgPool:
      return "GlobalAvgPool";
    case OpKind::kReshape:
      return "Reshape";
    case OpKind::kConcat:
      return "Concat";
  }
  return "?";
}

size_t NhwcValue::Count() const {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

uint32_t NhwcGraph::AddValue(const std::string& name, std::vector<size_t> shape) {
  NhwcValue v;
  v.name = name;
  v.shape = std::move(shape);
  values.push_back(std::move(v));
  return static_cast<uint32_t>(values.size() - 1);
}

uint32_t NhwcGraph::AddStatic(const std::string& name, std::vector<size_t> shape,
                              std::vector<float> data) {
  const uint32_t id = AddValue(name, std::move(shape));
  blobs.push_back(std::move(data));
  values[id].blob = static_cast<int>(blobs.size() - 1);
  return id;
}

std::vector<std::pair<size_t, size_t>> NhwcGraph::Consumers(uint32_t v) const {
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t n = 0; n < nodes.size(); ++n) {
    if (nodes[n].dead) continue;
    for (size_t s = 0; s < nodes[n].inputs.size(); ++s) {
      if (nodes[n].inputs[s] == v) out.emplace_back(n, s);
    }
  }
  return out;
}

size_t NhwcGraph::LiveNodes() const {
  size_t n = 0;
  for (const auto& node : nodes) n += !node.dead;
  return n;
}

size_t NhwcGraph::CountLive(OpKind kind) const {
  size_t n = 0;
  for (const auto& node : nodes) n += !node.dead && node.kind == kind;
  return n;
}

// --- Lowering ------------------------------------------------------------------------------------

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// What an ONNX tensor name stands for during lowering.
struct Entry {
  const OnnxTensor* constant = nullptr;  // initializer
  uint32_t value = kNoValue;             // run-time value
  std::vector<int64_t> dims;             // ONNX dims (batch = the run batch)
  bool nchw = false;                     // a 4-D ONNX tensor in NCHW order, stored NHWC
};

std::vector<size_t> Physical(const std::vector<int64_t>& dims, bool nchw) {
  std::vector<size_t> p(dims.begin(), dims.end());
  if (nchw) p = {p[0], p[2], p[3], p[1]};
  return p;
}

std::string DimsText(const std::vector<int64_t>& d) {
  std::string s = "[";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + "]";
}

class Lowerer {
 public:
  Lowerer(const OnnxGraph& g, const LowerOptions& o) : g_(g), opt_(o) { out_.path = g.path; }

  NhwcGraph Run() {
    if (g_.inputs.size() != 1)
      Fail("the graph must have exactly one input, has " + std::to_string(g_.inputs.size()));
    if (opt_.batch < 1) Fail("batch must be >= 1");
    for (const auto& [name, t] : g_.initializers) env_[name].constant = &t;
    const OnnxValueInfo& in = g_.inputs[0];
    if (in.dims.size() != 4 || in.dims[0] != 1) {
      Fail("input '" + in.name + "' must be [1, C, H, W], is " + DimsText(in.dims));
    }
    if (in.elem_type != 1) Fail("input '" + in.name + "' must be float32");
    Entry e;
    e.dims = in.dims;
    e.dims[0] = opt_.batch;
    e.nchw = true;
    e.value = out_.AddValue(in.name, Physical(e.dims, true));
    out_.values[e.value].graph_input = true;
    out_.input = e.value;
    env_[in.name] = e;
    for (const auto& node : g_.nodes) Lower(node);
    for (const auto& o : g_.outputs) {
      auto it = env_.find(o.name);
      if (it == env_.end() || it->second.value == kNoValue) {
        Fail("output '" + o.name + "' is not computed by any node");
      }
      const Entry& oe = it->second;
      std::vector<int64_t> file_dims = oe.dims;
      file_dims[0] = 1;
      if (file_dims != o.dims) {
        Fail("output '" + o.name + "' is declared " + DimsText(o.dims) + " but computes " +
             DimsText(file_dims));
      }
      if (oe.nchw && (oe.dims[2] != 1 || oe.dims[3] != 1)) {
        Fail("output '" + o.name + "' is a 4-D NCHW tensor; only TF-order outputs are supported");
      }
      NhwcValue& v = out_.values[oe.value];
      if (v.graph_output || v.graph_input || v.IsStatic()) {
        Fail("output '" + o.name + "' is the input, a constant or another output");
      }
      v.graph_output = true;
      out_.outputs.push_back(oe.value);
      out_.output_names.push_back(o.name);
      out_.output_onnx_dims.push_back(oe.dims);
    }
    return std::move(out_);
  }

 private:
  [[noreturn]] void Fail(const std::string& msg) const { throw core::Error(g_.path + ": " + msg); }
  [[noreturn]] void Fail(const OnnxNode& n, const std::string& msg) const {
    throw core::Error(g_.path + ": node '" + n.name + "' (" + n.op_type + "): " + msg);
  }

  const Entry& In(const OnnxNode& n, size_t i) {
    if (i >= n.inputs.size() || n.inputs[i].empty()) Fail(n, "missing input " + std::to_string(i));
    auto it = env_.find(n.inputs[i]);
    if (it == env_.end()) Fail(n, "input '" + n.inputs[i] + "' is not defined before this node");
    return it->second;
  }
  bool HasInput(const OnnxNode& n, size_t i) const {
    return i < n.inputs.size() && !n.inputs[i].empty();
  }
  const Entry& ValueIn(const OnnxNode& n, size_t i) {
    const Entry& e = In(n, i);
    if (e.value == kNoValue) Fail(n, "input '" + n.inputs[i] + "' must be a run-time tensor");
    return e;
  }
  const Entry& FeatureMap(const OnnxNode& n) {
    const Entry& e = ValueIn(n, 0);
    if (!e.nchw) Fail(n, "input must be a 4-D NCHW feature map");
    return e;
  }
  const OnnxTensor& ConstIn(const OnnxNode& n, size_t i, const char* what) {
    const Entry& e = In(n, i);
    if (!e.constant) Fail(n, std::string(what) + " must be a constant");
    return *e.constant;
  }
  std::vector<int64_t> Ints(const OnnxNode& n, const char* attr, const std::vector<int64_t>& dflt) {
    const OnnxAttribute* a = n.Find(attr);
    return a ? a->ints : dflt;
  }
  int64_t Int(const OnnxNode& n, const char* attr, int64_t dflt) {
    const OnnxAttribute* a = n.Find(attr);
    return a ? a->i : dflt;
  }
  std::string Str(const OnnxNode& n, const char* attr, const std::string& dflt) {
    const OnnxAttribute* a = n.Find(attr);
    return a ? a->s : dflt;
  }
  void RequireNoAutoPad(const OnnxNode& n) {
    const std::string ap = Str(n, "auto_pad", "NOTSET");
    if (ap != "NOTSET") Fail(n, "auto_pad '" + ap + "' is not supported (explicit pads only)");
  }

  // Defines the node's output as a new run-time value.
  uint32_t Define(const OnnxNode& n, std::vector<int64_t> dims, bool nchw) {
    if (n.outputs.size() != 1) Fail(n, "expected exactly one output");
    for (int64_t d : dims) {
      if (d <= 0) Fail(n, "computes the empty or negative shape " + DimsText(dims));
    }
    Entry e;
    e.dims = std::move(dims);
    e.nchw = nchw;
    e.value = out_.AddValue(n.outputs[0], Physical(e.dims, nchw));
    env_[n.outputs[0]] = e;
    return e.value;
  }
  void Alias(const OnnxNode& n, const Entry& src, std::vector<int64_t> dims, bool nchw) {
    if (n.outputs.size() != 1) Fail(n, "expected exactly one output");
    Entry e = src;
    e.dims = std::move(dims);
    e.nchw = nchw;
    env_[n.outputs[0]] = e;
  }
  NhwcNode& Emit(const OnnxNode& n, OpKind kind, std::vector<uint32_t> inputs, uint32_t output) {
    NhwcNode node;
    node.kind = kind;
    node.name = n.name.empty() ? n.outputs[0] : n.name;
    node.inputs = std::move(inputs);
    node.output = output;
    out_.nodes.push_back(std::move(node));
    return out_.nodes.back();
  }

  void Lower(const OnnxNode& n) {
    if (!n.domain.empty() && n.domain != "ai.onnx")
      Fail(n, "domain '" + n.domain + "' is not supported");
    const std::string& op = n.op_type;
    if (op == "Conv") return Conv(n);
    if (op == "Relu") return Clamp(n, 0, kInf);
    if (op == "Clip") return Clip(n);
    if (op == "Add") return Binary(n, OpKind::kAdd);
    if (op == "Mul") return Binary(n, OpKind::kMul);
    if (op == "Sigmoid") return Unary(n, OpKind::kSigmoid);
    if (op == "MaxPool") return MaxPool(n);
    if (op == "Pad") return Pad(n);
    if (op == "Resize") return Resize(n);
    if (op == "Concat") return Concat(n);
    if (op == "GlobalAveragePool") return GlobalAvgPool(n, true);
    if (op == "ReduceMean") return ReduceMean(n);
    if (op == "Transpose") return Transpose(n);
    if (op == "Reshape") return Reshape(n);
    if (op == "Identity") {
      const Entry& e = ValueIn(n, 0);
      return Alias(n, e, e.dims, e.nchw);
    }
    Fail(n, "operator not supported by the XNNPACK backend (use backend: opencv)");
  }

  void Conv(const OnnxNode& n) {
    RequireNoAutoPad(n);
    const Entry& x = FeatureMap(n);
    const OnnxTensor& w = ConstIn(n, 1, "weights");
    if (w.data_type != 1 || w.dims.size() != 4) Fail(n, "weights must be float [O, I/g, kh, kw]");
    const int64_t cin = x.dims[1], cout = w.dims[0], ig = w.dims[1], kh = w.dims[2], kw = w.dims[3];
    const int64_t groups = Int(n, "group", 1);
    if (groups < 1 || ig * groups != cin || cout % groups) {
      Fail(n, "group " + std::to_string(groups) + " does not fit weights " + DimsText(w.dims) +
                  " on " + std::to_string(cin) + " input channels");
    }
    const auto ks = Ints(n, "kernel_shape", {kh, kw});
    if (ks != std::vector<int64_t>{kh, kw}) Fail(n, "kernel_shape disagrees with the weights");
    const auto st = Ints(n, "strides", {1, 1});
    const auto dl = Ints(n, "dilations", {1, 1});
    const auto pads = Ints(n, "pads", {0, 0, 0, 0});  // top, left, bottom, right
    if (st.size() != 2 || dl.size() != 2 || pads.size() != 4 || st[0] < 1 || st[1] < 1 ||
        dl[0] < 1 || dl[1] < 1 || *std::min_element(pads.begin(), pads.end()) < 0) {
      Fail(n, "bad strides, dilations or pads");
    }
    std::vector<float> bias(static_cast<size_t>(cout), 0.f);
    if (HasInput(n, 2)) {
      const OnnxTensor& b = ConstIn(n, 2, "bias");
      if (b.data_type != 1 || b.Count() != static_cast<size_t>(cout))
        Fail(n, "bias must be float [O]");
      bias = b.floats;
    }
    const int64_t h = x.dims[2], wd = x.dims[3];
    const int64_t eh = dl[0] * (kh - 1) + 1, ew = dl[1] * (kw - 1) + 1;
    const int64_t oh = (h + pads[0] + pads[2] - eh) / st[0] + 1;
    const int64_t ow = (wd + pads[1] + pads[3] - ew) / st[1] + 1;
    if (h + pads[0] + pads[2] < eh || wd + pads[1] + pads[3] < ew)
      Fail(n, "kernel larger than the padded input");
    const bool depthwise = groups > 1 && groups == cin && ig == 1;
    std::vector<float> f(w.floats.size());
    std::vector<size_t> fshape;
    if (depthwise) {
      // ONNX [C*M, 1, kh, kw] -> XNNPACK [1, kh, kw, C*M]; channel c*M + m stays c*M + m.
      for (int64_t o = 0; o < cout; ++o) {
        for (int64_t y = 0; y < kh; ++y) {
          for (int64_t xx = 0; xx < kw; ++xx)
            f[(y * kw + xx) * cout + o] = w.floats[(o * kh + y) * kw + xx];
        }
      }
      fshape = {1, size_t(kh), size_t(kw), size_t(cout)};
    } else {
      // ONNX [O, I/g, kh, kw] -> XNNPACK [O, kh, kw, I/g].
      for (int64_t o = 0; o < cout; ++o) {
        for (int64_t i = 0; i < ig; ++i) {
          for (int64_t y = 0; y < kh; ++y) {
            for (int64_t xx = 0; xx < kw; ++xx) {
              f[((o * kh + y) * kw + xx) * ig + i] = w.floats[((o * ig + i) * kh + y) * kw + xx];
            }
          }
        }
      }
      fshape = {size_t(cout), size_t(kh), size_t(kw), size_t(ig)};
    }
    const uint32_t fid = out_.AddStatic(n.inputs[1], fshape, std::move(f));
    const uint32_t bid = out_.AddStatic(n.name + "/bias", {size_t(cout)}, std::move(bias));
    const uint32_t xv = x.value;
    const uint32_t y = Define(n, {x.dims[0], cout, oh, ow}, true);
    NhwcNode& c = Emit(n, depthwise ? OpKind::kDepthwiseConv : OpKind::kConv, {xv, fid, bid}, y);
    c.pad_top = uint32_t(pads[0]);
    c.pad_left = uint32_t(pads[1]);
    c.pad_bottom = uint32_t(pads[2]);
    c.pad_right = uint32_t(pads[3]);
    c.kernel_h = uint32_t(kh);
    c.kernel_w = uint32_t(kw);
    c.stride_h = uint32_t(st[0]);
    c.stride_w = uint32_t(st[1]);
    c.dilation_h = uint32_t(dl[0]);
    c.dilation_w = uint32_t(dl[1]);
    c.groups = uint32_t(groups);
    c.group_in = size_t(ig);
    c.group_out = size_t(cout / groups);
    c.channels = size_t(cin);
    c.depth_multiplier = uint32_t(cout / std::max<int64_t>(cin, 1));
  }

  void Clamp(const OnnxNode& n, float lo, float hi) {
    const Entry& x = ValueIn(n, 0);
    if (!(lo <= hi)) Fail(n, "min > max");
    const uint32_t xv = x.value;
    const uint32_t y = Define(n, x.dims, x.nchw);
    NhwcNode& c = Emit(n, OpKind::kClamp, {xv}, y);
    c.out_min = lo;
    c.out_max = hi;
  }

  void Clip(const OnnxNode& n) {
    float lo = -kInf, hi = kInf;
    if (const auto* a = n.Find("min")) lo = a->f;
    if (const auto* a = n.Find("max")) hi = a->f;
    auto scalar = [&](size_t i) {
      const OnnxTensor& t = ConstIn(n, i, "Clip bound");
      if (t.data_type != 1 || t.Count() != 1) Fail(n, "Clip bounds must be float scalars");
      return t.floats[0];
    };
    if (HasInput(n, 1)) lo = scalar(1);
    if (HasInput(n, 2)) hi = scalar(2);
    Clamp(n, lo, hi);
  }

  void Unary(const OnnxNode& n, OpKind kind) {
    const Entry& x = ValueIn(n, 0);
    const uint32_t xv = x.value;
    const uint32_t y = Define(n, x.dims, x.nchw);
    Emit(n, kind, {xv}, y);
  }

  // A constant laid out like run-time tensor `like`: right-aligned to its ONNX rank, permuted
  // to NHWC when `like` is NCHW.
  uint32_t ConstLike(const OnnxNode& n, const OnnxTensor& c, const Entry& like,
                     std::vector<int64_t>* onnx_dims) {
    if (c.data_type != 1) Fail(n, "constant '" + c.name + "' must be float");
    const size_t rank = like.dims.size();
    if (c.dims.size() > rank)
      Fail(n, "constant '" + c.name + "' has a higher rank than the tensor");
    std::vector<int64_t> d(rank - c.dims.size(), 1);
    d.insert(d.end(), c.dims.begin(), c.dims.end());
    *onnx_dims = d;
    std::vector<float> data = c.floats;
    if (like.nchw) {
      // [n, c, h, w] -> [n, h, w, c]
      const size_t N = d[0], C = d[1], H = d[2], W = d[3];
      std::vector<float> t(data.size());
      for (size_t a = 0; a < N; ++a)
        for (size_t ch = 0; ch < C; ++ch)
          for (size_t y = 0; y < H; ++y)
            for (size_t x = 0; x < W; ++x)
              t[((a * H + y) * W + x) * C + ch] = data[((a * C + ch) * H + y) * W + x];
      data = std::move(t);
    }
    return out_.AddStatic(c.name, Physical(d, like.nchw), std::move(data));
  }

  void Binary(const OnnxNode& n, OpKind kind) {
    const Entry a = In(n, 0), b = In(n, 1);
    if (a.constant && b.constant) Fail(n, "constant operands only: the converter folds these");
    const Entry& v = a.constant ? b : a;  // a run-time operand
    const Entry& o = a.constant ? a : b;  // the other
    std::vector<int64_t> odims;
    uint32_t oid;
    if (o.constant) {
      oid = ConstLike(n, *o.constant, v, &odims);
    } else {
      if (o.dims.size() != v.dims.size() || o.nchw != v.nchw) {
        Fail(n,
             "operands of different rank or layout: " + DimsText(a.dims) + ", " + DimsText(b.dims));
      }
      oid = o.value;
      odims = o.dims;
    }
    std::vector<int64_t> dims(v.dims.size());
    for (size_t i = 0; i < dims.size(); ++i) {
      const int64_t p = v.dims[i], q = odims[i];
      if (p != q && p != 1 && q != 1)
        Fail(n, "shapes " + DimsText(v.dims) + " and " + DimsText(odims) + " do not broadcast");
      dims[i] = std::max(p, q);
    }
    const uint32_t vv = v.value;
    const bool nchw = v.nchw;
    const uint32_t y = Define(n, dims, nchw);
    Emit(n, kind, {vv, oid}, y);
  }

  void MaxPool(const OnnxNode& n) {
    RequireNoAutoPad(n);
    const Entry& x = FeatureMap(n);
    if (Int(n, "ceil_mode", 0) != 0) Fail(n, "ceil_mode is not supported");
    if (Int(n, "storage_order", 0) != 0) Fail(n, "storage_order is not supported");
    if (n.outputs.size() != 1) Fail(n, "the Indices output is not supported");
    const auto ks = Ints(n, "kernel_shape", {});
    const auto st = Ints(n, "strides", {1, 1});
    const auto dl = Ints(n, "dilations", {1, 1});
    const auto pads = Ints(n, "pads", {0, 0, 0, 0});
    if (ks.size() != 2 || st.size() != 2 || dl.size() != 2 || pads.size() != 4)
      Fail(n, "bad attributes");
    const int64_t eh = dl[0] * (ks[0] - 1) + 1, ew = dl[1] * (ks[1] - 1) + 1;
    const int64_t oh = (x.dims[2] + pads[0] + pads[2] - eh) / st[0] + 1;
    const int64_t ow = (x.dims[3] + pads[1] + pads[3] - ew) / st[1] + 1;
    const uint32_t xv = x.value;
    const uint32_t y = Define(n, {x.dims[0], x.dims[1], oh, ow}, true);
    NhwcNode& p = Emit(n, OpKind::kMaxPool, {xv}, y);
    p.kernel_h = uint32_t(ks[0]);
    p.kernel_w = uint32_t(ks[1]);
    p.stride_h = uint32_t(st[0]);
    p.stride_w = uint32_t(st[1]);
    p.dilation_h = uint32_t(dl[0]);
    p.dilation_w = uint32_t(dl[1]);
    p.pad_top = uint32_t(pads[0]);
    p.pad_left = uint32_t(pads[1]);
    p.pad_bottom = uint32_t(pads[2]);
    p.pad_right = uint32_t(pads[3]);
  }

  void Pad(const OnnxNode& n) {
    const std::string mode = Str(n, "mode", "constant");
    if (mode != "constant") Fail(n, "mode '" + mode + "' is not supported (constant only)");
    const Entry& x = ValueIn(n, 0);
    std::vector<int64_t> pads;
    if (HasInput(n, 1)) {
      const OnnxTensor& p = ConstIn(n, 1, "pads");
      if (p.data_type != 7 && p.data_type != 6) Fail(n, "pads must be integers");
      pads = p.ints;
    } else {
      pads = Ints(n, "pads", {});
    }
    float value = 0;
    if (const auto* a = n.Find("value")) value = a->f;
    if (HasInput(n, 2)) {
      const OnnxTensor& v = ConstIn(n, 2, "constant_value");
      if (v.data_type != 1 || v.Count() != 1) Fail(n, "constant_value must be a float scalar");
      value = v.floats[0];
    }
    const size_t r = x.dims.size();
    if (pads.size() != 2 * r)
      Fail(n, "pads has " + std::to_string(pads.size()) + " values for rank " + std::to_string(r));
    std::vector<int64_t> pre(pads.begin(), pads.begin() + r), post(pads.begin() + r, pads.end());
    std::vector<int64_t> dims = x.dims;
    for (size_t i = 0; i < r; ++i) {
      if (pre[i] < 0 || post[i] < 0) Fail(n, "negative pads (cropping) are not supported");
      dims[i] += pre[i] + post[i];
    }
    if (x.nchw) {
      pre = {pre[0], pre[2], pre[3], pre[1]};
      post = {post[0], post[2], post[3], post[1]};
    }
    const uint32_t xv = x.value;
    const bool nchw = x.nchw;
    const uint32_t y = Define(n, dims, nchw);
    NhwcNode& p = Emit(n, OpKind::kPad, {xv}, y);
    p.pre.assign(pre.begin(), pre.end());
    p.post.assign(post.begin(), post.end());
    p.pad_value = value;
  }

  void Resize(const OnnxNode& n) {
    const Entry& x = FeatureMap(n);
    const std::string mode = Str(n, "mode", "nearest");
    if (mode != "linear") Fail(n, "mode '" + mode + "' is not supported (linear only)");
    const std::string ct = Str(n, "coordinate_transformation_mode", "half_pixel");
    ResizeMode rm;
    if (ct == "half_pixel")
      rm = ResizeMode::kHalfPixel;
    else if (ct == "asymmetric")
      rm = ResizeMode::kAsymmetric;
    else if (ct == "align_corners")
      rm = ResizeMode::kAlignCorners;
    else
      Fail(n, "coordinate_transformation_mode '" + ct + "' is not supported");
    if (Int(n, "exclude_outside", 0) != 0) Fail(n, "exclude_outside is not supported");
    int64_t oh = 0, ow = 0;
    if (HasInput(n, 3) && ConstIn(n, 3, "sizes").Count() > 0) {
      const OnnxTensor& s = ConstIn(n, 3, "sizes");
      if (s.ints.size() != 4) Fail(n, "sizes must hold 4 integers");
      if (s.ints[1] != x.dims[1] || (s.ints[0] != 1 && s.ints[0] != x.dims[0])) {
        Fail(n, "resizing the batch or channel axis is not supported");
      }
      oh = s.ints[2];
      ow = s.ints[3];
    } else if (HasInput(n, 2)) {
      const OnnxTensor& s = ConstIn(n, 2, "scales");
      if (s.data_type != 1 || s.floats.size() != 4 || s.floats[0] != 1 || s.floats[1] != 1) {
        Fail(n, "scales must be 4 floats with 1 for batch and channels");
      }
      oh = static_cast<int64_t>(std::floor(x.dims[2] * s.floats[2]));
      ow = static_cast<int64_t>(std::floor(x.dims[3] * s.floats[3]));
    } else {
      Fail(n, "neither sizes nor scales given");
    }
    const uint32_t xv = x.value;
    const uint32_t y = Define(n, {x.dims[0], x.dims[1], oh, ow}, true);
    NhwcNode& r = Emit(n, OpKind::kResize, {xv}, y);
    r.new_h = size_t(oh);
    r.new_w = size_t(ow);
    r.resize_mode = rm;
  }

  void Concat(const OnnxNode& n) {
    if (n.inputs.empty()) Fail(n, "no inputs");
    const Entry& first = ValueIn(n, 0);
    const int64_t rank = static_cast<int64_t>(first.dims.size());
    int64_t axis = Int(n, "axis", 1);
    if (axis < 0) axis += rank;
    if (axis < 0 || axis >= rank) Fail(n, "axis out of range");
    std::vector<int64_t> dims = first.dims;
    dims[axis] = 0;
    std::vector<uint32_t> ins;
    for (size_t i = 0; i < n.inputs.size(); ++i) {
      const Entry e = In(n, i);
      std::vector<int64_t> d = e.dims;
      uint32_t id;
      if (e.constant) {
        if (e.constant->dims.size() != static_cast<size_t>(rank))
          Fail(n, "constant input of another rank");
        id = ConstLike(n, *e.constant, first, &d);
      } else {
        if (e.nchw != first.nchw || e.dims.size() != first.dims.size())
          Fail(n, "inputs of different layouts");
        id = e.value;
      }
      for (int64_t k = 0; k < rank; ++k) {
        if (k != axis && d[k] != first.dims[k]) Fail(n, "inputs disagree outside the concat axis");
      }
      dims[axis] += d[axis];
      ins.push_back(id);
    }
    int phys = static_cast<int>(axis);
    if (first.nchw) phys = std::vector<int>{0, 3, 1, 2}[axis];
    if (phys != static_cast<int>(rank) - 1) {
      Fail(n, "only concatenation along channels (the innermost axis) is supported");
    }
    const bool nchw = first.nchw;
    const uint32_t y = Define(n, dims, nchw);
    Emit(n, OpKind::kConcat, ins, y).axis = phys;
  }

  void GlobalAvgPool(const OnnxNode& n, bool keep) {
    const Entry& x = FeatureMap(n);
    const uint32_t xv = x.value;
    const int64_t batch = x.dims[0], c = x.dims[1];
    if (keep) {
      const uint32_t y = Define(n, {batch, c, 1, 1}, true);
      Emit(n, OpKind::kGlobalAvgPool, {xv}, y);
      return;
    }
    // [N, C] in ONNX order = [N, 1, 1, C] physical: pool, then a reshape.
    const uint32_t pooled =
        out_.AddValue(n.outputs[0] + "/pooled", {size_t(batch), 1, 1, size_t(c)});
    Emit(n, OpKind::kGlobalAvgPool, {xv}, pooled);
    const uint32_t y = Define(n, {batch, c}, false);
    Emit(n, OpKind::kReshape, {pooled}, y);
  }

  void ReduceMean(const OnnxNode& n) {
    const Entry& x = ValueIn(n, 0);
    auto axes = Ints(n, "axes", {});
    for (auto& a : axes) a = a < 0 ? a + static_cast<int64_t>(x.dims.size()) : a;
    std::sort(axes.begin(), axes.end());
    if (!x.nchw || axes != std::vector<int64_t>{2, 3}) {
      Fail(n, "only the mean over H and W of a feature map is supported");
    }
    GlobalAvgPool(n, Int(n, "keepdims", 1) != 0);
  }

  void Transpose(const OnnxNode& n) {
    const Entry& x = ValueIn(n, 0);
    const auto perm = Ints(n, "perm", {});
    const std::vector<int64_t> to_nhwc{0, 2, 3, 1}, to_nchw{0, 3, 1, 2};
    if (x.dims.size() == 4 && x.nchw && perm == to_nhwc) {
      // The data already is NHWC: the result is the same memory in TF order.
      return Alias(n, x, {x.dims[0], x.dims[2], x.dims[3], x.dims[1]}, false);
    }
    if (x.dims.size() == 4 && !x.nchw && perm == to_nchw) {
      return Alias(n, x, {x.dims[0], x.dims[3], x.dims[1], x.dims[2]}, true);
    }
    Fail(n, "only the NCHW <-> NHWC transposes the converter emits are supported");
  }

  void Reshape(const OnnxNode& n) {
    const Entry& x = ValueIn(n, 0);
    const OnnxTensor& s = ConstIn(n, 1, "shape");
    if (s.data_type != 7) Fail(n, "shape must be int64");
    if (x.nchw && (x.dims[2] != 1 || x.dims[3] != 1)) {
      Fail(n, "reshaping an NCHW tensor with H or W > 1 needs a transpose first");
    }
    // Computed for the file's batch of 1; the batch must stay the leading dimension.
    std::vector<int64_t> in = x.dims;
    in[0] = 1;
    const int64_t total = std::accumulate(in.begin(), in.end(), int64_t{1}, std::multiplies<>());
    std::vector<int64_t> t = s.ints;
    int64_t known = 1, infer = -1;
    for (size_t i = 0; i < t.size(); ++i) {
      if (t[i] == 0) t[i] = i < in.size() ? in[i] : 0;
      if (t[i] == -1) {
        if (infer >= 0) Fail(n, "more than one -1 in the shape");
        infer = static_cast<int64_t>(i);
      } else {
        known *= t[i];
      }
    }
    if (infer >= 0 && known > 0) t[infer] = total / known;
    if (t.empty() ||
        std::accumulate(t.begin(), t.end(), int64_t{1}, std::multiplies<>()) != total) {
      Fail(n, "cannot reshape " + DimsText(in) + " to " + DimsText(s.ints));
    }
    if (t[0] != 1) Fail(n, "the reshape must keep the batch as its leading dimension");
    t[0] = x.dims[0];
    const uint32_t xv = x.value;
    const uint32_t y = Define(n, t, false);
    Emit(n, OpKind::kReshape, {xv}, y);
  }

  const OnnxGraph& g_;
  LowerOptions opt_;
  NhwcGraph out_;
  std::map<std::string, Entry> env_;
};

}  // namespace

NhwcGraph LowerToNhwc(const OnnxGraph& g, const LowerOptions& options) {
  return Lowerer(g, options).Run();
}

// --- Rewrites ------------------------------------------------------------------------------------

namespace {

int Producer(const NhwcGraph& g, uint32_t v) {
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    if (!g.nodes[n].dead && g.nodes[n].output == v) return static_cast<int>(n);
  }
  return -1;
}

// The single live consumer of v (node index), or -1 when v has zero or several consumers or
// is a graph output.
int SoleConsumer(const NhwcGraph& g, uint32_t v) {
  if (g.values[v].graph_output) return -1;
  const auto c = g.Consumers(v);
  return c.size() == 1 ? static_cast<int>(c[0].first) : -1;
}

bool IsStaticScalar(const NhwcGraph& g, uint32_t v, float* out) {
  if (!g.values[v].IsStatic() || g.values[v].Count() != 1) return false;
  *out = g.Data(v)[0];
  return true;
}

// The other input of a binary node when one input is `v`.
uint32_t Other(const NhwcNode& n, uint32_t v) {
  return n.inputs[0] == v ? n.inputs[1] : n.inputs[0];
}

// A static value usable as a per-output-channel vector for `channels` channels: all dims 1 but
// the last, which is 1 or `channels`. Returns the expanded vector.
bool PerChannel(const NhwcGraph& g, uint32_t v, size_t channels, std::vector<float>* out) {
  const NhwcValue& val = g.values[v];
  if (!val.IsStatic()) return false;
  for (size_t i = 0; i + 1 < val.shape.size(); ++i) {
    if (val.shape[i] != 1) return false;
  }
  const size_t last = val.shape.empty() ? 1 : val.shape.back();
  if (last != 1 && last != channels) return false;
  const auto& d = g.Data(v);
  out->resize(channels);
  for (size_t c = 0; c < channels; ++c) (*out)[c] = d[last == 1 ? 0 : c];
  return true;
}

bool IsConv(const NhwcNode& n) {
  return n.kind == OpKind::kConv || n.kind == OpKind::kDepthwiseConv;
}
bool Unclamped(const NhwcNode& n) {
  return std::isinf(n.out_min) && std::isinf(n.out_max) && n.out_min < 0 && n.out_max > 0;
}
size_t OutChannels(const NhwcGraph& g, const NhwcNode& n) {
  return g.values[n.output].shape.back();
}

// Multiplies output channel o of a convolution's filter by s[o].
void ScaleFilterOut(NhwcGraph* g, const NhwcNode& n, const std::vector<float>& s) {
  auto& f = g->Data(n.inputs[1]);
  const size_t cout = s.size();
  if (n.kind == OpKind::kConv) {
    const size_t per = f.size() / cout;  // [O, kh, kw, I]
    for (size_t o = 0; o < cout; ++o)
      for (size_t i = 0; i < per; ++i) f[o * per + i] *= s[o];
  } else {  // [1, kh, kw, C*M]
    for (size_t i = 0; i < f.size(); ++i) f[i] *= s[i % cout];
  }
}

// x*c * relu6(x+3) (any operand order) -> HardSwish(x) [* 6c].
bool FuseHardSwish(NhwcGraph* g) {
  bool changed = false;
  for (size_t m2 = 0; m2 < g->nodes.size(); ++m2) {
    NhwcNode& mul2 = g->nodes[m2];
    if (mul2.dead || mul2.kind != OpKind::kMul || !Unclamped(mul2)) continue;
    for (int order = 0; order < 2; ++order) {
      const uint32_t p = mul2.inputs[order], q = mul2.inputs[1 - order];
      const int k = Producer(*g, q), m1 = Producer(*g, p);
      if (k < 0 || m1 < 0) continue;
      const NhwcNode& clamp = g->nodes[k];
      const NhwcNode& mul1 = g->nodes[m1];
      if (clamp.kind != OpKind::kClamp || clamp.out_min != 0.f || clamp.out_max != 6.f) continue;
      if (mul1.kind != OpKind::kMul || !Unclamped(mul1)) continue;
      const int a = Producer(*g, clamp.inputs[0]);
      if (a < 0) continue;
      const NhwcNode& add = g->nodes[a];
      if (add.kind != OpKind::kAdd || !Unclamped(add)) continue;
      float three = 0, c = 0;
      const uint32_t x = add.inputs[0];
      if (!IsStaticScalar(*g, add.inputs[1], &three) || three != 3.f) continue;
      if (!((mul1.inputs[0] == x && IsStaticScalar(*g, mul1.inputs[1], &c)) ||
            (mul1.inputs[1] == x && IsStaticScalar(*g, mul1.inputs[0], &c)))) {
        continue;
      }
      if (!(c > 0)) continue;
      if (SoleConsumer(*g, mul1.output) != static_cast<int>(m2) ||
          SoleConsumer(*g, clamp.output) != static_cast<int>(m2) ||
          SoleConsumer(*g, add.output) != k) {
        continue;
      }
      const uint32_t y = mul2.output;
      const float scale = 6.f * c;
      NhwcNode& hs = g->nodes[a];  // the Add's slot: after x, before every use of y
      hs.kind = OpKind::kHardSwish;
      hs.inputs = {x};
      if (scale == 1.f) {
        hs.output = y;
        mul2.dead = true;
      } else {
        hs.output = g->AddValue(g->values[y].name + "/hard_swish", g->values[y].shape);
        const uint32_t s = g->AddStatic(g->values[y].name + "/scale", {1}, {scale});
        mul2.inputs = {hs.output, s};
      }
      g->nodes[k].dead = true;
      g->nodes[m1].dead = true;
      changed = true;
      break;
    }
  }
  return changed;
}

// Zero Pad over H, W whose consumers are all convolutions -> their padding.
bool FusePadIntoConv(NhwcGraph* g) {
  bool changed = false;
  for (auto& pad : g->nodes) {
    if (pad.dead || pad.kind != OpKind::kPad || pad.pad_value != 0.f || pad.pre.size() != 4)
      continue;
    if (pad.pre[0] || pad.post[0] || pad.pre[3] || pad.post[3]) continue;
    if (g->values[pad.output].graph_output) continue;
    const auto consumers = g->Consumers(pad.output);
    bool ok = !consumers.empty();
    for (const auto& [n, slot] : consumers) ok = ok && IsConv(g->nodes[n]) && slot == 0;
    if (!ok) continue;
    for (const auto& [n, slot] : consumers) {
      NhwcNode& c = g->nodes[n];
      c.pad_top += uint32_t(pad.pre[1]);
      c.pad_bottom += uint32_t(pad.post[1]);
      c.pad_left += uint32_t(pad.pre[2]);
      c.pad_right += uint32_t(pad.post[2]);
      c.inputs[0] = pad.inputs[0];
    }
    pad.dead = true;
    changed = true;
  }
  return changed;
}

// Conv -> Add(per-channel constant) folds into the bias; Conv -> Mul(per-channel constant) into
// weights and bias; {Conv, Add, Mul, pools} -> Clamp into the output range.
bool FoldIntoProducers(NhwcGraph* g) {
  bool changed = false;
  for (size_t i = 0; i < g->nodes.size(); ++i) {
    NhwcNode& p = g->nodes[i];
    if (p.dead) continue;
    const int ci = SoleConsumer(*g, p.output);
    if (ci < 0) continue;
    NhwcNode& c = g->nodes[ci];
    const bool clampable = IsConv(p) || p.kind == OpKind::kAdd || p.kind == OpKind::kMul ||
                           p.kind == OpKind::kGlobalAvgPool || p.kind == OpKind::kMaxPool;
    if (c.kind == OpKind::kClamp && clampable) {
      const float lo = std::max(p.out_min, c.out_min), hi = std::min(p.out_max, c.out_max);
      if (!(lo <= hi)) continue;
      p.out_min = lo;
      p.out_max = hi;
      p.output = c.output;
      c.dead = true;
      changed = true;
      continue;
    }
    if (!IsConv(p) || (c.kind != OpKind::kAdd && c.kind != OpKind::kMul) || !Unclamped(c)) continue;
    const uint32_t other = Other(c, p.output);
    if (other == p.output) continue;  // x + x
    std::vector<float> s;
    const size_t cout = OutChannels(*g, p);
    if (!PerChannel(*g, other, cout, &s)) continue;
    auto& bias = g->Data(p.inputs[2]);
    if (c.kind == OpKind::kAdd) {
      if (!Unclamped(p)) continue;
      for (size_t o = 0; o < cout; ++o) bias[o] += s[o];
    } else {
      const bool uniform = std::all_of(s.begin(), s.end(), [&](float v) { return v == s[0]; });
      if (!Unclamped(p)) {
        if (!(uniform && s[0] > 0)) continue;  // a clamp commutes only with a positive scale
        p.out_min *= s[0];
        p.out_max *= s[0];
      }
      ScaleFilterOut(g, p, s);
      for (size_t o = 0; o < cout; ++o) bias[o] *= s[o];
    }
    p.output = c.output;
    c.dead = true;
    changed = true;
  }
  return changed;
}

// Mul(x, scalar) whose consumers are all convolutions -> scaled convolution weights.
bool FoldScaleIntoConsumers(NhwcGraph* g) {
  bool changed = false;
  for (auto& m : g->nodes) {
    if (m.dead || m.kind != OpKind::kMul || !Unclamped(m)) continue;
    float s = 0;
    uint32_t x;
    if (IsStaticScalar(*g, m.inputs[1], &s))
      x = m.inputs[0];
    else if (IsStaticScalar(*g, m.inputs[0], &s))
      x = m.inputs[1];
    else
      continue;
    if (g->values[x].IsStatic() || g->values[m.output].graph_output) continue;
    const auto consumers = g->Consumers(m.output);
    bool ok = !consumers.empty();
    for (const auto& [n, slot] : consumers) ok = ok && IsConv(g->nodes[n]) && slot == 0;
    if (!ok) continue;
    for (const auto& [n, slot] : consumers) {
      NhwcNode& c = g->nodes[n];
      for (float& w : g->Data(c.inputs[1])) w *= s;
      c.inputs[0] = x;
    }
    m.dead = true;
    changed = true;
  }
  return changed;
}

}  // namespace

void RemoveUnused(NhwcGraph* g) {
  bool changed = true;
  while (changed) {
    changed = false;
    std::vector<bool> used(g->values.size(), false);
    for (const auto& n : g->nodes) {
      if (n.dead) continue;
      for (uint32_t v : n.inputs) used[v] = true;
    }
    for (auto& n : g->nodes) {
      if (!n.dead && !used[n.output] && !g->values[n.output].graph_output) {
        n.dead = true;
        changed = true;
      }
    }
  }
}

void Optimize(NhwcGraph* g) {
  while (FuseHardSwish(g)) {
  }
  bool changed = true;
  while (changed) {
    changed = FusePadIntoConv(g);
    changed = FoldScaleIntoConsumers(g) || changed;
    changed = FoldIntoProducers(g) || changed;
  }
  RemoveUnused(g);
}

void EliminateConcat(NhwcGraph* g, ConcatMode mode) {
  if (mode == ConcatMode::kSegments) return;
  std::vector<NhwcNode> out;
  out.reserve(g->nodes.size());
  for (auto& node : g->nodes) {
    if (node.dead || node.kind != OpKind::kConcat) {
      out.push_back(std::move(node));
      continue;
    }
    // y = sum_i Pad(x_i, channels before = offset_i, after = C - offset_i - c_i).
    const std::vector<size_t> shape = g->values[node.output].shape;
    const size_t rank = shape.size(), total = shape.back();
    size_t offset = 0;
    uint32_t sum = kNoValue;
    for (size_t i = 0; i < node.inputs.size(); ++i) {
      const uint32_t x = node.inputs[i];
      const size_t ci = g->values[x].shape.back();
      uint32_t padded;
      if (g->values[x].IsStatic()) {
        // A constant piece: pad it here.
        const auto& d = g->Data(x);
        std::vector<float> p(g->values[node.output].Count(), 0.f);
        for (size_t px = 0; px < d.size() / ci; ++px)
          std::copy(d.begin() + px * ci, d.begin() + (px + 1) * ci,
                    p.begin() + px * total + offset);
        padded = g->AddStatic(g->values[node.output].name + "/piece" + std::to_string(i), shape,
                              std::move(p));
      } else {
        padded = g->AddValue(g->values[node.output].name + "/piece" + std::to_string(i), shape);
        NhwcNode pad;
        pad.kind = OpKind::kPad;
        pad.name = node.name + "/pad" + std::to_string(i);
        pad.inputs = {x};
        pad.output = padded;
        pad.pre.assign(rank, 0);
        pad.post.assign(rank, 0);
        pad.pre[rank - 1] = offset;
        pad.post[rank - 1] = total - offset - ci;
        out.push_back(std::move(pad));
      }
      offset += ci;
      if (sum == kNoValue) {
        sum = padded;
        continue;
      }
      const bool last = i + 1 == node.inputs.size();
      const uint32_t y =
          last ? node.output : g->AddValue(node.name + "/sum" + std::to_string(i), shape);
      NhwcNode add;
      add.kind = OpKind::kAdd;
      add.name = node.name + "/add" + std::to_string(i);
      add.inputs = {sum, padded};
      add.output = y;
      out.push_back(std::move(add));
      sum = y;
    }
    if (node.inputs.size() == 1) {
      throw core::Error(g->path + ": node '" + node.name +
                        "': Concat of one input is not supported");
    }
  }
  g->nodes = std::move(out);
}

}  // namespace p2cws::nn
