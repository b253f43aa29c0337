#!/usr/bin/env python3
"""Writes a site file for the same camera at another resolution (docs/SITE.md).

    tools/scale_site.py SITE.yaml WIDTH HEIGHT OUT.yaml

Every pixel value is scaled: `image_size_px`, each point list under a key ending in `_px` or
named `px` (x by WIDTH / old width, y by HEIGHT / old height) and scalar `_px` keys (box heights:
by the y factor). Metres, homography pairs' `m` and everything else stay as they are, so the
ground plane, crosswalks and lanes describe the same scene in the scaled video (the benchmark
makes 1920x1080 from vtest.avi's 768x576 with ffmpeg). YAML anchors are written out expanded.
"""
import sys

import yaml


def scale_points(v, sx, sy, where):
    if isinstance(v, list) and len(v) == 2 and all(isinstance(c, (int, float)) for c in v):
        return [round(v[0] * sx, 2), round(v[1] * sy, 2)]
    if isinstance(v, list):
        return [scale_points(x, sx, sy, where) for x in v]
    sys.exit(f"{where}: expected [x, y] points, got {v!r}")


def walk(node, sx, sy, where):
    if isinstance(node, dict):
        out = {}
        for k, v in node.items():
            at = f"{where}.{k}" if where else str(k)
            if k == "image_size_px":
                out[k] = v  # set by the caller
            elif isinstance(k, str) and (k.endswith("_px") or k == "px"):
                out[k] = round(v * sy, 2) if isinstance(v, (int, float)) else scale_points(v, sx, sy, at)
            else:
                out[k] = walk(v, sx, sy, at)
        return out
    if isinstance(node, list):
        return [walk(x, sx, sy, f"{where}[{i}]") for i, x in enumerate(node)]
    return node


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    src, w, h, dst = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    try:
        with open(src) as f:
            site = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        sys.exit(f"{src}: {e}")
    size = site.get("image_size_px") if isinstance(site, dict) else None
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(c, int) and c > 0 for c in size)):
        sys.exit(f"{src}: image_size_px: expected [width, height]")
    sx, sy = w / size[0], h / size[1]
    out = walk(site, sx, sy, "")
    out["image_size_px"] = [w, h]
    out["name"] = f"{site.get('name', 'site')}-{w}x{h}"
    with open(dst, "w") as f:
        f.write(f"# {src} scaled to {w}x{h} by tools/scale_site.py (x {sx:g}, y {sy:g})\n")
        yaml.safe_dump(out, f, sort_keys=False, default_flow_style=None, width=100)


if __name__ == "__main__":
    main()
