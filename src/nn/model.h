// nn::Model — one network from a converted ONNX file, run by a selectable inference backend.
//
// Backends:
//   xnnpack — XNNPACK (Debian 12 libxnnpack, snapshot 2022-02-16) subgraph runtime, built from
//             the ONNX file by nn::LowerToNhwc + Optimize (nn/nhwc_graph.h). Threads: a
//             pthreadpool of `num_threads` created at Load; 0 or 1 runs on the caller's thread
//             (the default: pthreadpool's parallel-for stalls for up to a second when the cores
//             are oversubscribed, docs/PERFORMANCE.md, so more threads only on a quiet machine).
//   opencv  — OpenCV 4.6 DNN (DNN_BACKEND_OPENCV, CPU), the reference. Threads: cv::setNumThreads
//             at Load when num_threads > 0 (process-wide: OpenCV has one pool); 0 leaves
//             OpenCV's default (all cores).
// Inputs:  Input() is a float buffer [batch, H, W, C] (NHWC: an image's natural order) whatever
//          the file's NCHW input; fill it (e.g. SetInputFromImage) and call Run().
// Outputs: Output(i) points at batch x the file's i-th output, in the file's element order
//          (converted models keep TF.js order, so 4-D outputs are NHWC), valid until the next
//          Run(). Nothing is allocated per Run() on the xnnpack backend.
// Errors:  Load throws core::Error naming the file (missing, corrupt, an operator or layout the
//          backend cannot run). Run throws core::Error only if the backend fails (xnnpack status).
// Threads: a Model is used by one thread at a time (Input/Run/Output share its buffers); models
//          are independent of each other (the opencv backend shares OpenCV's process-wide pool).
// Example:
//   nn::ModelOptions o;  o.backend = nn::Backend::kXnnpack;  o.num_threads = 2;
//   auto m = nn::Model::Load("models/cache/blazepose-full.onnx", o);
//   nn::SetInputFromImage(crop_bgr, /*scale=*/1 / 255.f, /*swap_rb=*/true, m->Input());
//   m->Run();
//   const float* ld_3d = m->Output(m->FindOutput("ld_3d"));
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nn/isa.h"
#include "nn/nhwc_graph.h"

namespace p2cws::nn {

enum class Backend { kXnnpack, kOpenCv };
// "xnnpack" | "opencv"; anything else throws core::Error naming `where`.
Backend ParseBackend(const std::string& name, const std::string& where);
const char* BackendName(Backend backend);

struct ModelOptions {
  Backend backend = Backend::kXnnpack;
  int num_threads = 0;  // >= 0; 0 = the backend's default (xnnpack: 1, opencv: OpenCV's)
  int batch = 1;        // images per Run(); the opencv backend runs them one by one
  // xnnpack: how CenterNet's channel concatenations are run (nn/nhwc_graph.h); the two measured
  // equal within noise, kSegments never materialises padded copies (docs/PERFORMANCE.md).
  ConcatMode concat = ConcatMode::kSegments;
  bool optimize = true;  // xnnpack: the rewrites of nn::Optimize (off: for tests and profiling)
  // xnnpack: 1x1 convolutions (and the residual Adds they feed) by our kernels (nn/pointwise.h)
  // for the kernel set `isa`; off, or with baseline: by XNNPACK's.
  bool own_pointwise = true;
  // xnnpack: depthwise convolutions by our kernels (nn/depthwise.h) where they are faster
  // (DepthwiseWeights::Preferred).
  bool own_depthwise = true;
  // xnnpack: our kernel set (nn/isa.h); empty: SelectedIsa() (P2CWS_NN_ISA, else the CPU's
  // best). One above the CPU's throws core::Error at Load.
  std::optional<Isa> isa;
};

class Model {
 public:
  static std::unique_ptr<Model> Load(const std::string& onnx_path, const ModelOptions& options);
  virtual ~Model() = default;

  virtual float* Input() = 0;
  virtual void Run() = 0;
  virtual const float* Output(int index) const = 0;

  int Batch() const { return batch_; }
  int InputHeight() const { return in_h_; }
  int InputWidth() const { return in_w_; }
  int InputChannels() const { return in_c_; }
  size_t InputCount() const { return static_cast<size_t>(batch_) * in_h_ * in_w_ * in_c_; }
  int NumOutputs() const { return static_cast<int>(output_names_.size()); }
  const std::string& OutputName(int index) const { return output_names_.at(index); }
  // Dimensions of output `index` for the whole batch (leading dimension = Batch()).
  const std::vector<int64_t>& OutputDims(int index) const { return output_dims_.at(index); }
  size_t OutputCount(int index) const;            // floats for the whole batch
  int FindOutput(const std::string& name) const;  // -1 when absent
  Backend GetBackend() const { return backend_; }
  // How many 1x1 convolutions run on nn/pointwise.h's kernels (xnnpack, own_pointwise, a set
  // other than baseline); and how many of them carry a fused residual Add.
  virtual int PointwiseSteps() const { return 0; }
  virtual int FusedAdds() const { return 0; }
  // How many depthwise convolutions run on nn/depthwise.h's kernels.
  virtual int DepthwiseSteps() const { return 0; }
  // The kernel set our steps run (baseline when none of ours run, and for opencv).
  virtual Isa KernelIsa() const { return Isa::kBaseline; }
  const std::string& Path() const { return path_; }

 protected:
  Model() = default;
  std::string path_;
  Backend backend_ = Backend::kXnnpack;
  int batch_ = 1, in_h_ = 0, in_w_ = 0, in_c_ = 0;
  std::vector<std::string> output_names_;
  std::vector<std::vector<int64_t>> output_dims_;
};

// --- Choosing the backend from configuration
// ------------------------------------------------------

// The models manifest (models/manifest): P2CWS_MANIFEST, default <repo>/models/manifest.
std::string ManifestPath();
// The `backend` the manifest records for the model whose `onnx` file name is the base name of
// `onnx_path`; empty when the manifest or the entry is absent. Throws core::Error for a manifest
// that does not parse or an unknown backend name in it.
std::string ManifestBackend(const std::string& onnx_path);

// Loads with a configured backend name: "xnnpack" | "opencv" | "auto". "auto" is the manifest's
// default for that file; for a file the manifest does not list, xnnpack, or opencv when the
// xnnpack backend cannot run the graph (logged). `where` names the config key in messages.
std::unique_ptr<Model> LoadConfigured(const std::string& onnx_path, const std::string& backend,
                                      ModelOptions options, const std::string& where);

// Writes an 8-bit 3-channel image (exactly InputHeight x InputWidth) into one batch slot of an
// NHWC float input: value = pixel * scale, channels reversed when swap_rb (BGR -> RGB).
// Throws core::Error for another size or type.
void SetInputFromImage(const cv::Mat& image_u8c3, float scale, bool swap_rb, float* dst_hwc,
                       int height, int width);

}  // namespace p2cws::nn
