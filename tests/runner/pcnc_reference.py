#!/usr/bin/env python3
"""A float64 reference of the `pcnc` feature arithmetic for MOT track files (docs/FEATURES.md,
the formulas in src/features/pcnc_features.h), written from the documentation, independently of
the C++ code, for tests/runner/test_extract.cpp: `p2cws extract` must equal it to 1e-9.

  pcnc_reference.py PEDESTRIANS.txt VEHICLES.txt|- FPS "x1,y1,x2,y2;..." OUT.csv

Entrances are given as p1 and p2 in pixels; the site's Table I / II values are the defaults
(person 1.7 m, car 1.5 m, pedestrian speed / 5, vehicle speed / 10, distances / 10, group 5).
Writes frame,ped_id,p_speed,n_group,v_dist,v_angle,v_speed,e_dist,e_angle (nan for undefined).
"""
import math
import sys

H_PED, H_VEH = 1.7, 1.5
N_PED, N_VEH = 5.0, 10.0
DIST_VEH, DIST_CW, GROUP = 10.0, 10.0, 5.0


def read_mot(path):
    """{frame (0-based): [(id, cx, cy, h)]} in file order; boxes 1-based -> 0-based pixels."""
    at = {}
    if path == "-":
        return at
    with open(path) as f:
        for line in f:
            v = line.strip().split(",")
            if len(v) < 6:
                continue
            frame, tid = int(float(v[0])), int(float(v[1]))
            x, y, w, h = float(v[2]) - 1.0, float(v[3]) - 1.0, float(v[4]), float(v[5])
            at.setdefault(frame - 1, []).append((tid, x + w / 2, y + h / 2, h))
    return at


def one_minus_cos(a, b):
    na, nb = math.hypot(*a), math.hypot(*b)
    if na == 0 or nb == 0:
        return math.nan
    return 1.0 - (a[0] * b[0] + a[1] * b[1]) / (na * nb)


def step(prev, tid, c, h, frame, fps, height, norm):
    """Motion against the track's previous row: (d, speed); the first row is (0, 0)."""
    p = prev.get(tid)
    prev[tid] = (c, h, frame)
    if p is None or frame <= p[2]:
        return (0.0, 0.0), 0.0
    d = (c[0] - p[0][0], c[1] - p[0][1])
    speed = math.hypot(*d) * 2.0 * fps * height / ((h + p[1]) * (frame - p[2]) * norm)
    return d, speed


def main():
    peds, vehs = read_mot(sys.argv[1]), read_mot(sys.argv[2])
    fps = float(sys.argv[3])
    entrances = [tuple(float(x) for x in e.split(",")) for e in sys.argv[4].split(";") if e]
    prev_p, prev_v = {}, {}
    out = ["frame,ped_id,p_speed,n_group,v_dist,v_angle,v_speed,e_dist,e_angle"]
    for frame in sorted(set(peds) | set(vehs)):
        vm = []
        for tid, cx, cy, h in vehs.get(frame, []):
            d, s = step(prev_v, tid, (cx, cy), h, frame, fps, H_VEH, N_VEH)
            vm.append(((cx, cy), d, s))
        rows = peds.get(frame, [])
        pm = [step(prev_p, tid, (cx, cy), h, frame, fps, H_PED, N_PED) for tid, cx, cy, h in rows]
        for i, (tid, cx, cy, h) in enumerate(rows):
            d_ped, speed = pm[i]
            group = sum(1 for j, (_, ox, oy, _) in enumerate(rows)
                        if j != i and math.hypot(cx - ox, cy - oy) * H_PED / h < GROUP)
            v_dist, v_angle, v_speed = 0.0, 0.0, 0.0
            if vm:
                dist = [math.hypot(cx - c[0], cy - c[1]) for c, _, _ in vm]
                k = dist.index(min(dist))
                v_dist = math.exp(-dist[k] * H_VEH / (DIST_VEH * h))
                v_angle = one_minus_cos(d_ped, vm[k][1])
                v_speed = vm[k][2] if vm[k][2] >= 0.05 else 0.0
            e_dist, e_angle = 0.0, 0.0
            if entrances:
                dist = [math.hypot(cx - (x1 + x2), cy - (y1 + y2)) for x1, y1, x2, y2 in entrances]
                k = dist.index(min(dist))
                x1, y1, x2, y2 = entrances[k]
                e_dist = math.exp(-dist[k] * H_PED / (DIST_CW * h))
                e_angle = one_minus_cos(d_ped, (x1 - x2, y1 - y2))
            out.append(",".join(repr(x) for x in (frame, tid, speed, group, v_dist, v_angle,
                                                  v_speed, e_dist, e_angle)))
    with open(sys.argv[5], "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
