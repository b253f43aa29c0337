#include "nn/onnx_graph.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace p2cws::nn {

namespace {

// Protobuf wire format (https://protobuf.dev/programming-guides/encoding/): every field is a
// varint key (field number << 3 | wire type) followed by a varint (0), 8 bytes (1), a varint
// length and that many bytes (2) or 4 bytes (5). Groups (3, 4) are not used by ONNX.
class Reader {
 public:
  Reader(const char* p, size_t n, const std::string* path, std::string where)
      : p_(reinterpret_cast<const uint8_t*>(p)),
        end_(p_ + n),
        path_(path),
        where_(std::move(where)) {}

  bool Done() const { return p_ >= end_; }

  [[noreturn]] void Fail(const std::string& what) const {
    throw core::Error(*path_ + ": not a valid ONNX file: " + what + " (in " + where_ + ")");
  }

  uint64_t Varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ >= end_) Fail("truncated varint");
      const uint8_t b = *p_++;
      v |= static_cast<uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    Fail("varint longer than 10 bytes");
  }

  // Next field; false at the end of the message.
  bool Next(uint32_t* field, uint32_t* wire) {
    if (Done()) return false;
    const uint64_t key = Varint();
    *field = static_cast<uint32_t>(key >> 3);
    *wire = static_cast<uint32_t>(key & 7);
    if (*field == 0) Fail("field number 0");
    return true;
  }

  // A length-delimited payload as a sub-reader.
  Reader Sub(const std::string& where) {
    const uint64_t n = Varint();
    if (n > static_cast<uint64_t>(end_ - p_)) Fail("length " + std::to_string(n) + " past the end");
    Reader r(reinterpret_cast<const char*>(p_), static_cast<size_t>(n), path_,
             where_ + "." + where);
    p_ += n;
    return r;
  }

  std::string Bytes() {
    Reader r = Sub("bytes");
    return std::string(reinterpret_cast<const char*>(r.p_), static_cast<size_t>(r.end_ - r.p_));
  }

  uint32_t Fixed32() {
    if (end_ - p_ < 4) Fail("truncated fixed32");
    uint32_t v;
    std::memcpy(&v, p_, 4);  // little-endian hosts only (x86-64, aarch64)
    p_ += 4;
    return v;
  }

  float Float() {
    const uint32_t u = Fixed32();
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }

  void Skip(uint32_t wire) {
    switch (wire) {
      case 0:
        Varint();
        break;
      case 1:
        if (end_ - p_ < 8) Fail("truncated fixed64");
        p_ += 8;
        break;
      case 2:
        Sub("skipped");
        break;
      case 5:
        Fixed32();
        break;
      default:
        Fail("unsupported wire type " + std::to_string(wire));
    }
  }

  // Repeated int64 (packed or not).
  void Int64s(uint32_t wire, std::vector<int64_t>* out) {
    if (wire == 2) {
      Reader r = Sub("packed");
      while (!r.Done()) out->push_back(static_cast<int64_t>(r.Varint()));
    } else if (wire == 0) {
      out->push_back(static_cast<int64_t>(Varint()));
    } else {
      Fail("repeated integer with wire type " + std::to_string(wire));
    }
  }

  // Repeated float (packed or not).
  void Floats(uint32_t wire, std::vector<float>* out) {
    if (wire == 2) {
      Reader r = Sub("packed");
      while (!r.Done()) out->push_back(r.Float());
    } else if (wire == 5) {
      out->push_back(Float());
    } else {
      Fail("repeated float with wire type " + std::to_string(wire));
    }
  }

  void Expect(uint32_t wire, uint32_t want, const char* field) {
    if (wire != want)
      Fail(std::string("field ") + field + " has wire type " + std::to_string(wire));
  }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
  const std::string* path_;
  std::string where_;
};

constexpr int32_t kFloat = 1, kInt32 = 6, kInt64 = 7;

