#include "detect/detector.h"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/paths.h"
#include "core/yaml_file.h"
#include "nn/model.h"

namespace p2cws::detect {

// --- Labels -----------------------------------------------------------------------------------

const std::vector<std::string>& CocoLabels() {
  static const std::vector<std::string> labels = {"person",        "bicycle",      "car",
                                                  "motorcycle",    "airplane",     "bus",
                                                  "train",         "truck",        "boat",
                                                  "traffic light", "fire hydrant", "stop sign",
                                                  "parking meter", "bench",        "bird",
                                                  "cat",           "dog",          "horse",
                                                  "sheep",         "cow",          "elephant",
                                                  "bear",          "zebra",        "giraffe",
                                                  "backpack",      "umbrella",     "handbag",
                                                  "tie",           "suitcase",     "frisbee",
                                                  "skis",          "snowboard",    "sports ball",
                                                  "kite",          "baseball bat", "baseball glove",
                                                  "skateboard",    "surfboard",    "tennis racket",
                                                  "bottle",        "wine glass",   "cup",
                                                  "fork",          "knife",        "spoon",
                                                  "bowl",          "banana",       "apple",
                                                  "sandwich",      "orange",       "broccoli",
                                                  "carrot",        "hot dog",      "pizza",
                                                  "donut",         "cake",         "chair",
                                                  "couch",         "potted plant", "bed",
                                                  "dining table",  "toilet",       "tv",
                                                  "laptop",        "mouse",        "remote",
                                                  "keyboard",      "cell phone",   "microwave",
                                                  "oven",          "toaster",      "sink",
                                                  "refrigerator",  "book",         "clock",
                                                  "vase",          "scissors",     "teddy bear",
                                                  "hair drier",    "toothbrush"};
  return labels;
}

std::optional<core::ObjectClass> MapLabel(const std::string& label) {
  using core::ObjectClass;
  if (label == "person" || label == "pedestrian") return ObjectClass::kPerson;
  // A two-wheeler with its rider: the paper's "cyclist" (Table I, 1.5 m).
  if (label == "bicycle" || label == "motorcycle" || label == "cyclist")
    return ObjectClass::kCyclist;
  if (label == "car") return ObjectClass::kCar;
  if (label == "bus") return ObjectClass::kBus;
  if (label == "truck") return ObjectClass::kTruck;
  return std::nullopt;
}

// --- Config -----------------------------------------------------------------------------------

namespace {

// `input_size: 512` (square) or `input_size: [512, 384]` (width, height).
void ReadInputSize(const YAML::Node& v, const std::string& at, DetectorConfig* c) {
  if (!v.IsSequence()) {
    c->input_width = c->input_height = v.as<int>();
    return;
  }
  const auto wh = v.as<std::vector<int>>();
  if (wh.size() != 2) throw core::Error(at + ": expected one size or [width, height]");
  c->input_width = wh[0];
  c->input_height = wh[1];
}

}  // namespace

void LoadDetectorConfig(const YAML::Node& node, const std::string& where, DetectorConfig* c) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw core::Error(where + ": expected a map of detector settings");
  for (const auto& kv : node) {
    const std::string key = core::KeyText(kv.first, where);
    const YAML::Node& v = kv.second;
    const std::string at = where + "." + key;
    try {
      if (key == "kind")
        c->kind = v.as<std::string>();
      else if (key == "model")
        c->model_path = v.as<std::string>();
      else if (key == "weights")
        c->weights_path = v.as<std::string>();
      else if (key == "input_size")
        ReadInputSize(v, at, c);
      else if (key == "input_width")
        c->input_width = v.as<int>();
      else if (key == "input_height")
        c->input_height = v.as<int>();
      else if (key == "score_threshold")
        c->score_threshold = v.as<float>();
      else if (key == "nms_iou_threshold")
        c->nms_iou_threshold = v.as<float>();
      else if (key == "max_detections")
        c->max_detections = v.as<int>();
      else if (key == "peak_kernel")
        c->peak_kernel = v.as<int>();
      else if (key == "yolo_layout")
        c->yolo_layout = v.as<std::string>();
      else if (key == "labels")
        c->labels = v.as<std::vector<std::string>>();
      else if (key == "num_threads")
        c->num_threads = v.as<int>();
      else if (key == "backend")
        c->backend = v.as<std::string>();
      else if (key == "resize")
        c->resize = v.as<std::string>();
      else
        throw core::Error(at + ": unknown key");
    } catch (const YAML::Exception& e) {
      throw core::Error(at + ": bad value (" + e.msg + ")");
    }
  }
}

