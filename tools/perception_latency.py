#!/usr/bin/env python3
"""How soon a `p2cws run` sees people, and what the drivers get (docs/WARNINGS.md, "Tentative
pedestrians"): reads a run's frames.jsonl and events.jsonl.

Per pedestrian track that gets a P(crossing):
  first detection  the earliest frame of the chain of person detections that leads into the
                   track's first box, walking back frame by frame (IoU >= 0.3 with the box of the
                   frame after, and not the box of another track in that frame);
  first track      the first frame the track is in `tracks` (any state);
  first scene      the first frame it is in `pedestrians`;
  first P          the first frame its `p_cross` is not empty.
Tracks whose chain starts in the first frame (already in view) are left out.

Per conflict (events.jsonl): its levels in order, the level of its first event at `warning` or
above (what a driver is first sent: advisories are not broadcast), and the lead time of its first
warning-level event (time_to_conflict_s).

Foot-point noise (`--noise`): per pedestrian track, the ground positions (`ground_m`) minus a
straight line fitted over each centred 11-frame window; the RMS of those residuals (one axis),
for windows whose fitted speed is below 0.3 m/s (standing) and above 0.6 m/s (walking).

Usage: tools/perception_latency.py OUT_DIR [--json] [--noise]
"""
import json
import statistics
import sys


