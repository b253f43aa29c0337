#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "intent/net_internal.h"
#include "intent/runtime.h"

namespace p2cws::intent {
namespace {

constexpr char kMagic[8] = {'P', '2', 'C', 'W', 'S', 'I', 'N', 'T'};
constexpr uint32_t kFormatVersion = 1;

int DModel(const ModelSpec& s, int D) { return ((D + s.heads - 1) / s.heads) * s.heads; }

}  // namespace

const char* ArchName(Arch a) {
  switch (a) {
    case Arch::kFfnn:
      return "ffnn";
    case Arch::kGru:
      return "gru";
    case Arch::kTransformer:
      return "transformer";
  }
  return "?";
}

Arch ParseArch(const std::string& s) {
  if (s == "ffnn") return Arch::kFfnn;
  if (s == "gru") return Arch::kGru;
  if (s == "transformer") return Arch::kTransformer;
  throw core::Error("unknown architecture '" + s + "' (expected ffnn, gru or transformer)");
}

// ---------------------------------------------------------------------------------------------
// Networks

IntentNetImpl::IntentNetImpl(const ModelSpec& spec, int D, int T, int H)
    : spec_(spec), D_(D), T_(T), H_(H) {
  namespace nn = torch::nn;
  int feat = 0;  // size of the vector the heads read
  switch (spec.arch) {
    case Arch::kFfnn: {
      int in = D * T;
      for (int i = 0; i + 1 < spec.layers; ++i) {
        hidden_.emplace_back(
            register_module("fc" + std::to_string(i), nn::Linear(in, spec.hidden)));
        nn::init::xavier_uniform_(hidden_.back()->weight);  // as the reference
        in = spec.hidden;
      }
      dropout_ = register_module("dropout", nn::Dropout(spec.dropout));
      feat = in;
      break;
    }
    case Arch::kGru:
      gru_ = register_module("gru", nn::GRU(nn::GRUOptions(D, spec.hidden)
                                                .num_layers(spec.layers)
                                                .batch_first(true)
                                                .dropout(spec.layers > 1 ? spec.dropout : 0.0)));
      feat = spec.hidden;
      break;
    case Arch::kTransformer: {
      d_model_ = DModel(spec, D);
      auto layer = nn::TransformerEncoderLayerOptions(d_model_, spec.heads)
                       .dim_feedforward(spec.hidden)
                       .dropout(spec.dropout);
      encoder_ = register_module(
          "encoder", nn::TransformerEncoder(nn::TransformerEncoderOptions(layer, spec.layers)));
      dropout_ = register_module("dropout", nn::Dropout(spec.dropout));
      // Sinusoidal positional encoding over the T time steps (Vaswani et al.).
      auto pos = torch::arange(T, torch::kFloat).unsqueeze(1);
      auto i2 = torch::arange(0, d_model_, 2, torch::kFloat);
      auto freq = torch::exp(i2 * (-std::log(10000.0) / d_model_));
      auto pe = torch::zeros({T, d_model_});
      pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, 2)},
                    torch::sin(pos * freq));
      pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(1, torch::indexing::None, 2)},
                    torch::cos(pos * freq).narrow(1, 0, d_model_ / 2));
      pe_ = register_buffer("pe", pe);
      feat = d_model_;
      break;
    }
  }
  for (int h = 0; h < H; ++h)
    heads_.emplace_back(register_module("head" + std::to_string(h), nn::Linear(feat, 2)));
}

torch::Tensor IntentNetImpl::forward(torch::Tensor x) {
  const int64_t B = x.size(0);
  torch::Tensor z;
  switch (spec_.arch) {
    case Arch::kFfnn:
      z = x.reshape({B, T_ * D_});
      for (auto& fc : hidden_) z = dropout_(torch::relu(fc(z)));
      break;
    case Arch::kGru:
      z = torch::relu(std::get<0>(gru_(x)).select(1, T_ - 1));
      break;
    case Arch::kTransformer: {
      if (d_model_ > D_) x = torch::constant_pad_nd(x, {0, d_model_ - D_});
      x = dropout_(x + pe_.unsqueeze(0));
      // LibTorch's encoder is sequence-first: [T, B, d]; attention runs over time, per window.
      z = encoder_(x.transpose(0, 1)).select(0, T_ - 1);
      break;
    }
  }
  std::vector<torch::Tensor> out;
  out.reserve(heads_.size());
  for (auto& head : heads_) out.push_back(head(z));
  return torch::stack(out, 1);  // [B, H, 2]
}