namespace {

void Validate(const DetectorConfig& c) {
  auto fail = [](const std::string& m) { throw core::Error("detector config: " + m); };
  if (c.kind != "centernet" && c.kind != "yolo-darknet" && c.kind != "yolo-onnx") {
    fail("kind '" + c.kind + "' is not one of centernet, yolo-darknet, yolo-onnx");
  }
  if (c.input_width < 32 || c.input_height < 32 || c.input_width > 4096 || c.input_height > 4096) {
    fail("input size must be within 32..4096 pixels");
  }
  if (c.kind != "centernet" && (c.input_width % 32 || c.input_height % 32)) {
    fail("YOLO input size must be a multiple of 32");
  }
  if (c.kind == "centernet" && (c.input_width % 4 || c.input_height % 4)) {
    fail("CenterNet input size must be a multiple of 4 (output stride)");
  }
  if (!(c.score_threshold >= 0 && c.score_threshold <= 1)) fail("score_threshold must be in [0,1]");
  if (!(c.nms_iou_threshold > 0 && c.nms_iou_threshold <= 1)) {
    fail("nms_iou_threshold must be in (0,1]");
  }
  if (c.max_detections < 1) fail("max_detections must be >= 1");
  if (c.peak_kernel < 1 || c.peak_kernel % 2 == 0) fail("peak_kernel must be an odd number >= 1");
  if (c.yolo_layout != "auto" && c.yolo_layout != "v5" && c.yolo_layout != "v8") {
    fail("yolo_layout must be auto, v5 or v8");
  }
  if (c.backend != "auto" && c.backend != "xnnpack" && c.backend != "opencv") {
    fail("backend '" + c.backend + "' is not one of auto, xnnpack, opencv");
  }
  if (c.kind != "centernet" && c.backend == "xnnpack") {
    fail("backend xnnpack runs CenterNet only; YOLO models run on opencv");
  }
  if (c.resize != "stretch" && c.resize != "letterbox") {
    fail("resize '" + c.resize + "' is not one of stretch, letterbox");
  }
  if (c.num_threads < 0) fail("num_threads must be >= 0");
}

void RequireFile(const std::string& path, const std::string& what) {
  if (path.empty()) throw core::Error("detector: no " + what + " file given");
  if (!core::FileExists(path)) {
    throw core::Error("detector: " + what + " file '" + path +
                      "' not found (run ./run.sh or scripts/setup.sh to install the models)");
  }
}

cv::dnn::Net LoadNet(const std::string& what, const std::function<cv::dnn::Net()>& load) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  cv::dnn::Net net;
  try {
    net = load();
  } catch (const cv::Exception& e) {
    throw core::Error("detector: cannot load " + what +
                      " (corrupt or unsupported model): " + e.msg);
  }
  if (net.empty()) throw core::Error("detector: " + what + " loaded as an empty network");
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return net;
}

std::vector<core::Detection> ToDetections(const std::vector<RawDetection>& raw,
                                          const std::vector<std::string>& labels, int width,
                                          int height) {
  std::vector<core::Detection> out;
  for (const auto& r : raw) {
    if (r.label < 0 || r.label >= static_cast<int>(labels.size())) continue;
    const auto cls = MapLabel(labels[r.label]);
    if (!cls) continue;
    core::BoxTlwhPx box = core::ClipBox(r.box, width, height);
    if (box.w < 1 || box.h < 1) continue;
    out.push_back({box, *cls, r.score, r.label});
  }
  return out;
}

// Keeps only the labels that map to a paper class before NMS (cheaper, and NMS stays per class).
std::vector<RawDetection> KeepMappable(std::vector<RawDetection> raw,
                                       const std::vector<std::string>& labels) {
  raw.erase(std::remove_if(raw.begin(), raw.end(),
                           [&](const RawDetection& r) {
                             return r.label < 0 || r.label >= static_cast<int>(labels.size()) ||
                                    !MapLabel(labels[r.label]);
                           }),
            raw.end());
  return raw;
}

