// Inference-only latency of our backends (nn::Model: xnnpack, opencv), driven by
// tools/bench_peers.py so that ours and the peers (ONNX Runtime, TF.js WASM) run interleaved on
// the same inputs. Prints figures, asserts nothing.
//
//   bench_nn --make-inputs DIR     writes the benchmark inputs (real frames, NHWC float32 raw):
//                                  DIR/centernet-{512,384,320}.f32 (vtest.avi frame 200, whole
//                                  frame resized, RGB 0-255), DIR/blazepose.f32 (the fixture
//                                  person crop, RGB 0-1), and the fixtures' xorshift32 images
//                                  DIR/random-{512,256}.f32 (same scales)
//   bench_nn --dump BACKEND MODEL.onnx INPUT.f32 OUT.f32
//                                  runs once and writes every output (file order, float32 raw):
//                                  for tools/reference/onnx_f64.py
//   bench_nn --serve BACKEND SPEC  reads requests from stdin, one a line:
//                                    run MODEL_ID THREADS MIN_MS MIN_ITERS
//                                  and answers "ok W1:C1 W2:C2 ..." (per inference, after one
//                                  warm-up run: W wall-clock ms, C ms of CPU time of the whole
//                                  process, all threads) or "error MESSAGE". SPEC is the driver's
//                                  JSON:
//                                  {"models": {ID: {"onnx": PATH, "input": PATH, ...}}}.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/paths.h"
#include "nn/model.h"

namespace {
using namespace p2cws;

void WriteRaw(const std::string& path, const cv::Mat& rgb, float scale) {
  std::vector<float> v(rgb.total() * 3);
  nn::SetInputFromImage(rgb, scale, /*swap_rb=*/false, v.data(), rgb.rows, rgb.cols);
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 4));
  if (!out) throw core::Error(path + ": cannot write");
}

std::vector<float> ReadRaw(const std::string& path, size_t count);

double CpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

int MakeInputs(const std::string& dir) {
  cv::VideoCapture cap(core::DemoVideo());
  cv::Mat frame;
  for (int i = 0; i <= 200; ++i) {
    if (!cap.read(frame)) throw core::Error(core::DemoVideo() + ": cannot read frame 200");
  }
  cv::Mat rgb;
  cv::cvtColor(frame, rgb, cv::COLOR_BGR2RGB);
  for (int size : {512, 384, 320}) {
    cv::Mat r;
    cv::resize(rgb, r, {size, size}, 0, 0, cv::INTER_AREA);
    WriteRaw(dir + "/centernet-" + std::to_string(size) + ".f32", r, 1.f);
  }
  const std::string crop =
      std::string(P2CWS_SOURCE_DIR) + "/tests/fixtures/models/vtest_f200_person_256.png";
  cv::Mat bgr = cv::imread(crop);
  if (bgr.empty()) throw core::Error(crop + ": cannot read");
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  WriteRaw(dir + "/blazepose.f32", rgb, 1 / 255.f);
  for (int size : {512, 256}) {  // tests/fixtures/models/README.md: xorshift32, seed 2463534242
    cv::Mat r(size, size, CV_8UC3);
    uint32_t x = 2463534242u;
    for (size_t i = 0; i < r.total() * 3; ++i) {
      x ^= x << 13;
      x ^= x >> 17;
      x ^= x << 5;
      r.data[i] = static_cast<uint8_t>(x >> 24);
    }
    WriteRaw(dir + "/random-" + std::to_string(size) + ".f32", r, size == 512 ? 1.f : 1 / 255.f);
  }
  return 0;
}

