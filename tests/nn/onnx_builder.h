// Test helper: writes small ONNX models (protobuf wire format by hand, no onnx library), so the
// nn backends can be checked on graphs whose outputs are computed by hand.
#pragma once

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace p2cws::testing {

// Protobuf encoding: varint keys (field << 3 | wire type), varints, length-delimited bytes,
// fixed32 floats.
class Pb {
 public:
  Pb& Varint(uint64_t v) {
    while (v >= 0x80) {
      b_.push_back(static_cast<char>((v & 0x7f) | 0x80));
      v >>= 7;
    }
    b_.push_back(static_cast<char>(v));
    return *this;
  }
  Pb& Int(int field, int64_t v) { return Key(field, 0).Varint(static_cast<uint64_t>(v)); }
  Pb& Float(int field, float f) {
    Key(field, 5);
    char c[4];
    std::memcpy(c, &f, 4);
    b_.append(c, 4);
    return *this;
  }
  Pb& Bytes(int field, const std::string& s) {
    Key(field, 2).Varint(s.size());
    b_ += s;
    return *this;
  }
  Pb& Msg(int field, const Pb& m) { return Bytes(field, m.b_); }
  const std::string& str() const { return b_; }

 private:
  Pb& Key(int field, int wire) { return Varint(static_cast<uint64_t>(field) << 3 | wire); }
  std::string b_;
};

struct Attr {
  std::string name;
  enum Kind { kInt, kInts, kFloat, kString } kind = kInt;
  int64_t i = 0;
  std::vector<int64_t> ints;
  float f = 0;
  std::string s;
  static Attr I(std::string n, int64_t v) { return {std::move(n), kInt, v, {}, 0, {}}; }
  static Attr Is(std::string n, std::vector<int64_t> v) {
    return {std::move(n), kInts, 0, std::move(v), 0, {}};
  }
  static Attr F(std::string n, float v) { return {std::move(n), kFloat, 0, {}, v, {}}; }
  static Attr S(std::string n, std::string v) {
    return {std::move(n), kString, 0, {}, 0, std::move(v)};
  }
};

// One input "input" [N, C, H, W] float; initializers, nodes and outputs as added.
class OnnxBuilder {
 public:
  explicit OnnxBuilder(const std::vector<int64_t>& input_dims) { Input("input", input_dims); }

  std::string Init(const std::string& name, const std::vector<int64_t>& dims,
                   const std::vector<float>& v) {
    std::string raw(v.size() * 4, '\0');
    if (!v.empty()) std::memcpy(raw.data(), v.data(), raw.size());  // an empty v has data() null
    return Tensor(name, dims, 1, raw);
  }
  std::string InitI64(const std::string& name, const std::vector<int64_t>& dims,
                      const std::vector<int64_t>& v) {
    std::string raw(v.size() * 8, '\0');
    if (!v.empty()) std::memcpy(raw.data(), v.data(), raw.size());
    return Tensor(name, dims, 7, raw);
  }
  void Node(const std::string& op, const std::vector<std::string>& inputs,
            const std::string& output, const std::vector<Attr>& attrs = {}) {
    Pb n;
    for (const auto& i : inputs) n.Bytes(1, i);
    n.Bytes(2, output).Bytes(3, output).Bytes(4, op);
    for (const auto& a : attrs) {
      Pb p;
      p.Bytes(1, a.name);
      switch (a.kind) {
        case Attr::kInt:
          p.Int(3, a.i).Int(20, 2);
          break;
        case Attr::kInts:
          for (int64_t v : a.ints) p.Int(8, v);
          p.Int(20, 7);
          break;
        case Attr::kFloat:
          p.Float(2, a.f).Int(20, 1);
          break;
        case Attr::kString:
          p.Bytes(4, a.s).Int(20, 3);
          break;
      }
      n.Msg(5, p);
    }
    graph_.Msg(1, n);
  }
  void Output(const std::string& name, const std::vector<int64_t>& dims) {
    graph_.Msg(12, ValueInfo(name, dims));
  }

  std::string Bytes() const {
    Pb opset;
    opset.Bytes(1, "").Int(2, 11);
    Pb model;
    model.Int(1, 6).Msg(8, opset).Msg(7, graph_);
    return model.str();
  }
  void Save(const std::string& path) const {
    std::ofstream out(path, std::ios::binary);
    out << Bytes();
  }

 private:
  void Input(const std::string& name, const std::vector<int64_t>& dims) {
    graph_.Msg(11, ValueInfo(name, dims));
  }
  static Pb ValueInfo(const std::string& name, const std::vector<int64_t>& dims) {
    Pb shape;
    for (int64_t d : dims) shape.Msg(1, Pb().Int(1, d));
    Pb tensor;
    tensor.Int(1, 1).Msg(2, shape);
    Pb type;
    type.Msg(1, tensor);
    Pb v;
    v.Bytes(1, name).Msg(2, type);
    return v;
  }
  std::string Tensor(const std::string& name, const std::vector<int64_t>& dims, int type,
                     const std::string& raw) {
    Pb t;
    for (int64_t d : dims) t.Int(1, d);
    t.Int(2, type).Bytes(8, name).Bytes(9, raw);
    graph_.Msg(5, t);
    return name;
  }
  Pb graph_;
};

}  // namespace p2cws::testing