// --- CenterNet --------------------------------------------------------------------------------

class CenterNetDetector : public Detector {
 public:
  explicit CenterNetDetector(DetectorConfig c) : config_(std::move(c)) {
    // Default model: the conversion for the configured input size (setup converts 512, 384
    // and 320 square and the aspect-matched 512x384 and 512x288 from the same weights;
    // docs/MODELS.md).
    if (config_.model_path.empty()) {
      config_.model_path = DefaultCenterNetPath(config_.input_width, config_.input_height);
      if (!core::FileExists(config_.model_path)) {
        throw core::Error("detector: no converted CenterNet for a " +
                          std::to_string(config_.input_width) + "x" +
                          std::to_string(config_.input_height) + " input ('" + config_.model_path +
                          "' not found): setup converts 512, 384, 320, [512, 384] and "
                          "[512, 288]; for another size set detector.model to a conversion "
                          "(tools/tfjs2onnx.py --input-size H,W), or run scripts/setup.sh if "
                          "the models are not installed");
      }
    } else {
      RequireFile(config_.model_path, "CenterNet model");
    }
    labels_ = config_.labels.empty() ? CocoLabels() : config_.labels;
    nn::ModelOptions o;
    o.num_threads = config_.num_threads;
    model_ = nn::LoadConfigured(config_.model_path, config_.backend, o, "detector.backend");
    if (model_->InputWidth() != config_.input_width ||
        model_->InputHeight() != config_.input_height || model_->InputChannels() != 3) {
      throw core::Error("detector: '" + config_.model_path + "' takes " +
                        std::to_string(model_->InputWidth()) + "x" +
                        std::to_string(model_->InputHeight()) + " input, the config says " +
                        std::to_string(config_.input_width) + "x" +
                        std::to_string(config_.input_height) + " (set input_size)");
    }
    if (model_->NumOutputs() != 2) {
      throw core::Error("detector: '" + config_.model_path +
                        "' must have 2 outputs (keypoints, wh), has " +
                        std::to_string(model_->NumOutputs()));
    }
    // Tell keypoints (C classes) from wh (4 channels) by their shape, NHWC or NCHW.
    const int classes = static_cast<int>(labels_.size());
    for (int first = 0; first < 2 && heat_.index < 0; ++first) {
      OutputView h, w;
      if (View(first, classes, &h) && View(1 - first, 4, &w) && h.h == w.h && h.w == w.w) {
        heat_ = h;
        wh_ = w;
      }
    }
    if (heat_.index < 0) {
      throw core::Error("detector: unexpected CenterNet output shapes from '" + config_.model_path +
                        "' (want [1,H,W," + std::to_string(classes) +
                        "] and [1,H,W,4], NHWC or NCHW)");
    }
  }

  std::string Name() const override { return "centernet"; }

  std::vector<core::Detection> Detect(const cv::Mat& image) override {
    if (image.empty()) return {};
    // Preprocessing of the TF.js model: RGB, 0..255, resized to the input size (stretched, or
    // letterboxed when configured). Buffers are members: no allocation after the first frame.
    const int iw = config_.input_width, ih = config_.input_height;
    float sx = static_cast<float>(image.cols) / iw, sy = static_cast<float>(image.rows) / ih;
    float ox = 0, oy = 0;  // input-pixel offset of the image inside the letterbox
    const cv::Mat* net_in = &image;
    if (config_.resize == "letterbox") {
      const float scale =
          std::min(static_cast<float>(iw) / image.cols, static_cast<float>(ih) / image.rows);
      const int nw = std::max(1, cvRound(image.cols * scale));
      const int nh = std::max(1, cvRound(image.rows * scale));
      const int x0 = (iw - nw) / 2, y0 = (ih - nh) / 2;
      canvas_.create(ih, iw, CV_8UC3);
      canvas_.setTo(cv::Scalar::all(0));
      cv::resize(image, resized_, {nw, nh}, 0, 0, cv::INTER_LINEAR);
      resized_.copyTo(canvas_(cv::Rect(x0, y0, nw, nh)));
      net_in = &canvas_;
      sx = sy = 1.f / scale;
      ox = static_cast<float>(x0);
      oy = static_cast<float>(y0);
    } else if (image.cols != iw || image.rows != ih) {
      cv::resize(image, resized_, {iw, ih}, 0, 0, cv::INTER_LINEAR);  // as blobFromImage does
      net_in = &resized_;
    }
    nn::SetInputFromImage(*net_in, 1.f, /*swap_rb=*/true, model_->Input(), ih, iw);
    model_->Run();
    const float* heat = Hwc(heat_, &heat_hwc_);
    const float* wh = Hwc(wh_, &wh_hwc_);
    const float stride = static_cast<float>(iw) / heat_.w;
    auto raw = DecodeCenterNet(heat, wh, heat_.h, heat_.w, heat_.c, stride, config_.score_threshold,
                               config_.peak_kernel, sx, sy,
                               /*max_candidates=*/4 * config_.max_detections);
    if (ox != 0 || oy != 0) {
      for (auto& r : raw) {
        r.box.x -= ox * sx;
        r.box.y -= oy * sy;
      }
    }
    raw = NmsPerClass(KeepMappable(std::move(raw), labels_), config_.nms_iou_threshold,
                      config_.max_detections);
    return ToDetections(raw, labels_, image.cols, image.rows);
  }

