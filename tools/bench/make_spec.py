#!/usr/bin/python3
"""Writes the benchmark spec for tools/bench/bench_peers.py from models/manifest: per model its
converted ONNX file, the ONNX Runtime variant, the input tensor, and (native input sizes only) the
original TF.js graph with the output nodes our conversion keeps.

Usage: /usr/bin/python3 tools/bench/make_spec.py MODEL_DIR ORT_DIR INPUT_DIR PKG_MODELS_DIR OUT.json
"""
import json
import os
import sys

import onnx
from onnx import shape_inference

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import manifest  # noqa: E402  (tools/manifest.py)

ORDER = ["blazepose-lite", "blazepose-full", "blazepose-heavy", "centernet", "centernet-384",
         "centernet-320"]
LABELS = {"blazepose-lite": "BlazePose lite", "blazepose-full": "BlazePose full",
          "blazepose-heavy": "BlazePose heavy", "centernet": "CenterNet 512",
          "centernet-384": "CenterNet 384", "centernet-320": "CenterNet 320"}


def multiply_adds(path):
    """Multiply-adds of one inference: every Conv (out elements x in channels per group x kernel
    area) and Gemm/MatMul, from ONNX shape inference; the roofline's work (2 flops each)."""
    model = shape_inference.infer_shapes(onnx.load(path))
    g = model.graph
    shapes = {}
    for v in list(g.value_info) + list(g.output) + list(g.input):
        dims = [d.dim_value for d in v.type.tensor_type.shape.dim]
        if dims and all(d > 0 for d in dims):
            shapes[v.name] = dims
    init = {t.name: list(t.dims) for t in g.initializer}
    total = 0
    for n in g.node:
        if n.op_type == "Conv" and n.output[0] in shapes and n.input[1] in init:
            out = shapes[n.output[0]]
            w = init[n.input[1]]  # [O, I/groups, kh, kw]
            total += out[0] * out[1] * out[2] * out[3] * w[1] * w[2] * w[3]
        elif n.op_type in ("Gemm", "MatMul") and n.output[0] in shapes:
            b = init.get(n.input[1]) or shapes.get(n.input[1])
            if b:
                out = shapes[n.output[0]]
                k = b[0] if n.op_type == "MatMul" or not any(
                    a.name == "transB" and a.i for a in n.attribute) else b[1]
                elems = 1
                for d in out:
                    elems *= d
                total += elems * k
    return total


def main(argv):
    if len(argv) != 6:
        print(__doc__, file=sys.stderr)
        return 2
    model_dir, ort_dir, input_dir, pkg, out = argv[1:]
    doc = manifest.load(manifest.DEFAULT_MANIFEST)
    spec = {"order": ORDER, "models": {}}
    for name in ORDER:
        m = manifest.model_entry(doc, name)
        _, _, h, w = m["input"]["shape"]
        entry = {
            "label": LABELS[name],
            "onnx": os.path.join(model_dir, m["onnx"]),
            "ort_onnx": os.path.join(ort_dir, m["onnx"]),
            "input": os.path.join(input_dir, (f"centernet-{h}" if m["task"] == "detection" else "blazepose") + ".f32"),
            "input_nhwc": [1, h, w, 3],
            "multiply_adds": multiply_adds(os.path.join(model_dir, m["onnx"])),
        }
        if m.get("input_size_override") is not True:
            entry["tfjs_json"] = os.path.join(pkg, m["source"]["json"])
            entry["tfjs_outputs"] = [o["tf_node"] for o in m["outputs"]]
        spec["models"][name] = entry
    # Variants of our XNNPACK backend, run only when asked for (--models ... --runners xnnpack):
    # CenterNet with its concatenations as Pad + Add instead of strided copies, and BlazePose
    # with four crops per run (ms per run of four).
    spec["models"]["centernet-padadd"] = dict(spec["models"]["centernet"], concat="pad_add",
                                              label="CenterNet 512, concat as Pad + Add")
    spec["models"]["centernet-padadd"].pop("tfjs_json")
    for v in ("lite", "full"):
        spec["models"][f"blazepose-{v}-batch4"] = dict(
            spec["models"][f"blazepose-{v}"], batch=4, label=f"BlazePose {v}, 4 crops per run")
        spec["models"][f"blazepose-{v}-batch4"].pop("tfjs_json")
    # ... and every layer on XNNPACK's kernels, none on ours (nn/pointwise.h, nn/depthwise.h).
    for name in ("blazepose-lite", "blazepose-full", "centernet"):
        spec["models"][f"{name}-xnnpack-only"] = dict(
            spec["models"][name], own_kernels=False,
            label=spec["models"][name]["label"] + ", XNNPACK's kernels only")
        spec["models"][f"{name}-xnnpack-only"].pop("tfjs_json", None)
    with open(out, "w") as f:
        json.dump(spec, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
