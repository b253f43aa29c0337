// Per layer: our kernels (nn/pointwise.h, nn/depthwise.h; the set P2CWS_NN_ISA selects, default
// the CPU's best) against XNNPACK's for the
// same layer, on the 1x1 and depthwise convolutions of a converted model (shapes, pads, clamps
// from the graph; random inputs). Prints a table and totals; asserts nothing.
//
//   bench_kernels MODEL.onnx [--cold]
//
// Warm (default): the same input again and again, as a layer whose input is still in cache.
// --cold: 64 MiB written between runs, so inputs, weights and outputs come from memory.
// Per layer: the median of 15 runs (warm: each the mean of enough repetitions for ~50 ms).
#include <pthreadpool.h>
#include <xnnpack.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.h"
#include "nn/depthwise.h"
#include "nn/isa.h"
#include "nn/nhwc_graph.h"
#include "nn/onnx_graph.h"
#include "nn/pointwise.h"

namespace {
using namespace p2cws;

double NowUs() {
  return std::chrono::duration<double, std::micro>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct AlignedFloats {
  explicit AlignedFloats(size_t n)
      : p(static_cast<float*>(std::aligned_alloc(64, ((n + 64) * 4 + 63) / 64 * 64))) {
    if (!p) throw core::Error("bench_kernels: out of memory");
    for (size_t i = 0; i < n + 64; ++i)
      p[i] = static_cast<float>((i * 2654435761u) % 2001) / 1000.f - 1.f;
  }
  ~AlignedFloats() { std::free(p); }
  AlignedFloats(const AlignedFloats&) = delete;
  AlignedFloats& operator=(const AlignedFloats&) = delete;
  float* p;
};

std::vector<char> g_junk(64u << 20);
void Flush() {
  for (size_t i = 0; i < g_junk.size(); i += 64) g_junk[i] = static_cast<char>(g_junk[i] + 1);
}

template <typename F>
double Median(F&& run, bool cold, double work) {
  const int reps = cold ? 1 : std::max(3, static_cast<int>(5e7 / std::max(work, 1.0)));
  std::vector<double> t;
  run();  // warm-up
  for (int r = 0; r < 15; ++r) {
    if (cold) Flush();
    const double t0 = NowUs();
    for (int i = 0; i < reps; ++i) run();
    t.push_back((NowUs() - t0) / reps);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

int Run(const std::string& path, bool cold) {
  if (xnn_initialize(nullptr) != xnn_status_success)
    throw core::Error("XNNPACK does not initialise");
  const nn::Isa isa = nn::SelectedIsa();
  if (isa == nn::Isa::kBaseline)
    throw core::Error("kernel set baseline: no kernels of ours to measure (" + nn::DescribeIsas() +
                      ")");
  nn::NhwcGraph g = nn::LowerToNhwc(nn::ReadOnnx(path), {});
  nn::Optimize(&g);
  nn::RemoveUnused(&g);
  std::printf(
      "%s, %s\n\n| layer | shape (out) | XNNPACK us | ours us | ours / XNNPACK |\n"
      "|---|---|---|---|---|\n",
      (path + ", ours: " + nn::IsaName(isa)).c_str(), cold ? "cold caches" : "warm caches");
  double sum[2][2] = {{0, 0}, {0, 0}};  // [pointwise, depthwise][xnnpack, ours]
  for (const nn::NhwcNode& n : g.nodes) {
    if (n.dead) continue;
    const auto& in = g.values[n.inputs[0]].shape;
    const auto& out = g.values[n.output].shape;
    const bool pw = nn::PointwiseKernelsTake(n);
    const bool dw = nn::DepthwiseKernelsTake(g, n);
    const nn::DepthwiseShape ds = dw ? nn::DepthwiseShapeOf(g, n) : nn::DepthwiseShape{};
    if (!pw && !dw) continue;
    const size_t cin = in[3], cout = out[3];
    AlignedFloats x(in[1] * in[2] * cin), y(out[1] * out[2] * cout), y2(out[1] * out[2] * cout);
    const float* w = g.Data(n.inputs[1]).data();
    const float* b = g.Data(n.inputs[2]).data();
    xnn_operator_t op = nullptr;
    const uint32_t groups = dw ? static_cast<uint32_t>(cin) : 1;
    if (xnn_create_convolution2d_nhwc_f32(
            n.pad_top, n.pad_right, n.pad_bottom, n.pad_left, n.kernel_h, n.kernel_w, n.stride_h,
            n.stride_w, 1, 1, groups, dw ? 1 : cin, dw ? 1 : cout, cin, cout, w, b, n.out_min,
            n.out_max, dw ? XNN_FLAG_DEPTHWISE_CONVOLUTION : 0, &op) != xnn_status_success ||
        xnn_setup_convolution2d_nhwc_f32(op, 1, in[1], in[2], x.p, y.p, nullptr) !=
            xnn_status_success) {
      throw core::Error("XNNPACK rejects layer " + n.name);
    }
    const double work =
        static_cast<double>(out[1] * out[2] * cout) * n.kernel_h * n.kernel_w * (dw ? 1 : cin);
    const double t_x = Median([&] { xnn_run_operator(op, nullptr); }, cold, work);
    double t_o = 0;
    std::string tag;
    if (pw) {
      const nn::PointwiseWeights k(w, b, cout, cin, isa);
      t_o = Median([&] { k.Run(x.p, nullptr, y2.p, 0, out[1] * out[2], n.out_min, n.out_max); },
                   cold, work);
      tag = "1x1 " + std::to_string(cin) + "->" + std::to_string(cout);
    } else {
      const nn::DepthwiseWeights k(w, b, ds, isa);
      AlignedFloats strip(k.StripFloats());
      t_o = Median([&] { k.Run(x.p, y2.p, 0, out[1], n.out_min, n.out_max, strip.p); }, cold, work);
      tag = "dw " + std::to_string(n.kernel_h) + "x" + std::to_string(n.kernel_w) + " s" +
            std::to_string(n.stride_h) +
            (nn::DepthwiseWeights::Preferred(ds) ? "" : " (XNNPACK's)");
    }
    xnn_run_operator(op, nullptr);
    const bool same = std::memcmp(y.p, y2.p, out[1] * out[2] * cout * sizeof(float)) == 0;
    xnn_delete_operator(op);
    const int kind = pw ? 0 : 1;
    sum[kind][0] += t_x;
    // What the backend runs: a depthwise layer outside Preferred() stays on XNNPACK's kernel.
    sum[kind][1] += pw || nn::DepthwiseWeights::Preferred(ds) ? t_o : t_x;
    std::printf("| %s | %zux%zux%zu | %.1f | %.1f | %.2f%s |\n", tag.c_str(), out[1], out[2], cout,
                t_x, t_o, t_o / t_x, same ? "" : " (outputs differ!)");
  }
  std::printf("\n1x1 total: XNNPACK %.0f us, ours %.0f us (%.2f)\n", sum[0][0], sum[0][1],
              sum[0][1] / std::max(sum[0][0], 1e-9));
  std::printf("depthwise total: XNNPACK %.0f us, the backend's choice %.0f us (%.2f)\n", sum[1][0],
              sum[1][1], sum[1][1] / std::max(sum[1][0], 1e-9));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 2 || argc > 3 || (argc == 3 && std::string(argv[2]) != "--cold")) {
      std::fprintf(stderr, "usage: bench_kernels MODEL.onnx [--cold]\n");
      return 2;
    }
    return Run(argv[1], argc == 3);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_kernels: %s\n", e.what());
    return 1;
  }
}
