// Checks a converted ONNX model against the TF.js reference fixtures, through OpenCV DNN or the
// project's XNNPACK backend (src/nn).
//
//   check_onnx --model NAME --onnx FILE.onnx --fixtures DIR --size W H --scale S
//              --seed SEED [--png FILE.png] --outputs NAME1,NAME2,... [--rtol R] [--atol A]
//              [--backend opencv|xnnpack]
//
// For each input (the xorshift32 image from SEED, and the PNG if given), it builds the blob the way
// the service will (uint8 RGB HWC -> cv::dnn::blobFromImage(img, S) -> float NCHW, no swap, no
// mean), runs the net, and compares every output with each fixture DIR/NAME.INPUT.OUTPUT[.SEL].f32,
// where SEL is cN (channel N of the last axis) or sN (every N-th element of the flat tensor).
// An element passes when |onnx - tfjs| <= atol + rtol * max|tfjs| (max over that fixture).
// Prints per fixture: max abs error, max_rel = max abs error / max|tfjs|, and elem_rel = the
// largest |onnx - tfjs| / max(|tfjs|, 1% of max|tfjs|); exit 1 on any failure.
// --backend opencv (default) runs cv::dnn directly; xnnpack runs p2cws::nn::Model (the service's
// own path: NHWC input, same values). Build: tools/build_check_onnx.sh OUT (g++, libopencv-dev,
// libxnnpack-dev, libpthreadpool-dev).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "nn/model.h"

namespace {

struct Tensor {
  std::vector<int> dims;
  std::vector<float> data;
};

// Fixture format (tests/fixtures/models/README.md): "P2CWSF32", uint32 ndims, uint32 dims[],
// float32 data, all little-endian.
Tensor ReadF32(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open fixture " + path);
  char magic[8];
  f.read(magic, 8);
  if (!f || std::memcmp(magic, "P2CWSF32", 8) != 0) {
    throw std::runtime_error(path + ": not a P2CWSF32 fixture");
  }
  uint32_t ndims = 0;
  f.read(reinterpret_cast<char*>(&ndims), 4);
  if (!f || ndims == 0 || ndims > 8) throw std::runtime_error(path + ": bad ndims");
  Tensor t;
  size_t total = 1;
  for (uint32_t i = 0; i < ndims; ++i) {
    uint32_t d = 0;
    f.read(reinterpret_cast<char*>(&d), 4);
    t.dims.push_back(static_cast<int>(d));
    total *= d;
  }
  t.data.resize(total);
  f.read(reinterpret_cast<char*>(t.data.data()), static_cast<std::streamsize>(4 * total));
  if (!f) throw std::runtime_error(path + ": truncated data");
  return t;
}

// The fixture PRNG: xorshift32 (13, 17, 5), one byte per step = top 8 bits of the new state.
std::vector<uint8_t> Xorshift32Bytes(uint32_t seed, size_t count) {
  if (seed == 0) throw std::runtime_error("xorshift32 seed must be non-zero");
  std::vector<uint8_t> out(count);
  uint32_t x = seed;
  for (size_t i = 0; i < count; ++i) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    out[i] = static_cast<uint8_t>(x >> 24);
  }
  return out;
}

struct Stats {
  double max_abs = 0, ref_max = 0, max_rel_elem = 0;
  size_t failures = 0, count = 0;
};

