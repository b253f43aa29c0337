// NhwcGraph — an ONNX graph from tools/tfjs2onnx.py lowered to channels-last (NHWC) operators
// with weights in XNNPACK's layouts, plus the rewrites that XNNPACK (2022-02-16 snapshot) needs
// or profits from. Backend-neutral: the XNNPACK backend (nn/model.cpp) turns it into subgraphs;
// tests inspect it directly.
//
// Lowering (LowerToNhwc): every 4-D ONNX tensor (NCHW) is stored NHWC; a Transpose that only
// moves between the two orders (what the converter emits before a Reshape and at each 4-D output)
// becomes an alias, any other Transpose is refused. Conv weights OIHW -> OHWI (group 1 and
// grouped) or [1, kh, kw, C*M] (depthwise: group == input channels); the ONNX pads
// [top, left, bottom, right] are kept, so TF's asymmetric SAME padding survives exactly. Add/Mul
// constants are right-aligned to the tensor's ONNX rank and permuted like it. Clip (attribute or
// opset-11 input form) and Relu become Clamp; GlobalAveragePool and ReduceMean over H, W become a
// global average pool; Resize (linear, sizes or scales) keeps the coordinate mode (half_pixel,
// asymmetric = TF's legacy mode, align_corners).
//
// Rewrites (Optimize), each exact in real arithmetic (float rounding may differ by ~1 ulp):
//   * x * c * relu6(x + 3) with scalar c (MobileNetV3's hard-swish, c = 1/6 stored as float16
//     0.1666259765625) -> HardSwish(x) [* 6c, folded into the consuming convolutions' weights, or
//     a Mul when a consumer is not a convolution];
//   * zero Pad over H, W in front of convolutions -> the convolutions' own padding;
//   * Add of a per-channel constant after a convolution -> its bias; Clamp after a convolution,
//     add, multiply or pooling -> that operator's output range; Mul by a per-channel constant
//     after a convolution -> its weights and bias (a clamped convolution only for positive
//     scalars).
// Concat (ConcatMode): XNNPACK 2022-02-16 has no Concatenate node, so
//   * kPadAdd: Concat(a, b, ...) = Pad(a, channels after) + Pad(b, channels before) + ...
//     (exact: x + 0 = x), one subgraph;
//   * kSegments: the Concat nodes stay; the backend cuts the graph there into subgraphs joined by
//     strided channel copies (see nn/model.cpp).
// Errors: core::Error naming the ONNX file, the node and why (unsupported op or attribute, a
//         layout the lowering cannot express, shapes that disagree with the declared outputs).
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "nn/onnx_graph.h"

namespace p2cws::nn {

enum class OpKind {
  kConv,           // inputs: x, filter [O, kh, kw, I/groups], bias [O] (or none)
  kDepthwiseConv,  // inputs: x, filter [1, kh, kw, C*M], bias [C*M] (or none)
  kClamp,
  kAdd,  // broadcasting, same rank
  kMul,
  kSigmoid,
  kHardSwish,
  kMaxPool,
  kPad,            // constant pad, pre/post per physical dim
  kResize,         // bilinear
  kGlobalAvgPool,  // [N, H, W, C] -> [N, 1, 1, C]
  kReshape,
  kConcat,  // physical axis `axis`; only before EliminateConcat / for kSegments
};
const char* OpKindName(OpKind kind);

enum class ResizeMode { kHalfPixel, kAsymmetric, kAlignCorners };
enum class ConcatMode { kPadAdd, kSegments };

constexpr uint32_t kNoValue = 0xffffffffu;

struct NhwcValue {
  std::string name;
  std::vector<size_t> shape;  // physical dims: NHWC for 4-D feature maps
  int blob = -1;              // static tensor (weights, constants): index into NhwcGraph::blobs
  bool graph_input = false;
  bool graph_output = false;
  size_t Count() const;
  bool IsStatic() const { return blob >= 0; }
};

struct NhwcNode {
  OpKind kind = OpKind::kClamp;
  std::string name;  // the ONNX node it came from (messages, profiling)
  std::vector<uint32_t> inputs;
  uint32_t output = kNoValue;
  bool dead = false;
  float out_min = -std::numeric_limits<float>::infinity();
  float out_max = std::numeric_limits<float>::infinity();
  // Conv, DepthwiseConv, MaxPool.
  uint32_t pad_top = 0, pad_right = 0, pad_bottom = 0, pad_left = 0;
  uint32_t kernel_h = 1, kernel_w = 1, stride_h = 1, stride_w = 1, dilation_h = 1, dilation_w = 1;
  uint32_t groups = 1;
  size_t group_in = 0, group_out = 0;  // Conv
  uint32_t depth_multiplier = 1;       // DepthwiseConv
  size_t channels = 0;                 // DepthwiseConv input channels
  // Pad.
  std::vector<size_t> pre, post;
  float pad_value = 0;
  // Resize.
  size_t new_h = 0, new_w = 0;
  ResizeMode resize_mode = ResizeMode::kHalfPixel;
  // Reshape: the output value's shape. Concat: physical axis.
  int axis = 0;
};

struct NhwcGraph {
  std::string path;  // the ONNX file (messages)
  std::vector<NhwcValue> values;
  std::vector<NhwcNode> nodes;  // topological order; dead nodes are skipped
  uint32_t input = kNoValue;
  std::vector<uint32_t> outputs;  // in the ONNX graph's output order
  std::vector<std::string> output_names;
  std::vector<std::vector<int64_t>> output_onnx_dims;  // batch first, TF element order
  std::deque<std::vector<float>> blobs;                // storage of static values

  std::vector<float>& Data(uint32_t v) { return blobs.at(static_cast<size_t>(values.at(v).blob)); }
  const std::vector<float>& Data(uint32_t v) const {
    return blobs.at(static_cast<size_t>(values.at(v).blob));
  }

  uint32_t AddValue(const std::string& name, std::vector<size_t> shape);
  uint32_t AddStatic(const std::string& name, std::vector<size_t> shape, std::vector<float> data);
  // Consumers of value v among live nodes: (node index, input slot).
  std::vector<std::pair<size_t, size_t>> Consumers(uint32_t v) const;
  size_t LiveNodes() const;
  size_t CountLive(OpKind kind) const;
};

struct LowerOptions {
  int batch = 1;  // images per run: the file's batch dimension (1) becomes this
};

NhwcGraph LowerToNhwc(const OnnxGraph& g, const LowerOptions& options);
// The rewrites listed above, to a fixed point, then RemoveUnused; dead nodes are marked, not
// erased.
void Optimize(NhwcGraph* g);
// Marks nodes dead whose results reach no graph output (XNNPACK gives such values no memory).
void RemoveUnused(NhwcGraph* g);
// kPadAdd: replaces every Concat by Pads and Adds. kSegments: leaves them.
void EliminateConcat(NhwcGraph* g, ConcatMode mode);

}  // namespace p2cws::nn