int64_t CountParameters(const ModelSpec& spec, int D, int T, int H) {
  IntentNet net(spec, D, T, H);
  int64_t n = 0;
  for (const auto& p : net->parameters()) n += p.numel();
  return n;
}

// ---------------------------------------------------------------------------------------------
// Model

void IntentModel::Impl::SetNormalization(const std::vector<float>& m, const std::vector<float>& s) {
  info.feature_mean = m;
  info.feature_std = s;
  if (m.empty()) {
    mean = inv_std = torch::Tensor();
    return;
  }
  mean = torch::tensor(m);
  inv_std = 1.0 / torch::tensor(s);
}

torch::Tensor IntentModel::Impl::Normalize(const torch::Tensor& x) const {
  if (!mean.defined()) return x;
  return (x - mean) * inv_std;
}

torch::Tensor IntentModel::Impl::Proba(const torch::Tensor& x_raw) const {
  torch::NoGradGuard no_grad;
  auto x = Normalize(x_raw);
  torch::Tensor p;
  for (auto& net : members) {
    auto pm = torch::softmax(net->forward(x), 2).select(2, 1);  // [B, H]
    p = p.defined() ? p + pm : pm;
  }
  p = p / static_cast<double>(members.size());
  if (info.predict_change) {
    // The last row's state column (raw): P(cross) = P(flip) if not crossing, else 1 - P(flip).
    auto s = x_raw.select(1, info.context_rows - 1).select(1, info.input_dim - 1).unsqueeze(1);
    p = s * (1 - p) + (1 - s) * p;
  }
  return p;
}

IntentModel::IntentModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
IntentModel::IntentModel(IntentModel&&) noexcept = default;
IntentModel& IntentModel::operator=(IntentModel&&) noexcept = default;
IntentModel::~IntentModel() = default;
const ModelInfo& IntentModel::info() const { return impl_->info; }
ModelInfo& IntentModel::mutable_info() { return impl_->info; }

int64_t IntentModel::NumParameters() const {
  int64_t n = 0;
  for (const auto& p : impl_->members.at(0)->parameters()) n += p.numel();
  return n;
}

void ModelInfo::Validate(const std::string& where) const {
  auto bad = [&](const std::string& field, const std::string& why) {
    throw core::Error(where + ": field '" + field + "': " + why);
  };
  if (spec.layers < 1 || spec.layers > 16) bad("layers", "must be in [1, 16]");
  if (spec.hidden < 1 || spec.hidden > 4096) bad("hidden", "must be in [1, 4096]");
  if (spec.heads < 1 || spec.heads > 64) bad("heads", "must be in [1, 64]");
  if (spec.dropout < 0 || spec.dropout >= 1) bad("dropout", "must be in [0, 1)");
  try {
    protocol.Validate();
  } catch (const core::Error& e) {
    bad("protocol", e.what());
  }
  if (input_dim != features::FeatureDim(features))
    bad("input_dim", std::to_string(input_dim) + " but the feature config gives " +
                         std::to_string(features::FeatureDim(features)));
  if (context_rows != protocol.ContextRows())
    bad("context_rows", std::to_string(context_rows) + " but the protocol gives " +
                            std::to_string(protocol.ContextRows()));
  if (predict_change && !features.with_state) bad("predict_change", "needs with_state");
  if (!feature_mean.empty() &&
      (feature_mean.size() != size_t(input_dim) || feature_std.size() != size_t(input_dim)))
    bad("feature_mean", "mean and std must both have input_dim values");
  for (float s : feature_std)
    if (!(s > 0) || !std::isfinite(s)) bad("feature_std", "values must be finite and > 0");
  if (thresholds.size() != protocol.horizons_s.size()) bad("thresholds", "one per horizon needed");
  for (float t : thresholds)
    if (!(t > 0.f && t < 1.f)) bad("thresholds", "values must be in (0, 1)");
  if (members < 1 || members > 64) bad("members", "must be in [1, 64]");
  if (features.e_loc_divisor == 0 || features.n_group_divisor == 0)
    bad("features", "divisors may not be 0");
  try {
    features::ValidateFeatureConfig(features);
  } catch (const core::Error& e) {
    bad("features", e.what());
  }
}