 private:
  struct OutputView {
    int index = -1;
    int h = 0, w = 0, c = 0;
    bool nchw = false;
  };

  bool View(int index, int channels, OutputView* v) const {
    const auto& d = model_->OutputDims(index);
    if (d.size() != 4 || d[0] != 1) return false;
    if (d[3] == channels) {
      *v = {index, static_cast<int>(d[1]), static_cast<int>(d[2]), channels, false};
      return true;
    }
    if (d[1] == channels) {
      *v = {index, static_cast<int>(d[2]), static_cast<int>(d[3]), channels, true};
      return true;
    }
    return false;
  }

  // The output in [H][W][C] order: the model's own memory when it is NHWC (the converted files
  // are), else a transposed copy into a reused buffer.
  const float* Hwc(const OutputView& v, std::vector<float>* buffer) const {
    const float* p = model_->Output(v.index);
    if (!v.nchw) return p;
    const size_t plane = static_cast<size_t>(v.h) * v.w;
    buffer->resize(plane * v.c);
    for (int c = 0; c < v.c; ++c) {
      for (size_t i = 0; i < plane; ++i) (*buffer)[i * v.c + c] = p[c * plane + i];
    }
    return buffer->data();
  }

  DetectorConfig config_;
  std::vector<std::string> labels_;
  std::unique_ptr<nn::Model> model_;
  OutputView heat_, wh_;
  cv::Mat resized_, canvas_;              // reused preprocessing buffers
  std::vector<float> heat_hwc_, wh_hwc_;  // only for NCHW outputs
};

// --- YOLO -------------------------------------------------------------------------------------

// Letterbox geometry: frame -> network input (uniform scale, centred padding).
struct Letterbox {
  float scale = 1, pad_x = 0, pad_y = 0;
};

class YoloDetector : public Detector {
 public:
  explicit YoloDetector(DetectorConfig c) : config_(std::move(c)) {
    labels_ = config_.labels.empty() ? CocoLabels() : config_.labels;
    if (config_.kind == "yolo-darknet") {
      RequireFile(config_.model_path, "Darknet .cfg");
      RequireFile(config_.weights_path, "Darknet .weights");
      net_ = LoadNet("'" + config_.model_path + "' + '" + config_.weights_path + "'", [&] {
        return cv::dnn::readNetFromDarknet(config_.model_path, config_.weights_path);
      });
    } else {
      RequireFile(config_.model_path, "YOLO ONNX");
      net_ = LoadNet("'" + config_.model_path + "'",
                     [&] { return cv::dnn::readNetFromONNX(config_.model_path); });
    }
    out_names_ = net_.getUnconnectedOutLayersNames();
  }

  std::string Name() const override { return config_.kind; }

