#!/usr/bin/env python3
"""Writes sites/vtest-obu.jsonl: the scripted OBU vehicle of the vtest.avi demo.

vtest.avi shows only parked vans, so the demo's warnings need a vehicle: a car that reports
itself over V2X (an OBU report every 100 ms, docs/WARNINGS.md) and drives the `eastbound` lane
of sites/vtest.yaml through crosswalk cw1 while the people in the video cross there (frames
118-145, t = 11.8-14.5 s: tracks walking across the lane at x 650-740 px).

The car approaches from far west of the view at 30 km/h. The people crossing at t = 11.2-12.0 s
are tracked long enough for a warning at about 12 s, when the car is 25 m short of the crosswalk
(3.0 s away: T_warn at 30 km/h). Its driver reacts in 1.5 s, brakes at 3.4 m/s^2, stops 2.3 m
short of the crosswalk, waits until the crossers are gone (25.5 s), then drives on. The lane is taken from
the site file in pixels and mapped to metres with the same pinhole model the site's ground-plane
pairs come from (camera 6.5 m up, f = 700 px, horizon at v = -15, principal column 384).

Usage: tools/make_vtest_obu.py > sites/vtest-obu.jsonl   (deterministic; no arguments)
"""
import json
import math

HC, F, VH, UC = 6.5, 700.0, -15.0, 384.0
LANE_PX = [(0, 228), (250, 236), (450, 262), (600, 292), (768, 325)]
CROSSWALK_ENTRY_PX = (645, 300.8)  # where the lane meets the crosswalk's west edge


def to_m(u, v):
    return ((u - UC) * HC / (v - VH), F * HC / (v - VH))


lane = [to_m(*p) for p in LANE_PX]
seg = [(lane[i], lane[i + 1]) for i in range(len(lane) - 1)]
lengths = [math.dist(a, b) for a, b in seg]


def at_arc(s):
    """Point and heading (compass deg) at arc length s, extended before the start / past the end."""
    if s < 0:
        (a, b), L = seg[0], lengths[0]
        t = s / L
    else:
        acc = 0.0
        for (a, b), L in zip(seg, lengths):
            if s <= acc + L:
                t = (s - acc) / L
                break
            acc += L
        else:
            (a, b), L = seg[-1], lengths[-1]
            t = 1 + (s - sum(lengths)) / L
    x = a[0] + t * (b[0] - a[0])
    y = a[1] + t * (b[1] - a[1])
    heading = math.degrees(math.atan2(b[0] - a[0], b[1] - a[1])) % 360
    return x, y, heading


def arc_of(p):
    best = None
    acc = 0.0
    for (a, b), L in zip(seg, lengths):
        t = max(0.0, min(1.0, ((p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1])) / L ** 2))
        q = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
        d = math.dist(p, q)
        if best is None or d < best[0]:
            best = (d, acc + t * L)
        acc += L
    return best[1]


V0 = 30 / 3.6          # m/s
DECEL = 3.4            # m/s^2 (AASHTO)
T_WARN, DIST_AT_WARN = 12.0, 25.0  # expected warning time and the car's distance to the crosswalk
REACTION_S = 1.5
T_START, T_END, DT = 4.0, 30.0, 0.1
T_GO = 25.5            # drives on when the crossers are gone (people cross until ~24.6 s)
s_cw = arc_of(to_m(*CROSSWALK_ENTRY_PX))
t_brake = T_WARN + REACTION_S
HALF_LENGTH = 2.25     # the reports give the footprint's centre; distances are to its front
s_brake = s_cw - HALF_LENGTH - DIST_AT_WARN + V0 * REACTION_S
brake_dist = V0 ** 2 / (2 * DECEL)
s_stop = s_brake + brake_dist
s_start = s_brake - V0 * (t_brake - T_START)

t = T_START
while t <= T_END + 1e-9:
    if t <= t_brake:
        s, v = s_start + V0 * (t - T_START), V0
    elif t <= t_brake + V0 / DECEL:
        dt = t - t_brake
        s, v = s_brake + V0 * dt - 0.5 * DECEL * dt * dt, V0 - DECEL * dt
    elif t <= T_GO:
        s, v = s_stop, 0.0
    else:
        dt = t - T_GO  # pulls away at 2 m/s^2 up to 30 km/h
        ta = V0 / 2.0
        s = s_stop + (dt * dt if dt <= ta else ta * ta + V0 * (dt - ta))
        v = min(V0, 2.0 * dt)
    x, y, heading = at_arc(s)
    print(json.dumps({"id": "obu-1", "t_s": round(t, 3), "x_m": round(x, 3), "y_m": round(y, 3),
                      "speed_mps": round(v, 3), "heading_deg": round(heading, 2),
                      "length_m": 4.5, "width_m": 1.8}))
    t += DT