IntentModel IntentModel::Create(const ModelInfo& info_in, uint64_t seed) {
  ModelInfo info = info_in;
  info.input_dim = features::FeatureDim(info.features);
  info.context_rows = info.protocol.ContextRows();
  if (info.thresholds.empty()) info.thresholds.assign(info.protocol.horizons_s.size(), 0.5f);
  info.Validate("model");
  auto impl = std::make_unique<Impl>();
  impl->info = info;
  impl->SetNormalization(info.feature_mean, info.feature_std);
  for (int m = 0; m < info.members; ++m) {
    torch::manual_seed(seed + m);
    impl->members.emplace_back(info.spec, info.input_dim, info.context_rows,
                               static_cast<int>(info.protocol.horizons_s.size()));
    impl->members.back()->eval();
  }
  return IntentModel(std::move(impl));
}

void IntentModel::PredictProba(const float* x, int batch, float* out) const {
  if (batch <= 0) return;
  const auto& in = impl_->info;
  auto t = torch::from_blob(const_cast<float*>(x), {batch, in.context_rows, in.input_dim},
                            torch::kFloat);
  auto p = impl_->Proba(t).contiguous();
  std::memcpy(out, p.data_ptr<float>(), sizeof(float) * p.numel());
}

// ---------------------------------------------------------------------------------------------
// File

namespace {

nlohmann::json InfoToJson(const ModelInfo& i) {
  nlohmann::json j;
  j["format"] = "p2cws-intent";
  j["arch"] = ArchName(i.spec.arch);
  j["layers"] = i.spec.layers;
  j["hidden"] = i.spec.hidden;
  j["heads"] = i.spec.heads;
  j["dropout"] = i.spec.dropout;
  j["features"] = {{"mode", i.features.mode},
                   {"with_state", i.features.with_state},
                   {"missing_value", i.features.missing_value},
                   {"e_loc_divisor", i.features.e_loc_divisor},
                   {"n_group_divisor", i.features.n_group_divisor},
                   {"pose", i.features.pose},
                   {"location_onehot", i.features.location_onehot},
                   {"drop", i.features.drop}};
  j["protocol"] = {{"context_s", i.protocol.context_s},
                   {"horizons_s", i.protocol.horizons_s},
                   {"video_fps", i.protocol.video_fps},
                   {"sample_hz", i.protocol.sample_hz},
                   {"margin_frames", i.protocol.margin_frames}};
  j["input_dim"] = i.input_dim;
  j["context_rows"] = i.context_rows;
  j["predict_change"] = i.predict_change;
  j["feature_mean"] = i.feature_mean;
  j["feature_std"] = i.feature_std;
  j["thresholds"] = i.thresholds;
  j["members"] = i.members;
  j["training"] =
      i.training_json.empty() ? nlohmann::json::object() : nlohmann::json::parse(i.training_json);
  return j;
}

template <typename T>
T Get(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw core::Error(where + ": missing field '" + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw core::Error(where + ": field '" + key + "' has the wrong type (" + e.what() + ")");
  }
}

ModelInfo InfoFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object() || Get<std::string>(j, "format", where) != "p2cws-intent")
    throw core::Error(where + ": field 'format' is not \"p2cws-intent\"");
  ModelInfo i;
  try {
    i.spec.arch = ParseArch(Get<std::string>(j, "arch", where));
  } catch (const core::Error& e) {
    throw core::Error(where + ": field 'arch': " + e.what());
  }
  i.spec.layers = Get<int>(j, "layers", where);
  i.spec.hidden = Get<int>(j, "hidden", where);
  i.spec.heads = Get<int>(j, "heads", where);
  i.spec.dropout = Get<float>(j, "dropout", where);
  const auto f = Get<nlohmann::json>(j, "features", where);
  const std::string fw = where + " [features]";
  // Files written before the mode was recorded were all trained on PCNC rows.
  i.features.mode = f.contains("mode") ? Get<std::string>(f, "mode", fw) : "pcnc";
  i.features.with_state = Get<bool>(f, "with_state", fw);
  i.features.missing_value = Get<float>(f, "missing_value", fw);
  i.features.e_loc_divisor = Get<float>(f, "e_loc_divisor", fw);
  i.features.n_group_divisor = Get<float>(f, "n_group_divisor", fw);
  i.features.pose = Get<bool>(f, "pose", fw);
  i.features.location_onehot = Get<bool>(f, "location_onehot", fw);
  i.features.drop = Get<std::vector<std::string>>(f, "drop", fw);
  const auto p = Get<nlohmann::json>(j, "protocol", where);
  const std::string pw = where + " [protocol]";
  i.protocol.context_s = Get<double>(p, "context_s", pw);
  i.protocol.horizons_s = Get<std::vector<double>>(p, "horizons_s", pw);
  i.protocol.video_fps = Get<double>(p, "video_fps", pw);
  i.protocol.sample_hz = Get<double>(p, "sample_hz", pw);
  i.protocol.margin_frames = Get<int>(p, "margin_frames", pw);
  i.input_dim = Get<int>(j, "input_dim", where);
  i.context_rows = Get<int>(j, "context_rows", where);
  i.predict_change = Get<bool>(j, "predict_change", where);
  i.feature_mean = Get<std::vector<float>>(j, "feature_mean", where);
  i.feature_std = Get<std::vector<float>>(j, "feature_std", where);
  i.thresholds = Get<std::vector<float>>(j, "thresholds", where);
  i.members = Get<int>(j, "members", where);
  if (j.contains("training")) i.training_json = j["training"].dump();
  i.Validate(where);
  return i;
}

