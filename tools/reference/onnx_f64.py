#!/usr/bin/python3
"""An independent float64 evaluation of our converted ONNX files (numpy only), to tell rounding
from error: how far each float32 implementation (TF.js, OpenCV DNN, XNNPACK) is from the exact
result of the same graph. Covers the operators tools/tfjs2onnx.py emits for the shipped models:
Conv (groups 1 and depthwise), Clip, Relu, Add, Mul, Sigmoid, Pad (constant), MaxPool (no pads),
GlobalAveragePool, Concat, Resize (linear: asymmetric, half_pixel, align_corners; TF clamping),
Reshape, Transpose. Slow (seconds per model) and for checks only.

Usage: /usr/bin/python3 tools/reference/onnx_f64.py MODEL.onnx INPUT.f32 OUT.f64
  INPUT.f32: the input as float32 NHWC raw (bench_nn --make-inputs writes the fixture inputs);
  OUT.f64: every graph output in order, float64 raw. Compare with `bench_nn --dump` output.
"""
import sys

import numpy as np
import onnx
from onnx import numpy_helper


def attrs(node):
    return {a.name: onnx.helper.get_attribute_value(a) for a in node.attribute}


def conv(x, w, b, a):
    pt, pl, pb, pr = a.get("pads", [0, 0, 0, 0])
    sh, sw = a.get("strides", [1, 1])
    dh, dw = a.get("dilations", [1, 1])
    groups = a.get("group", 1)
    kh, kw = w.shape[2:]
    x = np.pad(x, ((0, 0), (0, 0), (pt, pb), (pl, pr)))
    oh = (x.shape[2] - dh * (kh - 1) - 1) // sh + 1
    ow = (x.shape[3] - dw * (kw - 1) - 1) // sw + 1
    out = np.zeros((1, w.shape[0], oh, ow))
    cin = x.shape[1]
    for ky in range(kh):
        for kx in range(kw):
            y0, x0 = ky * dh, kx * dw
            xs = x[0, :, y0:y0 + sh * (oh - 1) + 1:sh, x0:x0 + sw * (ow - 1) + 1:sw]
            if groups == 1:
                out[0] += np.tensordot(w[:, :, ky, kx], xs, axes=(1, 0))
            elif groups == cin and w.shape[1] == 1:
                m = w.shape[0] // groups
                out[0] += w[:, 0, ky, kx][:, None, None] * np.repeat(xs, m, axis=0)
            else:
                raise ValueError(f"grouped convolution with {groups} groups")
    return out + b[None, :, None, None]


def resize(x, sizes, mode):
    h0, w0 = x.shape[2:]
    h1, w1 = int(sizes[2]), int(sizes[3])

    def coords(o, i):
        if mode == "asymmetric":
            c = np.arange(o) * (i / o)
        elif mode == "half_pixel":
            c = (np.arange(o) + 0.5) * (i / o) - 0.5
        elif mode == "align_corners":
            c = np.arange(o) * ((i - 1) / (o - 1)) if o > 1 else np.zeros(o)
        else:
            raise ValueError(mode)
        c = np.clip(c, 0, i - 1)
        lo = np.floor(c).astype(int)
        return lo, np.minimum(lo + 1, i - 1), c - lo

    yl, yh, fy = coords(h1, h0)
    xl, xh, fx = coords(w1, w0)
    top = x[:, :, yl, :] * (1 - fy)[None, None, :, None] + x[:, :, yh, :] * fy[None, None, :, None]
    return top[:, :, :, xl] * (1 - fx) + top[:, :, :, xh] * fx


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    m = onnx.load(argv[1])
    init = {}
    for t in m.graph.initializer:
        a = numpy_helper.to_array(t)
        init[t.name] = a if a.dtype == np.int64 else a.astype(np.float64)
    dims = [d.dim_value for d in m.graph.input[0].type.tensor_type.shape.dim]
    _, c, h, w = dims
    x = np.fromfile(argv[2], "<f4").astype(np.float64).reshape(h, w, c)
    env = {m.graph.input[0].name: x.transpose(2, 0, 1)[None]}
    for n in m.graph.node:
        a = attrs(n)

        def arg(i):
            return env[n.input[i]] if n.input[i] in env else init[n.input[i]]

        op = n.op_type
        if op == "Conv":
            w_ = init[n.input[1]]
            b_ = init[n.input[2]] if len(n.input) > 2 else np.zeros(w_.shape[0])
            y = conv(arg(0), w_, b_, a)
        elif op == "Clip":
            y = np.clip(arg(0), a.get("min", -np.inf), a.get("max", np.inf))
        elif op == "Relu":
            y = np.maximum(arg(0), 0)
        elif op == "Add":
            y = arg(0) + arg(1)
        elif op == "Mul":
            y = arg(0) * arg(1)
        elif op == "Sigmoid":
            y = 1 / (1 + np.exp(-arg(0)))
        elif op == "Pad":
            p = init[n.input[1]]
            r = len(p) // 2
            y = np.pad(arg(0), [(p[i], p[i + r]) for i in range(r)])
        elif op == "MaxPool":
            xx = arg(0)
            k, s = a["kernel_shape"], a.get("strides", [1, 1])
            if any(a.get("pads", [0, 0, 0, 0])):
                raise ValueError("MaxPool with pads")
            oh = (xx.shape[2] - k[0]) // s[0] + 1
            ow = (xx.shape[3] - k[1]) // s[1] + 1
            y = np.full((1, xx.shape[1], oh, ow), -np.inf)
            for ky in range(k[0]):
                for kx in range(k[1]):
                    y = np.maximum(y, xx[:, :, ky:ky + s[0] * (oh - 1) + 1:s[0], kx:kx + s[1] * (ow - 1) + 1:s[1]])
        elif op == "GlobalAveragePool":
            y = arg(0).mean(axis=(2, 3), keepdims=True)
        elif op == "Concat":
            y = np.concatenate([arg(i) for i in range(len(n.input))], axis=a["axis"])
        elif op == "Resize":
            y = resize(arg(0), init[n.input[3]], a["coordinate_transformation_mode"].decode())
        elif op == "Reshape":
            y = arg(0).reshape(init[n.input[1]])
        elif op == "Transpose":
            y = arg(0).transpose(a["perm"])
        else:
            raise ValueError(f"operator {op} is not covered")
        env[n.output[0]] = y
    np.concatenate([env[o.name].reshape(-1) for o in m.graph.output]).tofile(argv[3])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
