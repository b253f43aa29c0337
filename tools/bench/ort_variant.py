#!/usr/bin/python3
"""Writes the ONNX Runtime variant of a converted model: every Clip with min/max *attributes*
(the Clip-6 form OpenCV 4.6 needs, docs/MODELS.md step 6) becomes the opset-11 form with min/max
*inputs*, which ONNX Runtime requires. Nothing else changes.

Usage: /usr/bin/python3 tools/bench/ort_variant.py IN.onnx OUT.onnx
"""
import os
import sys

import numpy as np
import onnx
from onnx import numpy_helper


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    model = onnx.load(argv[1])
    extra = []
    for node in model.graph.node:
        if node.op_type != "Clip" or not node.attribute:
            continue
        vals = {a.name: a.f for a in node.attribute}
        if set(vals) - {"min", "max"}:
            print(f"ort_variant: {argv[1]}: Clip '{node.name}' has attributes {sorted(vals)}",
                  file=sys.stderr)
            return 1
        del node.attribute[:]
        for key, default in (("min", -np.inf), ("max", np.inf)):
            name = f"{node.name}/__ort_{key}"
            extra.append(numpy_helper.from_array(np.array(vals.get(key, default), np.float32), name))
            node.input.append(name)
    model.graph.initializer.extend(extra)
    onnx.checker.check_model(model)
    tmp = argv[2] + ".tmp"
    onnx.save(model, tmp)
    os.replace(tmp, argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