template <typename T>
void WritePod(std::ofstream& o, const T& v) {
  o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

struct Reader {
  std::ifstream in;
  std::string path;
  template <typename T>
  T Pod(const char* what) {
    T v{};
    in.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!in) throw core::Error(path + ": truncated file while reading " + what);
    return v;
  }
  std::string Bytes(uint64_t n, const char* what, uint64_t limit) {
    if (n > limit)
      throw core::Error(path + ": " + what + " length " + std::to_string(n) + " is implausible");
    std::string s(n, '\0');
    in.read(s.data(), static_cast<std::streamsize>(n));
    if (!in) throw core::Error(path + ": truncated file while reading " + what);
    return s;
  }
};

}  // namespace

void IntentModel::Save(const std::string& path) const {
  std::ofstream o(path, std::ios::binary | std::ios::trunc);
  if (!o) throw core::Error(path + ": cannot open for writing");
  const std::string header = InfoToJson(impl_->info).dump();
  o.write(kMagic, sizeof(kMagic));
  WritePod(o, kFormatVersion);
  WritePod(o, static_cast<uint64_t>(header.size()));
  o.write(header.data(), static_cast<std::streamsize>(header.size()));
  std::vector<std::pair<std::string, torch::Tensor>> tensors;
  for (size_t m = 0; m < impl_->members.size(); ++m)
    for (const auto& kv : impl_->members[m]->named_parameters())
      tensors.emplace_back("m" + std::to_string(m) + "." + kv.key(), kv.value());
  WritePod(o, static_cast<uint64_t>(tensors.size()));
  for (const auto& [name, t] : tensors) {
    auto c = t.detach().to(torch::kFloat).contiguous();
    WritePod(o, static_cast<uint32_t>(name.size()));
    o.write(name.data(), static_cast<std::streamsize>(name.size()));
    WritePod(o, static_cast<uint32_t>(c.dim()));
    for (int64_t d : c.sizes()) WritePod(o, d);
    o.write(reinterpret_cast<const char*>(c.data_ptr<float>()),
            static_cast<std::streamsize>(c.numel() * sizeof(float)));
  }
  if (!o) throw core::Error(path + ": write failed");
}