int Dump(const std::string& backend, const std::string& model_path, const std::string& input,
         const std::string& out_path) {
  nn::ModelOptions o;
  o.backend = nn::ParseBackend(backend, "bench_nn --dump");
  auto m = nn::Model::Load(model_path, o);
  const auto in = ReadRaw(input, m->InputCount());
  std::copy(in.begin(), in.end(), m->Input());
  m->Run();
  std::ofstream out(out_path, std::ios::binary);
  for (int i = 0; i < m->NumOutputs(); ++i) {
    out.write(reinterpret_cast<const char*>(m->Output(i)),
              static_cast<std::streamsize>(m->OutputCount(i) * 4));
  }
  if (!out) throw core::Error(out_path + ": cannot write");
  return 0;
}

std::vector<float> ReadRaw(const std::string& path, size_t count) {
  std::ifstream in(path, std::ios::binary);
  std::vector<float> v(count);
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(count * 4));
  if (!in) throw core::Error(path + ": cannot read " + std::to_string(count) + " floats");
  return v;
}

int Serve(const std::string& backend_name, const std::string& spec_path) {
  const nn::Backend backend = nn::ParseBackend(backend_name, "bench_nn");
  std::ifstream spec_in(spec_path);
  const nlohmann::json spec = nlohmann::json::parse(spec_in);
  std::map<std::string, std::unique_ptr<nn::Model>> models;  // by "id/threads"
  std::string line;
  while (std::getline(std::cin, line)) {
    std::istringstream req(line);
    std::string cmd, id;
    int threads = 1, min_iters = 5;
    double min_ms = 300;
    req >> cmd >> id >> threads >> min_ms >> min_iters;
    if (cmd == "quit") break;
    try {
      if (cmd != "run" || !req) throw core::Error("bad request '" + line + "'");
      const auto& m = spec.at("models").at(id);
      const std::string key = id + "/" + std::to_string(threads);
      if (!models.count(key)) {
        nn::ModelOptions o;
        o.backend = backend;
        o.num_threads = threads;
        if (m.contains("concat")) {
          o.concat = m["concat"] == "pad_add" ? nn::ConcatMode::kPadAdd : nn::ConcatMode::kSegments;
        }
        if (m.contains("batch")) o.batch = m["batch"].get<int>();
        if (m.contains("own_kernels"))
          o.own_pointwise = o.own_depthwise = m["own_kernels"].get<bool>();
        auto model = nn::Model::Load(m.at("onnx").get<std::string>(), o);
        const size_t one = model->InputCount() / model->Batch();
        const auto input = ReadRaw(m.at("input").get<std::string>(), one);
        for (int b = 0; b < model->Batch(); ++b)
          std::copy(input.begin(), input.end(), model->Input() + b * one);
        models[key] = std::move(model);
      }
      nn::Model& model = *models[key];
      if (backend == nn::Backend::kOpenCv) cv::setNumThreads(threads);  // one global pool
      model.Run();                                                      // warm-up
      std::vector<double> ms, cpu;
      const auto start = std::chrono::steady_clock::now();
      while (static_cast<int>(ms.size()) < min_iters ||
             std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count() < min_ms) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = CpuMs();
        model.Run();
        cpu.push_back(CpuMs() - c0);
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
      }
      std::cout << "ok";
      for (size_t i = 0; i < ms.size(); ++i) std::cout << " " << ms[i] << ":" << cpu[i];
      std::cout << std::endl;
    } catch (const std::exception& e) {
      std::string msg = e.what();
      std::replace(msg.begin(), msg.end(), '\n', ' ');
      std::cout << "error " << msg << std::endl;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> a(argv + 1, argv + argc);
    if (a.size() == 2 && a[0] == "--make-inputs") return MakeInputs(a[1]);
    if (a.size() == 3 && a[0] == "--serve") return Serve(a[1], a[2]);
    if (a.size() == 5 && a[0] == "--dump") return Dump(a[1], a[2], a[3], a[4]);
    std::cerr << "usage: bench_nn --make-inputs DIR | --serve xnnpack|opencv SPEC.json | "
                 "--dump xnnpack|opencv MODEL.onnx INPUT.f32 OUT.f32\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "bench_nn: " << e.what() << "\n";
    return 1;
  }
}