Stats Compare(const std::vector<float>& got, const std::vector<float>& want, double rtol,
              double atol) {
  Stats s;
  s.count = want.size();
  for (float v : want) s.ref_max = std::max(s.ref_max, static_cast<double>(std::fabs(v)));
  const double bound = atol + rtol * s.ref_max;
  for (size_t i = 0; i < want.size(); ++i) {
    const double d = std::fabs(static_cast<double>(got[i]) - want[i]);
    if (!(d <= bound)) ++s.failures;  // NaN fails too
    s.max_abs = std::max(s.max_abs, d);
    // Element-wise relative error, with values under 1% of the range treated as 1% of it.
    const double floor = std::max(std::fabs(static_cast<double>(want[i])), 0.01 * s.ref_max);
    if (floor > 0) s.max_rel_elem = std::max(s.max_rel_elem, d / floor);
  }
  return s;
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::vector<std::string>> a;
  for (int i = 1; i < argc; ++i) {
    std::string key = argv[i];
    if (key.rfind("--", 0) != 0) {
      std::fprintf(stderr, "check_onnx: unexpected argument '%s'\n", key.c_str());
      return 2;
    }
    const int n = key == "--size" ? 2 : 1;
    if (i + n >= argc) {
      std::fprintf(stderr, "check_onnx: %s needs %d value(s)\n", key.c_str(), n);
      return 2;
    }
    for (int k = 0; k < n; ++k) a[key.substr(2)].push_back(argv[++i]);
  }
  for (const char* need : {"model", "onnx", "fixtures", "size", "scale", "seed", "outputs"}) {
    if (!a.count(need)) {
      std::fprintf(stderr, "check_onnx: missing --%s\n", need);
      return 2;
    }
  }
  const std::string model = a["model"][0];
  const std::string fixtures = a["fixtures"][0];
  const int width = std::stoi(a["size"][0]);
  const int height = std::stoi(a["size"][1]);
  const double scale = std::stod(a["scale"][0]);
  const double rtol = a.count("rtol") ? std::stod(a["rtol"][0]) : 1e-3;
  const double atol = a.count("atol") ? std::stod(a["atol"][0]) : 1e-5;
  const auto outputs = Split(a["outputs"][0], ',');
  const std::string backend = a.count("backend") ? a["backend"][0] : "opencv";
  if (backend != "opencv" && backend != "xnnpack") {
    std::fprintf(stderr, "check_onnx: --backend must be opencv or xnnpack\n");
    return 2;
  }

  try {
    cv::dnn::Net net;
    std::unique_ptr<p2cws::nn::Model> xnn;
    if (backend == "opencv") {
      net = cv::dnn::readNetFromONNX(a["onnx"][0]);
      net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
      net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    } else {
      p2cws::nn::ModelOptions o;
      o.backend = p2cws::nn::Backend::kXnnpack;
      xnn = p2cws::nn::Model::Load(a["onnx"][0], o);
    }

    std::vector<std::pair<std::string, cv::Mat>> inputs;
    {
      auto bytes = Xorshift32Bytes(static_cast<uint32_t>(std::stoul(a["seed"][0])),
                                   static_cast<size_t>(width) * height * 3);
      cv::Mat rgb(height, width, CV_8UC3);
      std::memcpy(rgb.data, bytes.data(), bytes.size());
      inputs.emplace_back("random", rgb);
    }
    if (a.count("png")) {
      const std::string png = fixtures + "/" + a["png"][0];
      cv::Mat bgr = cv::imread(png, cv::IMREAD_COLOR);
      if (bgr.empty()) throw std::runtime_error("cannot read " + png);
      if (bgr.cols != width || bgr.rows != height) {
        throw std::runtime_error(png + " is not " + std::to_string(width) + "x" +
                                 std::to_string(height));
      }
      cv::Mat rgb;
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      inputs.emplace_back("vtest", rgb);
    }

    bool ok = true;
    int compared = 0;
    for (const auto& [input_name, rgb] : inputs) {
      // Every output flat in the file's element order, with its innermost dimension.
      std::vector<std::vector<float>> flats;
      std::vector<int> lasts;
      if (xnn) {
        p2cws::nn::SetInputFromImage(rgb, static_cast<float>(scale), false, xnn->Input(),
                                     xnn->InputHeight(), xnn->InputWidth());
        xnn->Run();
        for (const auto& name : outputs) {
          const int i = xnn->FindOutput(name);
          if (i < 0) throw std::runtime_error("no output '" + name + "'");
          flats.emplace_back(xnn->Output(i), xnn->Output(i) + xnn->OutputCount(i));
          lasts.push_back(static_cast<int>(xnn->OutputDims(i).back()));
        }
      } else {
        net.setInput(cv::dnn::blobFromImage(rgb, scale, cv::Size(), cv::Scalar(), false, false));
        std::vector<cv::Mat> outs;
        net.forward(outs, outputs);
        for (const cv::Mat& out : outs) {
          CV_Assert(out.isContinuous() && out.type() == CV_32F);
          const float* p = out.ptr<float>();
          flats.emplace_back(p, p + out.total());
          lasts.push_back(out.size[out.dims - 1]);
        }
      }
      for (size_t k = 0; k < outputs.size(); ++k) {
        const std::vector<float>& flat = flats[k];
        const int last = lasts[k];
        const std::string stem = model + "." + input_name + "." + outputs[k];
        for (const auto& entry : std::filesystem::directory_iterator(fixtures)) {
          const std::string file = entry.path().filename().string();
          if (entry.path().extension() != ".f32") continue;
          const std::string base = entry.path().stem().string();
          if (base != stem && base.rfind(stem + ".", 0) != 0) continue;
          const std::string sel = base == stem ? "" : base.substr(stem.size() + 1);
          std::vector<float> got;
          if (sel.empty()) {
            got = flat;
          } else if (sel[0] == 'c') {
            const int c = std::stoi(sel.substr(1));
            for (size_t i = c; i < flat.size(); i += last) got.push_back(flat[i]);
          } else if (sel[0] == 's') {
            const size_t stride = std::stoul(sel.substr(1));
            for (size_t i = 0; i < flat.size(); i += stride) got.push_back(flat[i]);
          } else {
            throw std::runtime_error("unknown selection in " + file);
          }
          const Tensor ref = ReadF32(entry.path().string());
          if (ref.data.size() != got.size()) {
            std::printf("FAIL %-44s size %zu, fixture has %zu\n", file.c_str(), got.size(),
                        ref.data.size());
            ok = false;
            continue;
          }
          const Stats s = Compare(got, ref.data, rtol, atol);
          const double rel = s.ref_max > 0 ? s.max_abs / s.ref_max : s.max_abs;
          std::printf(
              "%s %-42s n=%-6zu max|ref|=%-9.4g max_abs=%-9.3g max_rel=%-9.3g elem_rel=%-9.3g "
              "bad=%zu\n",
              s.failures ? "FAIL" : "ok  ", file.c_str(), s.count, s.ref_max, s.max_abs, rel,
              s.max_rel_elem, s.failures);
          ok = ok && s.failures == 0;
          ++compared;
        }
      }
    }
    if (compared == 0) throw std::runtime_error("no fixtures found for model " + model);
    std::printf("%s: %s (%d fixtures, rtol %g of max|ref|, atol %g, backend %s)\n", model.c_str(),
                ok ? "PASS" : "FAIL", compared, rtol, atol, backend.c_str());
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "check_onnx: %s: %s\n", model.c_str(), e.what());
    return 1;
  }
}