OnnxTensor ParseTensor(Reader r) {
  OnnxTensor t;
  std::string raw;
  bool external = false;
  std::vector<int64_t> int_data;
  uint32_t f, w;
  while (r.Next(&f, &w)) {
    switch (f) {
      case 1:
        r.Int64s(w, &t.dims);
        break;
      case 2:
        r.Expect(w, 0, "data_type");
        t.data_type = static_cast<int32_t>(r.Varint());
        break;
      case 4:
        r.Floats(w, &t.floats);
        break;
      case 5:  // int32_data (varint-encoded)
      case 7:  // int64_data
        r.Int64s(w, &int_data);
        break;
      case 8:
        r.Expect(w, 2, "name");
        t.name = r.Bytes();
        break;
      case 9:
        r.Expect(w, 2, "raw_data");
        raw = r.Bytes();
        break;
      case 13:
        external = true;
        r.Skip(w);
        break;
      case 14: {
        r.Expect(w, 0, "data_location");
        external = external || r.Varint() == 1;
        break;
      }
      default:
        r.Skip(w);
    }
  }
  if (external) r.Fail("tensor '" + t.name + "' keeps its data in an external file");
  for (int64_t d : t.dims) {
    if (d < 0) r.Fail("tensor '" + t.name + "' has a negative dimension");
  }
  const size_t n = t.Count();
  if (!raw.empty()) {
    if (t.data_type == kFloat) {
      if (raw.size() != 4 * n) r.Fail("tensor '" + t.name + "': raw_data size does not fit dims");
      t.floats.resize(n);
      std::memcpy(t.floats.data(), raw.data(), raw.size());
    } else if (t.data_type == kInt64 || t.data_type == kInt32) {
      const size_t item = t.data_type == kInt64 ? 8 : 4;
      if (raw.size() != item * n)
        r.Fail("tensor '" + t.name + "': raw_data size does not fit dims");
      t.ints.resize(n);
      for (size_t i = 0; i < n; ++i) {
        if (item == 8) {
          std::memcpy(&t.ints[i], raw.data() + 8 * i, 8);
        } else {
          int32_t v;
          std::memcpy(&v, raw.data() + 4 * i, 4);
          t.ints[i] = v;
        }
      }
    }
    // Other types (e.g. bool) keep no data; using them is an error where they are used.
  } else if (t.data_type == kInt64 || t.data_type == kInt32) {
    t.ints = std::move(int_data);
  }
  const size_t have = t.data_type == kFloat ? t.floats.size() : t.ints.size();
  if ((t.data_type == kFloat || t.data_type == kInt64 || t.data_type == kInt32) && have != n) {
    r.Fail("tensor '" + t.name + "' holds " + std::to_string(have) + " values for dims of " +
           std::to_string(n));
  }
  return t;
}

OnnxAttribute ParseAttribute(Reader r) {
  OnnxAttribute a;
  uint32_t f, w;
  while (r.Next(&f, &w)) {
    switch (f) {
      case 1:
        r.Expect(w, 2, "name");
        a.name = r.Bytes();
        break;
      case 2:
        r.Expect(w, 5, "f");
        a.f = r.Float();
        break;
      case 3:
        r.Expect(w, 0, "i");
        a.i = static_cast<int64_t>(r.Varint());
        break;
      case 4:
        r.Expect(w, 2, "s");
        a.s = r.Bytes();
        break;
      case 5:
        r.Expect(w, 2, "t");
        a.t = ParseTensor(r.Sub("t"));
        break;
      case 7:
        r.Floats(w, &a.floats);
        break;
      case 8:
        r.Int64s(w, &a.ints);
        break;
      case 20:
        r.Expect(w, 0, "type");
        a.type = static_cast<int32_t>(r.Varint());
        break;
      default:
        r.Skip(w);
    }
  }
  return a;
}

OnnxNode ParseNode(Reader r) {
  OnnxNode n;
  uint32_t f, w;
  while (r.Next(&f, &w)) {
    switch (f) {
      case 1:
        r.Expect(w, 2, "input");
        n.inputs.push_back(r.Bytes());
        break;
      case 2:
        r.Expect(w, 2, "output");
        n.outputs.push_back(r.Bytes());
        break;
      case 3:
        r.Expect(w, 2, "name");
        n.name = r.Bytes();
        break;
      case 4:
        r.Expect(w, 2, "op_type");
        n.op_type = r.Bytes();
        break;
      case 5:
        r.Expect(w, 2, "attribute");
        n.attributes.push_back(ParseAttribute(r.Sub("attribute")));
        break;
      case 7:
        r.Expect(w, 2, "domain");
        n.domain = r.Bytes();
        break;
      default:
        r.Skip(w);
    }
  }
  return n;
}

