// OnnxGraph — the parts of an ONNX file that P2CWS's own converter (tools/tfjs2onnx.py) writes,
// read by a minimal protobuf decoder (no protobuf or onnx library needed).
//
// Inputs:  an .onnx file (ModelProto, IR 6 / opset 11, weights as initializers with raw_data or
//          typed fields; float32 and int64 tensors).
// Outputs: OnnxGraph — nodes in file order (the converter writes them topologically), initializers
//          by name, graph inputs (initializers excluded) and outputs with their declared shapes.
// Errors:  core::Error naming the file and what is wrong: not a protobuf message, truncated,
//          unsupported wire type, external data, an unknown tensor data type on a used tensor,
//          a dimension that is not a fixed positive number.
// Example:
//   nn::OnnxGraph g = nn::ReadOnnx("models/cache/blazepose-lite.onnx");
//   for (const auto& n : g.nodes) std::cout << n.op_type << " " << n.outputs[0] << "\n";
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace p2cws::nn {

// A constant tensor (initializer or attribute value). Data is widened: float tensors in
// `floats`, integer tensors (int32, int64) in `ints`.
struct OnnxTensor {
  std::string name;
  std::vector<int64_t> dims;
  int32_t data_type = 0;  // ONNX TensorProto.DataType: 1 FLOAT, 6 INT32, 7 INT64
  std::vector<float> floats;
  std::vector<int64_t> ints;
  size_t Count() const;
};

struct OnnxAttribute {
  std::string name;
  int32_t type =
      0;  // AttributeProto.AttributeType: 1 FLOAT, 2 INT, 3 STRING, 4 TENSOR, 6 FLOATS, 7 INTS
  float f = 0;
  int64_t i = 0;
  std::string s;
  std::vector<float> floats;
  std::vector<int64_t> ints;
  OnnxTensor t;
};

struct OnnxNode {
  std::string name, op_type, domain;
  std::vector<std::string> inputs, outputs;
  std::vector<OnnxAttribute> attributes;
  const OnnxAttribute* Find(const std::string& attr) const;  // nullptr when absent
};

struct OnnxValueInfo {
  std::string name;
  int32_t elem_type = 0;
  std::vector<int64_t> dims;  // every dimension fixed (dim_value > 0)
};

struct OnnxGraph {
  std::string path;  // for messages
  int64_t ir_version = 0;
  int64_t opset = 0;  // of the default domain
  std::vector<OnnxNode> nodes;
  std::map<std::string, OnnxTensor> initializers;
  std::vector<OnnxValueInfo> inputs;  // runtime inputs only
  std::vector<OnnxValueInfo> outputs;
};

OnnxGraph ReadOnnx(const std::string& path);
// The same from bytes already in memory (`path` only names them in messages).
OnnxGraph ParseOnnx(const std::string& bytes, const std::string& path);

}  // namespace p2cws::nn