  std::vector<core::Detection> Detect(const cv::Mat& image) override {
    if (image.empty()) return {};
    std::vector<RawDetection> raw;
    if (config_.kind == "yolo-darknet") {
      // Darknet: RGB in [0,1], stretched (as darknet and OpenCV's sample do).
      cv::Mat blob =
          cv::dnn::blobFromImage(image, 1 / 255.0, {config_.input_width, config_.input_height},
                                 cv::Scalar(), true, false, CV_32F);
      net_.setInput(blob);
      std::vector<cv::Mat> outs;
      net_.forward(outs, out_names_);
      for (const auto& o : outs) DecodeDarknet(o, image.cols, image.rows, &raw);
    } else {
      Letterbox lb;
      cv::Mat blob = LetterboxBlob(image, &lb);
      net_.setInput(blob);
      std::vector<cv::Mat> outs;
      net_.forward(outs, out_names_);
      if (outs.empty()) return {};
      DecodeUltralytics(outs[0], lb, image.cols, image.rows, &raw);
    }
    raw = NmsPerClass(KeepMappable(std::move(raw), labels_), config_.nms_iou_threshold,
                      config_.max_detections);
    return ToDetections(raw, labels_, image.cols, image.rows);
  }

 private:
  // OpenCV's Region layer output: rows of [cx, cy, w, h (fractions of the image), objectness,
  // class scores already multiplied by objectness].
  void DecodeDarknet(const cv::Mat& out, int width, int height, std::vector<RawDetection>* raw) {
    if (out.dims != 2 || out.cols < 5) return;
    const int classes = out.cols - 5;
    for (int i = 0; i < out.rows; ++i) {
      const float* row = out.ptr<float>(i);
      int best = -1;
      float best_score = 0;
      for (int c = 0; c < classes; ++c) {
        if (row[5 + c] > best_score) best_score = row[5 + c], best = c;
      }
      if (best < 0 || best_score < config_.score_threshold) continue;
      const float w = row[2] * width, h = row[3] * height;
      raw->push_back({{row[0] * width - w / 2, row[1] * height - h / 2, w, h}, best, best_score});
    }
  }

  cv::Mat LetterboxBlob(const cv::Mat& image, Letterbox* lb) {
    const int iw = config_.input_width, ih = config_.input_height;
    lb->scale = std::min(static_cast<float>(iw) / image.cols, static_cast<float>(ih) / image.rows);
    const int nw = std::max(1, cvRound(image.cols * lb->scale));
    const int nh = std::max(1, cvRound(image.rows * lb->scale));
    lb->pad_x = (iw - nw) / 2.f;
    lb->pad_y = (ih - nh) / 2.f;
    cv::Mat canvas(ih, iw, CV_8UC3, cv::Scalar(114, 114, 114));  // ultralytics' pad value
    cv::resize(image, canvas(cv::Rect(cvFloor(lb->pad_x), cvFloor(lb->pad_y), nw, nh)), {nw, nh});
    return cv::dnn::blobFromImage(canvas, 1 / 255.0, {}, cv::Scalar(), true, false, CV_32F);
  }

  // v5: [1, N, 5 + C] rows (cx, cy, w, h, obj, cls...); v8: [1, 4 + C, N] (cx, cy, w, h, cls...).
  void DecodeUltralytics(const cv::Mat& out, const Letterbox& lb, int width, int height,
                         std::vector<RawDetection>* raw) {
    if (out.dims != 3 || out.size[0] != 1) {
      throw core::Error("detector: YOLO ONNX output must be 3-D [1, a, b]");
    }
    const int a = out.size[1], b = out.size[2];
    const int nc = static_cast<int>(labels_.size());
    std::string layout = config_.yolo_layout;
    if (layout == "auto") {
      if (b == 5 + nc)
        layout = "v5";
      else if (a == 4 + nc)
        layout = "v8";
      else
        throw core::Error("detector: cannot tell YOLO layout from output [1," + std::to_string(a) +
                          "," + std::to_string(b) + "] with " + std::to_string(nc) +
                          " labels; set yolo_layout");
    }
    const float* p = out.ptr<float>();
    const bool v8 = layout == "v8";
    const int n = v8 ? b : a;
    const int fields = v8 ? a : b;
    const int first_cls = v8 ? 4 : 5;
    if (fields - first_cls != nc) {
      throw core::Error("detector: YOLO output has " + std::to_string(fields - first_cls) +
                        " classes but " + std::to_string(nc) + " labels are configured");
    }
    auto at = [&](int i, int f) {
      return v8 ? p[static_cast<size_t>(f) * n + i] : p[static_cast<size_t>(i) * fields + f];
    };
    for (int i = 0; i < n; ++i) {
      const float obj = v8 ? 1.f : at(i, 4);
      int best = -1;
      float best_score = 0;
      for (int c = 0; c < nc; ++c) {
        const float s = obj * at(i, first_cls + c);
        if (s > best_score) best_score = s, best = c;
      }
      if (best < 0 || best_score < config_.score_threshold) continue;
      const float w = at(i, 2) / lb.scale, h = at(i, 3) / lb.scale;
      const float cx = (at(i, 0) - lb.pad_x) / lb.scale, cy = (at(i, 1) - lb.pad_y) / lb.scale;
      raw->push_back({{cx - w / 2, cy - h / 2, w, h}, best, best_score});
    }
    (void)width;
    (void)height;
  }

