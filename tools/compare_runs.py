#!/usr/bin/env python3
"""Agreement of two `p2cws run` outputs on the same video (docs/PERFORMANCE.md).

    tools/compare_runs.py REFERENCE_DIR OTHER_DIR [--iou 0.5] [--json]

The reference is normally the 512-input, BlazePose-full run; the other a cheaper configuration
(a smaller detector input, the lite pose model). Without ground truth for whole sequences this
says how much of what the reference reports the other one still reports, frame by frame:

* pedestrians: the reference's reported pedestrians (track boxes in frames.jsonl) with a
  pedestrian of the other run in the same frame at IoU >= --iou, by box height (small = far);
  and the other way round;
* P(crossing): mean absolute difference over the matched pairs with a value in both;
* warnings: conflicts and the first time each reached the `warning` / `imminent` level.
"""
import argparse
import json
import sys
from pathlib import Path

HEIGHT_BINS = [(0, 40), (40, 70), (70, 100), (100, 10000)]


def load_frames(folder):
    path = Path(folder) / "frames.jsonl"
    frames = {}
    try:
        with open(path) as f:
            for n, line in enumerate(f, 1):
                try:
                    j = json.loads(line)
                except json.JSONDecodeError as e:
                    sys.exit(f"{path}:{n}: not JSON ({e})")
                frames[j["frame"]] = j.get("pedestrians", [])
    except OSError as e:
        sys.exit(f"{path}: {e.strerror}")
    return frames


def load_events(folder):
    path = Path(folder) / "events.jsonl"
    if not path.exists():
        return []
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def iou(a, b):
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    w = min(ax + aw, bx + bw) - max(ax, bx)
    h = min(ay + ah, by + bh) - max(ay, by)
    if w <= 0 or h <= 0:
        return 0.0
    inter = w * h
    return inter / (aw * ah + bw * bh - inter)


def match(ref, other, threshold):
    """Greedy one-to-one matching by IoU; returns pairs (i, j)."""
    cand = sorted(((iou(r["box"], o["box"]), i, j) for i, r in enumerate(ref)
                   for j, o in enumerate(other)), reverse=True)
    used_r, used_o, pairs = set(), set(), []
    for v, i, j in cand:
        if v < threshold:
            break
        if i in used_r or j in used_o:
            continue
        used_r.add(i)
        used_o.add(j)
        pairs.append((i, j))
    return pairs


def warnings_summary(events):
    first = {}
    for e in events:
        cid = e["conflict_id"]
        c = first.setdefault(cid, {"new_s": e["t_us"] / 1e6, "warning_s": None, "imminent_s": None})
        if e["kind"] == "cancel":
            continue
        for level in ("warning", "imminent"):
            key = level + "_s"
            rank = {"advisory": 1, "warning": 2, "imminent": 3}
            if rank.get(e["level"], 0) >= rank[level] and c[key] is None:
                c[key] = e["t_us"] / 1e6
    return [first[k] for k in sorted(first)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("reference")
    ap.add_argument("other")
    ap.add_argument("--iou", type=float, default=0.5)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    ref, oth = load_frames(a.reference), load_frames(a.other)
    common = sorted(set(ref) & set(oth))
    if not common:
        sys.exit("no frame in common: not runs of the same video?")
    bins = {b: [0, 0] for b in HEIGHT_BINS}  # reference pedestrians: [total, found]
    other_total = other_found = 0
    dp, n_dp = 0.0, 0
    for k in common:
        r, o = ref[k], oth[k]
        pairs = match(r, o, a.iou)
        found = {i for i, _ in pairs}
        for i, p in enumerate(r):
            h = p["box"][3]
            for b in HEIGHT_BINS:
                if b[0] <= h < b[1]:
                    bins[b][0] += 1
                    bins[b][1] += i in found
        other_total += len(o)
        other_found += len(pairs)
        for i, j in pairs:
            if r[i]["p_cross"] and o[j]["p_cross"]:
                dp += abs(r[i]["p_cross"][0] - o[j]["p_cross"][0])
                n_dp += 1
    ref_total = sum(v[0] for v in bins.values())
    ref_found = sum(v[1] for v in bins.values())
    out = {
        "frames": len(common),
        "reference_pedestrians": ref_total,
        "found_in_other": ref_found,
        "recall_vs_reference": ref_found / ref_total if ref_total else None,
        "by_height_px": {f"{b[0]}-{b[1] if b[1] < 10000 else ''}": {
            "reference": v[0], "found": v[1], "fraction": v[1] / v[0] if v[0] else None}
            for b, v in bins.items()},
        "other_pedestrians": other_total,
        "precision_vs_reference": other_found / other_total if other_total else None,
        "p_cross_mean_abs_diff": dp / n_dp if n_dp else None,
        "p_cross_pairs": n_dp,
        "warnings_reference": warnings_summary(load_events(a.reference)),
        "warnings_other": warnings_summary(load_events(a.other)),
    }
    if a.json:
        print(json.dumps(out, indent=2))
        return
    print(f"{out['frames']} frames; reference pedestrians {ref_total}, found in the other run "
          f"{ref_found} ({100 * (out['recall_vs_reference'] or 0):.1f} %)")
    for name, v in out["by_height_px"].items():
        frac = "n/a" if v["fraction"] is None else f"{100 * v['fraction']:.1f} %"
        print(f"  box height {name:>8} px: {v['found']:5d} / {v['reference']:5d}  {frac}")
    print(f"other run's pedestrians matched by the reference: {other_found} / {other_total} "
          f"({100 * (out['precision_vs_reference'] or 0):.1f} %)")
    if n_dp:
        print(f"P(crossing) mean |difference| over {n_dp} matched pairs: "
              f"{out['p_cross_mean_abs_diff']:.3f}")
    for name in ("reference", "other"):
        ws = out["warnings_" + name]
        print(f"conflicts ({name}): {len(ws)}; first warning / imminent at " +
              ", ".join(f"{w['warning_s'] if w['warning_s'] is not None else '-'}"
                        f"/{w['imminent_s'] if w['imminent_s'] is not None else '-'} s"
                        for w in ws))


if __name__ == "__main__":
    main()