def iou(a, b):
    ax2, ay2, bx2, by2 = a[0] + a[2], a[1] + a[3], b[0] + b[2], b[1] + b[3]
    iw = max(0.0, min(ax2, bx2) - max(a[0], b[0]))
    ih = max(0.0, min(ay2, by2) - max(a[1], b[1]))
    inter = iw * ih
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def read_jsonl(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def latencies(frames):
    by_index = {f["frame"]: f for f in frames}
    first_track, first_scene, first_p, first_box = {}, {}, {}, {}
    for f in frames:
        n = f["frame"]
        for t in f["tracks"]:
            if t["class"] != "person" or t["id"] in first_track:
                continue
            first_track[t["id"]] = n
            first_box[t["id"]] = t["box"]
        for p in f.get("pedestrians", []):
            first_scene.setdefault(p["track_id"], n)
            if p["p_cross"]:
                first_p.setdefault(p["track_id"], n)
    rows = []
    for tid, fp in sorted(first_p.items()):
        f0 = first_track[tid]
        box, first_det = first_box[tid], f0
        n = f0 - 1
        while n in by_index:
            f = by_index[n]
            others = [t["box"] for t in f["tracks"] if t["id"] != tid and t["class"] == "person"]
            best, best_iou = None, 0.3
            for d in f["detections"]:
                if d["class"] != "person":
                    continue
                v = iou(d["box"], box)
                if v >= best_iou and not any(iou(d["box"], o) >= 0.5 for o in others):
                    best, best_iou = d, v
            if best is None:
                break
            box, first_det = best["box"], n
            n -= 1
        if first_det == frames[0]["frame"]:
            continue
        rows.append({"track_id": tid, "first_detection": first_det, "first_track": f0,
                     "first_scene": first_scene[tid], "first_p": fp,
                     "latency_frames": fp - first_det})
    return rows


def conflicts(events):
    order = {"advisory": 1, "warning": 2, "imminent": 3}
    by_id = {}
    for e in events:
        c = by_id.setdefault(e["conflict_id"], {"conflict_id": e["conflict_id"], "levels": [],
                                                "first_sent": None, "lead_s": None,
                                                "pedestrian": e["pedestrian"]["id"],
                                                "vehicle": e["vehicle"].get("label",
                                                                            e["vehicle"]["id"]),
                                                "first_t_s": e["t_us"] * 1e-6,
                                                "tentative_events": 0})
        if e["kind"] == "cancel":
            continue
        c["tentative_events"] += 1 if e.get("tentative") else 0
        lv = e["level"]
        if not c["levels"] or c["levels"][-1] != lv:
            c["levels"].append(lv)
        if order.get(lv, 0) >= 2 and c["first_sent"] is None:
            c["first_sent"] = lv
            c["lead_s"] = round(e["conflict"]["time_to_conflict_s"], 3)
            c["warned_t_s"] = e["t_us"] * 1e-6
    for c in by_id.values():
        c["max_level"] = max(c["levels"], key=lambda x: order[x]) if c["levels"] else "none"
    return list(by_id.values())


def foot_noise(frames, half=5):
    series = {}
    for f in frames:
        for p in f.get("pedestrians", []):
            if p.get("ground_m"):
                series.setdefault(p["track_id"], []).append((f["t_us"] * 1e-6, p["ground_m"]))
    res = {"standing": [], "walking": []}
    for pts in series.values():
        for i in range(half, len(pts) - half):
            w = pts[i - half:i + half + 1]
            if w[-1][0] - w[0][0] > (2 * half + 0.5) * (w[1][0] - w[0][0]):
                continue  # a gap in the window
            ts = [t for t, _ in w]
            tm = sum(ts) / len(ts)
            den = sum((t - tm) ** 2 for t in ts)
            fit, v = [], []
            for k in (0, 1):
                ys = [q[k] for _, q in w]
                ym = sum(ys) / len(ys)
                b = sum((t - tm) * (y - ym) for t, y in zip(ts, ys)) / den
                v.append(b)
                fit.append(pts[i][1][k] - (ym + b * (pts[i][0] - tm)))
            speed = (v[0] ** 2 + v[1] ** 2) ** 0.5
            key = "standing" if speed < 0.3 else "walking" if speed > 0.6 else None
            if key:
                res[key].extend(fit)
    out = {}
    for k, r in res.items():
        out[k] = {"n": len(r), "rms_m": round((sum(x * x for x in r) / len(r)) ** 0.5, 4)
                  if r else None}
    return out


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if len(args) != 1:
        sys.exit(__doc__)
    out = args[0]
    rows = latencies(read_jsonl(out + "/frames.jsonl"))
    cs = conflicts(read_jsonl(out + "/events.jsonl"))
    lat = [r["latency_frames"] for r in rows]
    sent = [c for c in cs if c["first_sent"]]
    summary = {
        "tracks_with_p": len(rows),
        "latency_frames_median": statistics.median(lat) if lat else None,
        "latency_frames_mean": round(statistics.mean(lat), 3) if lat else None,
        "latency_frames_max": max(lat) if lat else None,
        "conflicts": len(cs),
        "conflicts_by_max_level": {lv: sum(c["max_level"] == lv for c in cs)
                                   for lv in ("advisory", "warning", "imminent")},
        "first_sent_warning": sum(c["first_sent"] == "warning" for c in sent),
        "first_sent_imminent": sum(c["first_sent"] == "imminent" for c in sent),
        "lead_s_median": statistics.median([c["lead_s"] for c in sent]) if sent else None,
        "tentative_events": sum(c["tentative_events"] for c in cs),
    }
    if "--noise" in sys.argv:
        summary["foot_noise"] = foot_noise(read_jsonl(out + "/frames.jsonl"))
    if "--json" in sys.argv:
        print(json.dumps({"summary": summary, "tracks": rows, "conflicts": cs}, indent=1))
        return
    print("track first_det first_track first_scene first_p latency")
    for r in rows:
        print(f'{r["track_id"]:5d} {r["first_detection"]:9d} {r["first_track"]:11d} '
              f'{r["first_scene"]:11d} {r["first_p"]:7d} {r["latency_frames"]:7d}')
    print("conflict ped vehicle first_t levels first_sent lead_s")
    for c in cs:
        print(f'{c["conflict_id"]:8d} {c["pedestrian"]:4} {c["vehicle"]!s:8} '
              f'{c["first_t_s"]:7.2f} {">".join(c["levels"]):30s} {c["first_sent"]!s:9s} '
              f'{c["lead_s"]}')
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