  DetectorConfig config_;
  std::vector<std::string> labels_;
  cv::dnn::Net net_;
  std::vector<std::string> out_names_;
};

}  // namespace

// --- Decoding ---------------------------------------------------------------------------------

std::vector<RawDetection> DecodeCenterNet(const float* heat, const float* wh, int height, int width,
                                          int classes, float stride, float score_threshold,
                                          int peak_kernel, float sx, float sy, int max_candidates) {
  std::vector<RawDetection> out;
  const int r = peak_kernel / 2;
  auto at = [&](int y, int x, int c) {
    return heat[(static_cast<size_t>(y) * width + x) * classes + c];
  };
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < classes; ++c) {
        const float s = at(y, x, c);
        if (!(s >= score_threshold)) continue;  // also rejects NaN
        // Peak: equal to the max of its window (TF's MaxPool 'SAME' + Equal, as in the graph).
        bool peak = true;
        for (int dy = -r; dy <= r && peak; ++dy) {
          const int yy = y + dy;
          if (yy < 0 || yy >= height) continue;
          for (int dx = -r; dx <= r; ++dx) {
            const int xx = x + dx;
            if (xx < 0 || xx >= width) continue;
            if (at(yy, xx, c) > s) {
              peak = false;
              break;
            }
          }
        }
        if (!peak) continue;
        const float* d = wh + (static_cast<size_t>(y) * width + x) * 4;
        const float x1 = stride * x - d[0], y1 = stride * y - d[1];
        const float x2 = stride * x + d[2], y2 = stride * y + d[3];
        if (!(x2 > x1 && y2 > y1)) continue;
        out.push_back({{x1 * sx, y1 * sy, (x2 - x1) * sx, (y2 - y1) * sy}, c, s});
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.score > b.score; });
  if (static_cast<int>(out.size()) > max_candidates) out.resize(max_candidates);
  return out;
}

std::vector<RawDetection> NmsPerClass(std::vector<RawDetection> dets, float iou_threshold,
                                      int max_keep) {
  std::stable_sort(dets.begin(), dets.end(),
                   [](const auto& a, const auto& b) { return a.score > b.score; });
  std::vector<RawDetection> kept;
  for (const auto& d : dets) {
    bool suppressed = false;
    for (const auto& k : kept) {
      if (k.label == d.label && core::Iou(k.box, d.box) > iou_threshold) {
        suppressed = true;
        break;
      }
    }
    if (!suppressed) kept.push_back(d);
    if (static_cast<int>(kept.size()) >= max_keep) break;
  }
  return kept;
}

std::unique_ptr<Detector> Detector::Create(const DetectorConfig& config) {
  Validate(config);
  // OpenCV DNN has one process-wide pool (YOLO; CenterNet's nn::Model sets its own).
  if (config.num_threads > 0 && config.kind != "centernet") cv::setNumThreads(config.num_threads);
  if (config.kind == "centernet") return std::make_unique<CenterNetDetector>(config);
  return std::make_unique<YoloDetector>(config);
}

std::string DefaultCenterNetPath(int input_width, int input_height) {
  const std::string dir = core::ModelDir();
  if (input_width == 512 && input_height == 512) return dir + "/centernet.onnx";
  if (input_width == input_height)
    return dir + "/centernet-" + std::to_string(input_width) + ".onnx";
  return dir + "/centernet-" + std::to_string(input_width) + "x" + std::to_string(input_height) +
         ".onnx";
}

}  // namespace p2cws::detect