IntentModel IntentModel::Load(const std::string& path) {
  Reader r{std::ifstream(path, std::ios::binary), path};
  if (!r.in) throw core::Error(path + ": cannot open model file");
  char magic[sizeof(kMagic)] = {};
  r.in.read(magic, sizeof(magic));
  if (!r.in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw core::Error(path +
                      ": not a P2CWS intention model (bad magic; expected a file written "
                      "by `p2cws intent train`)");
  const auto version = r.Pod<uint32_t>("format version");
  if (version != kFormatVersion)
    throw core::Error(path + ": model format version " + std::to_string(version) +
                      ", this build reads version " + std::to_string(kFormatVersion));
  const auto header_len = r.Pod<uint64_t>("header length");
  const std::string header = r.Bytes(header_len, "header", 64u << 20);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(header);
  } catch (const nlohmann::json::exception& e) {
    throw core::Error(path + ": model header is not valid JSON (" + e.what() + ")");
  }
  ModelInfo info = InfoFromJson(j, path);
  IntentModel model = Create(info, 0);

  std::map<std::string, torch::Tensor> params;
  for (size_t m = 0; m < model.impl_->members.size(); ++m)
    for (auto& kv : model.impl_->members[m]->named_parameters())
      params["m" + std::to_string(m) + "." + kv.key()] = kv.value();
  const auto count = r.Pod<uint64_t>("tensor count");
  if (count != params.size())
    throw core::Error(path + ": " + std::to_string(count) +
                      " tensors, the architecture in the "
                      "header (" +
                      ArchName(info.spec.arch) + ", " + std::to_string(info.members) +
                      " member(s)) needs " + std::to_string(params.size()));
  torch::NoGradGuard no_grad;
  for (uint64_t k = 0; k < count; ++k) {
    const std::string name = r.Bytes(r.Pod<uint32_t>("tensor name length"), "tensor name", 4096);
    auto it = params.find(name);
    if (it == params.end())
      throw core::Error(path + ": tensor '" + name + "' is not part of the architecture");
    const auto rank = r.Pod<uint32_t>("tensor rank");
    if (rank > 8) throw core::Error(path + ": tensor '" + name + "' rank " + std::to_string(rank));
    std::vector<int64_t> dims(rank);
    for (auto& d : dims) d = r.Pod<int64_t>("tensor dims");
    if (torch::IntArrayRef(dims) != it->second.sizes()) {
      std::ostringstream msg;
      msg << path << ": tensor '" << name << "' has shape " << torch::IntArrayRef(dims)
          << ", the architecture in the header needs " << it->second.sizes();
      throw core::Error(msg.str());
    }
    const int64_t numel = it->second.numel();
    std::vector<float> buf(numel);
    r.in.read(reinterpret_cast<char*>(buf.data()),
              static_cast<std::streamsize>(numel * sizeof(float)));
    if (!r.in) throw core::Error(path + ": truncated file while reading tensor '" + name + "'");
    it->second.copy_(torch::from_blob(buf.data(), it->second.sizes(), torch::kFloat));
    params.erase(it);
  }
  if (r.in.peek() != std::char_traits<char>::eof())
    throw core::Error(path + ": trailing bytes after the last tensor");
  return model;
}

}  // namespace p2cws::intent

// OpenBLAS (Debian's libtorch GEMM backend) keeps its own thread pool, sized to the machine's
// cores, which at::set_num_threads does not reach: with it left alone a "1-thread" training
// spins a second core (37 % slower on the 2-core box) and the last bits of a result depend on
// the machine. Resolved at run time when the BLAS in use is OpenBLAS.
extern "C" void openblas_set_num_threads(int) __attribute__((weak));

namespace p2cws::intent {
void SetTorchThreads(int n) {
  at::set_num_threads(n);
  if (openblas_set_num_threads) openblas_set_num_threads(n);
}
int TorchThreads() { return at::get_num_threads(); }
}  // namespace p2cws::intent