OnnxValueInfo ParseValueInfo(Reader r) {
  OnnxValueInfo v;
  uint32_t f, w;
  while (r.Next(&f, &w)) {
    if (f == 1) {
      r.Expect(w, 2, "name");
      v.name = r.Bytes();
    } else if (f == 2) {  // TypeProto
      r.Expect(w, 2, "type");
      Reader type = r.Sub("type");
      while (type.Next(&f, &w)) {
        if (f != 1) {  // tensor_type
          type.Skip(w);
          continue;
        }
        type.Expect(w, 2, "tensor_type");
        Reader tt = type.Sub("tensor_type");
        while (tt.Next(&f, &w)) {
          if (f == 1) {
            tt.Expect(w, 0, "elem_type");
            v.elem_type = static_cast<int32_t>(tt.Varint());
          } else if (f == 2) {
            tt.Expect(w, 2, "shape");
            Reader shape = tt.Sub("shape");
            while (shape.Next(&f, &w)) {
              if (f != 1) {
                shape.Skip(w);
                continue;
              }
              shape.Expect(w, 2, "dim");
              Reader dim = shape.Sub("dim");
              int64_t value = -1;
              while (dim.Next(&f, &w)) {
                if (f == 1) {
                  dim.Expect(w, 0, "dim_value");
                  value = static_cast<int64_t>(dim.Varint());
                } else {
                  dim.Skip(w);  // dim_param: symbolic, left at -1
                }
              }
              v.dims.push_back(value);
            }
          } else {
            tt.Skip(w);
          }
        }
      }
    } else {
      r.Skip(w);
    }
  }
  return v;
}

}  // namespace

size_t OnnxTensor::Count() const {
  size_t n = 1;
  for (int64_t d : dims) n *= static_cast<size_t>(d);
  return n;
}

const OnnxAttribute* OnnxNode::Find(const std::string& attr) const {
  for (const auto& a : attributes) {
    if (a.name == attr) return &a;
  }
  return nullptr;
}

OnnxGraph ParseOnnx(const std::string& bytes, const std::string& path) {
  OnnxGraph g;
  g.path = path;
  Reader model(bytes.data(), bytes.size(), &path, "ModelProto");
  bool have_graph = false;
  std::vector<OnnxValueInfo> inputs;
  uint32_t f, w;
  while (model.Next(&f, &w)) {
    if (f == 1) {
      model.Expect(w, 0, "ir_version");
      g.ir_version = static_cast<int64_t>(model.Varint());
    } else if (f == 8) {  // opset_import
      model.Expect(w, 2, "opset_import");
      Reader op = model.Sub("opset_import");
      std::string domain;
      int64_t version = 0;
      while (op.Next(&f, &w)) {
        if (f == 1) {
          op.Expect(w, 2, "domain");
          domain = op.Bytes();
        } else if (f == 2) {
          op.Expect(w, 0, "version");
          version = static_cast<int64_t>(op.Varint());
        } else {
          op.Skip(w);
        }
      }
      if (domain.empty() || domain == "ai.onnx") g.opset = version;
    } else if (f == 7) {
      model.Expect(w, 2, "graph");
      have_graph = true;
      Reader graph = model.Sub("graph");
      while (graph.Next(&f, &w)) {
        switch (f) {
          case 1:
            graph.Expect(w, 2, "node");
            g.nodes.push_back(ParseNode(graph.Sub("node")));
            break;
          case 5: {
            graph.Expect(w, 2, "initializer");
            OnnxTensor t = ParseTensor(graph.Sub("initializer"));
            std::string name = t.name;
            g.initializers[name] = std::move(t);
            break;
          }
          case 11:
            graph.Expect(w, 2, "input");
            inputs.push_back(ParseValueInfo(graph.Sub("input")));
            break;
          case 12:
            graph.Expect(w, 2, "output");
            g.outputs.push_back(ParseValueInfo(graph.Sub("output")));
            break;
          case 15:
            graph.Fail("sparse initializers are not supported");
          default:
            graph.Skip(w);
        }
      }
    } else {
      model.Skip(w);
    }
  }
  if (!have_graph || g.nodes.empty()) {
    throw core::Error(path + ": not a valid ONNX file: no graph or no nodes");
  }
  for (auto& in : inputs) {
    if (!g.initializers.count(in.name)) g.inputs.push_back(std::move(in));
  }
  auto check_dims = [&](const OnnxValueInfo& v, const char* what) {
    if (v.dims.empty()) {
      throw core::Error(path + ": graph " + what + " '" + v.name + "' has no shape");
    }
    for (int64_t d : v.dims) {
      if (d <= 0) {
        throw core::Error(path + ": graph " + what + " '" + v.name +
                          "' has a dimension that is not a fixed positive number");
      }
    }
  };
  for (const auto& v : g.inputs) check_dims(v, "input");
  for (const auto& v : g.outputs) check_dims(v, "output");
  return g;
}

OnnxGraph ReadOnnx(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::Error(path + ": cannot open the model file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in && !in.eof()) throw core::Error(path + ": read error");
  return ParseOnnx(ss.str(), path);
}

}  // namespace p2cws::nn
