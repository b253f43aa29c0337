#!/usr/bin/env python3
"""Writes the warning engine's own conflict scenarios (tests/scenarios/*.yaml).

Every scenario is scripted from kinematics, and its expectation is derived here from the same
kinematics and the decision rule of docs/WARNINGS.md; the derivation is written into each file's
description. Run from anywhere: python3 tests/scenarios/make_scenarios.py (standard library only).

Conventions (all scenarios):
  * site metres, x east, y north; the main road runs east-west, y in [-3.5, 3.5], two 3.5 m
    lanes (eastbound centre y = -1.75, westbound y = +1.75), crosswalk cw1 at x in [-2, 2];
  * vehicles 4.5 m x 1.8 m (Euro NCAP-sized car), their path is the footprint centre;
  * "conflict_s" is when the vehicle's front reaches the pedestrian's centre at the impact point
    (the collision that would happen without braking);
  * T_warn(v) = 1.5 + v / (2 * 3.4) + 0.3 s and T_imm(v) = 1.2 + v / 8 s (docs/WARNINGS.md);
  * a warning is due when the time to conflict falls to T_warn(v); it can come up to one tick
    (1 / rate_hz) plus one prediction step (0.05 s) after that instant, because the engine
    decides at ticks and samples predictions every 0.05 s: by_s = due + 1/15 + 0.05 (at 15 Hz);
  * where the conflict only becomes observable later (a pedestrian appears or stops), by_s is
    that time plus an observation allowance stated in the file.
"""

import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
KMH = 1 / 3.6
L, W = 4.5, 1.8
RATE = 15
STEP = 0.05
ALLOW = 1 / RATE + STEP  # one tick plus one prediction step


def t_warn(v):
    return 1.5 + v / (2 * 3.4) + 0.3


def t_imm(v):
    return 1.2 + v / 8


def f(x):
    s = f"{x:.4f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def pts(points):
    return "[" + ", ".join("[" + ", ".join(f(c) for c in p) + "]" for p in points) + "]"


MAIN_SITE = {
    "crosswalks": [("cw1", [(-2, -3.5), (2, -3.5), (2, 3.5), (-2, 3.5)])],
    "roads": [("main", [(-200, -3.5), (80, -3.5), (80, 3.5), (-200, 3.5)])],
    "lanes": [("eastbound", [(-200, -1.75), (80, -1.75)], 3.5),
              ("westbound", [(80, 1.75), (-200, 1.75)], 3.5)],
}


class Scenario:
    def __init__(self, file, name, description, site=MAIN_SITE, noise=0.0, seed=7, rate=RATE):
        self.file, self.name, self.description = file, name, description
        self.site, self.noise, self.seed, self.rate = site, noise, seed, rate
        self.peds, self.vehs, self.expect = [], [], {}

    def ped(self, pid, path, p_cross=None):
        self.peds.append((pid, path, p_cross))

    def veh(self, vid, path, length=None, width=None, indicator=None):
        self.vehs.append((vid, path, length, width, indicator))

    def write(self):
        out = [f"name: \"{self.name}\"", "description: |"]
        out += ["  " + line if line else "" for line in self.description.strip().split("\n")]
        out += [f"rate_hz: {self.rate}", f"noise_m: {f(self.noise)}", f"seed: {self.seed}", "site:"]
        out.append("  crosswalks:")
        for cid, poly, *group in self.site["crosswalks"]:
            g = f", signal_group: {group[0]}" if group and group[0] is not None else ""
            out.append(f"    - {{id: {cid}, polygon_m: {pts(poly)}{g}}}")
        if not self.site["crosswalks"]:
            out[-1] = "  crosswalks: []"
        out.append("  roads:")
        for rid, poly in self.site["roads"]:
            out.append(f"    - {{id: {rid}, polygon_m: {pts(poly)}}}")
        out.append("  lanes:")
        for lid, line, width, *extra in self.site["lanes"]:
            keys = ""
            for k, v in (extra[0] if extra else {}).items():
                if v is None:
                    continue
                text = ("[" + ", ".join(v) + "]" if k == "next" else
                        pts(v) if k == "stop_line_m" else str(v))
                keys += f", {k}: {text}"
            out.append(f"    - {{id: {lid}, centerline_m: {pts(line)}, width_m: {f(width)}{keys}}}")
        if getattr(self, "signals", None):
            out.append("signals:")
            for group, phases in self.signals:
                ph = ", ".join(f"[{f(t)}, {state}]" for t, state in phases)
                out.append(f"  - {{group: {group}, phases: [{ph}]}}")
        out.append("pedestrians:")
        for pid, path, pc in self.peds:
            out.append(f"  - id: {pid}")
            out.append(f"    path: {pts(path)}")
            if pc:
                out.append(f"    p_cross: {pts(pc)}")
        if not self.peds:
            out[-1] = "pedestrians: []"
        out.append("vehicles:")
        for vid, path, length, width, indicator in self.vehs:
            out.append(f"  - id: {vid}")
            out.append(f"    path: {pts(path)}")
            if length:
                out.append(f"    length_m: {f(length)}")
            if width:
                out.append(f"    width_m: {f(width)}")
            if indicator:
                out.append(f"    indicator: {indicator}")
        out.append("expect:")
        for k in ("warn", "pedestrian", "vehicle", "by_s", "conflict_s"):
            if k in self.expect:
                v = self.expect[k]
                out.append(f"  {k}: " + ("true" if v is True else "false" if v is False else
                                        str(v) if isinstance(v, int) else f(v)))
        with open(os.path.join(HERE, self.file), "w") as fh:
            fh.write("# Generated by make_scenarios.py (edit there, not here).\n")
            fh.write("\n".join(out) + "\n")


def eastbound_car(v, x_impact, t_conflict, t0=0.0, t1=None, y=-1.75):
    """Constant-speed car whose front reaches x_impact at t_conflict."""
    t1 = t_conflict + 3 if t1 is None else t1
    x = lambda t: x_impact - L / 2 - v * (t_conflict - t)
    return [(t0, x(t0), y), (t1, x(t1), y)]


def westbound_car(v, x_impact, t_conflict, t0=0.0, t1=None, y=1.75):
    t1 = t_conflict + 3 if t1 is None else t1
    x = lambda t: x_impact + L / 2 + v * (t_conflict - t)
    return [(t0, x(t0), y), (t1, x(t1), y)]


def walker(p_at, t_at, vel, t0, t1):
    """Straight walk at velocity vel through point p_at at time t_at, observed t0..t1."""
    at = lambda t: (t, p_at[0] + vel[0] * (t - t_at), p_at[1] + vel[1] * (t - t_at))
    return [at(t0), at(t1)]


def warn_due(t_conflict, v):
    return t_conflict - t_warn(v)


def crossing(file, name, side, v_kmh, impact_frac, ped_kmh, tc=8.0, t_ped=2.0, noise=0.0,
             seed=7, extra=""):
    """Euro NCAP AEB VRU-like crossing (CPNA: nearside adult 5 km/h, CPFA: farside 8 km/h)."""
    v, vp = v_kmh * KMH, ped_kmh * KMH
    # Impact point: impact_frac of the car's width from the side the pedestrian comes from.
    if side == "near":  # from the south kerb, walking north into the eastbound lane
        y_imp = -1.75 - W / 2 + impact_frac * W
        vel = (0, vp)
    else:  # from the north, across the (empty) westbound lane
        y_imp = -1.75 + W / 2 - impact_frac * W
        vel = (0, -vp)
    due = warn_due(tc, v)
    by = due + ALLOW + extra_allow(noise)
    s = Scenario(file, name, "", noise=noise, seed=seed)
    y0 = y_imp + vel[1] * (t_ped - tc)
    s.ped(1, walker((0, y_imp), tc, vel, t_ped, tc + (8 if side == "near" else 6) / vp))
    s.veh(1, eastbound_car(v, 0.0, tc))
    x_due = -L / 2 - v * t_warn(v)
    s.description = f"""
{'Near' if side == 'near' else 'Far'}-side adult crossing (Euro NCAP AEB VRU {'CPNA' if side == 'near' else 'CPFA'}-{int(impact_frac * 100)}):
an eastbound car at {v_kmh:g} km/h ({v:.3f} m/s) in the eastbound lane, a pedestrian walking
{'north from the south' if side == 'near' else 'south from the north'} pavement at {ped_kmh:g} km/h ({vp:.3f} m/s) across
cw1 at x = 0, seen from t = {t_ped:g} s at y = {y0:.2f} m. Impact point {int(impact_frac * 100)} % of the car's
width from the {'near' if side == 'near' else 'far'} side: y = {y_imp:.2f} m, reached at t = {tc:g} s, when the car's
front reaches x = 0 (conflict_s).
T_warn({v:.3f}) = 1.5 + {v:.3f}/6.8 + 0.3 = {t_warn(v):.3f} s: the warning is due at
{tc:g} - {t_warn(v):.3f} = {due:.3f} s, with the car's front at x = {x_due:.2f} m ({-x_due:.1f} m from the
pedestrian's line); by_s = {due:.3f} + {ALLOW:.3f} (one tick + one prediction step){extra}
= {by:.2f} s. Imminent (T_imm = {t_imm(v):.3f} s) due at {tc - t_imm(v):.3f} s; advisory
(6 s) from {max(tc - 6, t_ped):.2f} s.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(by, 2),
                "conflict_s": tc}
    return s


def extra_allow(noise):
    # With noisy positions the time to conflict is itself noisy: the car's filtered velocity
    # has sigma ~0.3 m/s at 0.3 m noise (docs/WARNINGS.md noise study), i.e. ~3 % of a ~3.5 s
    # time to conflict = 0.1 s; three sigmas = 0.3 s.
    return 0.3 if noise > 0 else 0.0


def main():
    scenarios = []
    # --- Euro NCAP-like crossings, near and far side, 20-60 km/h ---------------------------------
    scenarios.append(crossing("cpna25_20kmh.yaml", "CPNA-25 20 km/h", "near", 20, 0.25, 5))
    scenarios.append(crossing("cpna25_50kmh.yaml", "CPNA-25 50 km/h", "near", 50, 0.25, 5))
    scenarios.append(crossing("cpna75_40kmh.yaml", "CPNA-75 40 km/h", "near", 40, 0.75, 5))
    scenarios.append(crossing("cpna50_60kmh.yaml", "CPNA-50 60 km/h", "near", 60, 0.50, 5))
    scenarios.append(crossing("cpfa50_20kmh.yaml", "CPFA-50 20 km/h", "far", 20, 0.50, 8))
    scenarios.append(crossing("cpfa50_40kmh.yaml", "CPFA-50 40 km/h", "far", 40, 0.50, 8))
    scenarios.append(crossing("cpfa50_60kmh.yaml", "CPFA-50 60 km/h", "far", 60, 0.50, 8))
    noisy = crossing("noisy_cpna50_40kmh.yaml", "CPNA-50 40 km/h, noise 0.3 m", "near", 40, 0.5,
                     5, noise=0.3, seed=7,
                     extra=" + 0.3 s for the noise (the filtered car speed has sigma ~0.3 m/s at\n"
                           "0.3 m position noise, ~3 % of the time to conflict = 0.1 s; 3 sigma)")
    scenarios.append(noisy)

    # --- Child from behind parked cars (occlusion) ------------------------------------------------
    site = {"crosswalks": [], "roads": [("main", [(-200, -5.5), (80, -5.5), (80, 3.5),
                                                   (-200, 3.5)])],
            "lanes": MAIN_SITE["lanes"]}
    v, vp, tc = 30 * KMH, 5 * KMH, 6.0
    y_appear, x_child = -4.5, 30.0
    t_appear = tc - (y_appear - -1.75) / -vp
    s = Scenario("cpnc50_child_parked_cars_30kmh.yaml", "CPNC-50 child behind parked cars 30 km/h",
                 "", site=site)
    s.ped(1, walker((x_child, -1.75), tc, (0, vp), t_appear, tc + 4))
    s.veh(1, eastbound_car(v, x_child, tc))
    s.veh(2, [(0, x_child - 3.9, -4.5), (tc + 3, x_child - 3.9, -4.5)])  # parked, standing
    s.veh(3, [(0, x_child + 3.9, -4.5), (tc + 3, x_child + 3.9, -4.5)])
    by = t_appear + 0.4
    s.description = f"""
Euro NCAP CPNC-50-like: a child (5 km/h = {vp:.3f} m/s) steps out from the 3.3 m gap between two
parked cars (vehicles 2 and 3, standing in the parking strip y in [-5.5, -3.5]) at x = {x_child:g}
and is first observed at t = {t_appear:.3f} s at y = {y_appear} m (occluded before). The eastbound car
at 30 km/h ({v:.3f} m/s) would hit it at 50 % of its width (y = -1.75) at t = {tc:g} s.
At first sight the time to conflict is {tc - t_appear:.3f} s, below T_imm = {t_imm(v):.3f} s and
T_warn = {t_warn(v):.3f} s: no warning can be on time; the earliest possible one is at first sight
plus the time to observe the motion. Allowance 0.4 s (6 frames at 15 Hz: the filter needs ~4
positions for a velocity, and the conflict must hold for 2 ticks): by_s = {t_appear:.3f} + 0.4 =
{by:.2f} s, and the level is imminent at once. The parked cars never warn (speed 0).
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(by, 2),
                "conflict_s": tc}
    scenarios.append(s)

    # --- Walker along the lane, car from behind ---------------------------------------------------
    v, vp, tc = 40 * KMH, 1.4, 8.0
    x_meet = 20.0
    s = Scenario("walker_along_lane_40kmh.yaml", "Walker along the lane edge, car from behind",
                 "")
    s.ped(1, walker((x_meet, -3.0), tc, (vp, 0), 2.0, tc + 3))
    # The car's front reaches the walker's centre at tc.
    s.veh(1, [(0, x_meet - L / 2 - v * tc + 0, -1.75), (tc + 3, x_meet - L / 2 + v * 3, -1.75)])
    due = warn_due(tc, v)
    s.description = f"""
A pedestrian walks east in the road along the eastbound lane's edge (y = -3.0, at 1.4 m/s); the
eastbound car at 40 km/h ({v:.3f} m/s, centred in its lane, side at y = -2.65) comes from behind.
The disk (r 0.3 m) passes 0.05 m from the car's side: less than sep 0.5 m, a conflict. The car's
front reaches the walker at t = {tc:g} s (x = {x_meet:g}); the gap first drops below 0.5 m
0.8 / ({v:.3f} - 1.4) = {0.8 / (v - 1.4):.3f} s earlier. T_warn = {t_warn(v):.3f} s: due at
{due:.3f} s; by_s = {due:.3f} + {ALLOW:.3f} = {due + ALLOW:.2f} s.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(due + ALLOW, 2),
                "conflict_s": tc}
    scenarios.append(s)

    # --- Turning car following a curved lane -----------------------------------------------------
    R, v, tc = 10.0, 5.0, 8.0
    x_arc0, x_side = 11.25, 21.25  # the arc starts at (11.25, -1.75), ends at (21.25, -11.75)
    arc_len = math.pi / 2 * R
    turn_line = [(-200, -1.75), (x_arc0, -1.75)]
    for i in range(1, 16):
        a = math.pi / 2 * i / 15
        turn_line.append((x_arc0 + R * math.sin(a), -1.75 - R + R * math.cos(a)))
    turn_line.append((x_side, -80))
    site = {
        "crosswalks": [("cw1", MAIN_SITE["crosswalks"][0][1]),
                       ("cw2", [(19.5, -18), (26.5, -18), (26.5, -14), (19.5, -14)])],
        "roads": [("main", MAIN_SITE["roads"][0][1]),
                  ("side_street", [(19.5, -80), (26.5, -80), (26.5, -3.5), (19.5, -3.5)])],
        "lanes": [("eastbound_turning_south", turn_line, 3.5)] + MAIN_SITE["lanes"][1:],
    }
    # Car: straight east, then the quarter circle, then south; constant 5 m/s. The front reaches
    # y = -16 (the crosswalk centre line) when the centre is 2.25 m further: the centre is 2 m
    # south of the arc's end, at arc length s_arc_end + 2.
    y_ped = -16.0
    s_conf = (x_arc0 - -200) + arc_len + (-11.75 - (y_ped + L / 2))
    s0 = s_conf - v * tc  # arc length at t = 0

    def along(sv):
        if sv <= x_arc0 + 200:
            return (-200 + sv, -1.75)
        sv -= x_arc0 + 200
        if sv <= arc_len:
            a = sv / R
            return (x_arc0 + R * math.sin(a), -1.75 - R + R * math.cos(a))
        return (x_side, -11.75 - (sv - arc_len))

    car = []
    t = 0.0
    while t <= tc + 3 + 1e-9:
        p = along(s0 + v * t)
        car.append((t, p[0], p[1]))
        t += 0.1
    t_arc = (x_arc0 + 200 - s0) / v
    s = Scenario("turning_car_curved_lane.yaml", "Turning car follows its lane into the side street",
                 "", site=site)
    vp = 1.4
    s.ped(1, walker((x_side, y_ped), tc, (vp, 0), 2.0, tc + 5))
    s.veh(1, car)
    due = warn_due(tc, v)
    s.description = f"""
A car drives east at 18 km/h ({v:g} m/s) and turns right into the side street along lane
eastbound_turning_south (straight to x = {x_arc0}, a quarter circle of radius {R:g} m, lateral
acceleration {v * v / R:.1f} m/s^2, then south along x = {x_side}). A pedestrian walks east across the
side street on cw2 (y = {y_ped:g}) at 1.4 m/s and would be hit at the car's centre line at
t = {tc:g} s, {tc - t_arc - arc_len / v:.2f} s after the car leaves the arc. The car enters the arc at
t = {t_arc:.2f} s: before that a straight-line prediction runs east along the main road and never
meets the pedestrian; only lane following predicts the conflict (advisory from
{max(tc - 6, 2.0):.1f} s while the car still drives straight). T_warn({v:g}) = {t_warn(v):.3f} s: the
warning is due at {due:.3f} s (car {v * (due - t_arc):.1f} m into the arc); by_s = {due:.3f} +
{ALLOW:.3f} = {due + ALLOW:.2f} s.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(due + ALLOW, 2),
                "conflict_s": tc}
    scenarios.append(s)

    # --- Serious vs normal PET --------------------------------------------------------------------
    for pet, warn in ((0.7, True), (1.6, False)):
        v, vp = 40 * KMH, 1.4
        # The pedestrian leaves the car's swept band (disk touching the footprint: y = -0.85 + 0.3)
        # at t_leave; the footprint (inflated by the disk) reaches the point x = 0 when the front
        # is at x = -0.3, at t_leave + pet.
        t_leave = 6.0
        t_in = t_leave + pet
        ped = walker((0, -0.55), t_leave, (0, vp), 2.0, t_leave + 4)
        car_tc = t_in + 0.3 / v  # front at x = 0
        s = Scenario(f"pet_{'serious' if warn else 'normal'}_{str(pet).replace('.', '')}s.yaml",
                     f"Pedestrian passes first, PET {pet} s", "")
        s.ped(1, ped)
        s.veh(1, eastbound_car(v, 0.0, car_tc))
        due = t_in - t_warn(v)
        if warn:
            s.description = f"""
Post-encroachment time {pet} s (serious, < 1.0 s): a pedestrian crosses cw1 northwards at
1.4 m/s and leaves the eastbound car's path (disk clear of the footprint, y > -0.55) at
t = {t_leave:g} s; the car (40 km/h, {v:.3f} m/s) reaches that point {pet} s later, at
t = {t_in:.2f} s (front at x = -0.3). The footprints never come within sep 0.5 m (the car is
{v * pet:.1f} m away when the pedestrian leaves), so only the PET rule makes this a conflict.
The level follows the car's time to the PET point: T_warn = {t_warn(v):.3f} s, due at {due:.3f} s;
by_s = {due:.3f} + {ALLOW:.3f} = {due + ALLOW:.2f} s. conflict_s: the car at the point.
"""
            s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1,
                        "by_s": round(due + ALLOW, 2), "conflict_s": round(t_in, 2)}
        else:
            s.description = f"""
Post-encroachment time {pet} s (normal: between pet_serious 1.0 s and pet_clear 2.0 s): the same
crossing as pet_serious_07s, but the pedestrian leaves the car's path {pet} s before the car
(40 km/h) reaches it (t = {t_leave:g} s vs {t_in:.2f} s); the closest gap is {v * pet:.1f} m. Neither
criterion holds (gap > 0.5 m, PET >= 1.0 s): no conflict, no warning.
"""
            s.expect = {"warn": False}
        scenarios.append(s)

    # --- Yielding car -----------------------------------------------------------------------------
    v0, a, x_stop_front = 50 * KMH, 1.8, -6.0
    d_brake = v0 * v0 / (2 * a)
    x_onset_front = x_stop_front - d_brake
    tc_const = 6.5  # when the front would reach x = 0 without braking
    t_onset = tc_const - (0 - x_onset_front) / v0
    t_stop = t_onset + v0 / a
    car = []
    t = 0.0
    while t <= 14 + 1e-9:
        if t <= t_onset:
            xf = x_onset_front - v0 * (t_onset - t)
        elif t <= t_stop:
            tau = t - t_onset
            xf = x_onset_front + v0 * tau - a * tau * tau / 2
        else:
            xf = x_stop_front
        car.append((t, xf - L / 2, -1.75))
        t += 0.1
    s = Scenario("yielding_car_50kmh.yaml", "Car yields: brakes early at 1.8 m/s^2, stops 4 m short",
                 "")
    s.ped(1, walker((0, -1.75), tc_const, (0, 1.4), 2.0, 12.0))
    s.veh(1, car)
    # Time at which a constant-speed prediction would have reached T_warn while braking.
    t_naive = None
    t = t_onset
    while t < t_stop:
        tau = t - t_onset
        xf = x_onset_front + v0 * tau - a * tau * tau / 2
        vv = v0 - a * tau
        if (-0.8 - xf) / vv <= t_warn(vv):
            t_naive = t
            break
        t += 0.01
    s.description = f"""
A driver yields: the car approaches cw1 at 50 km/h ({v0:.3f} m/s) while a pedestrian crosses
(north, 1.4 m/s, in the car's path from t = {tc_const - 1.2 / 1.4:.2f} s); at t = {t_onset:.3f} s, front at
x = {x_onset_front:.2f} m, it brakes at {a} m/s^2 and stops at t = {t_stop:.2f} s with its front at
x = {x_stop_front:g} m, 4 m before the crosswalk and 5.7 m from the pedestrian: more than the
1 m stop margin, so no conflict once the deceleration is known. At the brake onset the
constant-speed time to conflict is {(-0.8 - x_onset_front) / v0:.2f} s, above T_warn = {t_warn(v0):.2f} s (the driver
reacted before a warning was due); a prediction that ignored the braking would reach T_warn(v)
only at t = {t_naive:.2f} s, {t_naive - t_onset:.2f} s after the onset: that is the time the engine has to
see the deceleration (a 1.8 m/s^2 brake is significant after ~0.6 s at this noise). Expected:
advisory at most, no warning.
"""
    s.expect = {"warn": False}
    scenarios.append(s)

    # --- Car passed first ---------------------------------------------------------------------
    v, vp = 50 * KMH, 1.4
    t_rear_passes = 5.0  # the car's rear (inflated by the disk) leaves x = 0 at this time
    car_tc = t_rear_passes - (L + 0.3) / v  # front at x = 0
    s = Scenario("car_passed_first_50kmh.yaml", "Car passes first, PET 2.5 s", "")
    # The pedestrian reaches the car's path (disk touching the footprint, y = -2.95) 2.5 s later.
    s.ped(1, walker((0, -2.95), t_rear_passes + 2.5, (0, vp), 1.0, 12.0))
    s.veh(1, eastbound_car(v, 0.0, car_tc, t1=10))
    s.description = f"""
The car (50 km/h) passes cw1 first: its rear clears x = 0 at t = {t_rear_passes:g} s; the pedestrian walking
north at 1.4 m/s reaches the car's path (y = -2.95) at t = {t_rear_passes + 2.5:g} s, 2.5 s later:
PET 2.5 s > pet_clear 2.0 s and the closest gap is > 3 m. The vehicle will have passed first:
no warning.
"""
    s.expect = {"warn": False}
    scenarios.append(s)

    # --- Waiting pedestrians: low and high intention --------------------------------------------
    v = 50 * KMH
    for p, warn in ((0.2, False), (0.8, True)):
        tc = 7.0  # the car's front reaches x = 0
        s = Scenario(f"waiting_{'low' if not warn else 'high'}_intention_50kmh.yaml",
                     f"Pedestrian waiting at the kerb, P(crossing) {p}", "")
        s.ped(1, [(0.0, 0.0, -4.0), (12.0, 0.0, -4.0)], p_cross=[(0.0, p)])
        s.veh(1, eastbound_car(v, 0.0, tc))
        if not warn:
            s.description = f"""
A pedestrian stands at the kerb of cw1 (y = -4.0, 0.5 m onto the pavement) with the intention
model's P(crossing) = {p} < p_enter 0.5 while a car passes at 50 km/h: a standing pedestrian is
assumed to start only when P(crossing) >= p_enter, so it stays; its disk is 1.05 m from the
car's side (> sep 0.5 m). No conflict, no warning.
"""
            s.expect = {"warn": False}
        else:
            # Hypothesis "starts now at 1.4 m/s": from y = -4.0 the disk is clear of the car's
            # footprint (y > -0.55) after (4.0 - 0.55) / 1.4 s; PET < 1 s needs the car's (disk-
            # inflated) front at x = -0.3 less than 1 s after that.
            t_clear = (4.0 - 0.55) / 1.4
            ttc_first = t_clear + 1.0  # largest time to the PET point that is still a conflict
            t_in = tc - 0.3 / v
            first = t_in - ttc_first
            by = first + 2 / RATE + STEP
            s.description = f"""
The same kerb, P(crossing) = {p} >= p_enter 0.5: the standing pedestrian is predicted to start
crossing now at 1.4 m/s along cw1's axis (north). Starting now it would be clear of the
eastbound car's footprint (disk at y > -0.55) after {t_clear:.3f} s, so the predicted PET is
below 1.0 s once the car's time to the crossing point (front at x = -0.3, reached at
t = {t_in:.3f} s) is below {ttc_first:.3f} s, i.e. from t = {first:.3f} s; that is already below
T_warn = {t_warn(v):.3f} s, so the conflict is issued at level warning. by_s = {first:.3f} + 2 ticks
(onset) + one prediction step = {by:.2f} s. conflict_s: the car reaching the pedestrian's line.
"""
            s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(by, 2),
                        "conflict_s": tc}
        scenarios.append(s)

    # --- Walking parallel / walking away ----------------------------------------------------------
    for noise, suffix in ((0.0, ""), (0.3, "_noisy")):
        s = Scenario(f"walking_parallel{suffix}.yaml",
                     "Walking parallel on the pavement" + (", noise 0.3 m" if noise else ""), "",
                     noise=noise, seed=11)
        s.ped(1, [(0.0, -20.0, -4.5), (12.0, -20.0 + 1.4 * 12, -4.5)])
        s.veh(1, eastbound_car(50 * KMH, 0.0, 6.0, t1=10))
        s.description = f"""
A pedestrian walks east along the south pavement 1 m from the kerb (y = -4.5, 1.4 m/s) while the
car passes at 50 km/h: the predicted path never enters the road, the disk stays 1.55 m from the
car's side. No conflict.{' With 0.3 m noise the velocity direction wobbles (a few degrees at 1.4 m/s), which must not turn the walk into a crossing.' if noise else ''}
"""
        s.expect = {"warn": False}
        scenarios.append(s)

    s = Scenario("walking_away_50kmh.yaml", "Walking away from the road", "")
    s.ped(1, [(0.0, 0.5, -3.7), (10.0, 0.5, -3.7 - 14.0)])
    s.veh(1, eastbound_car(50 * KMH, 0.0, 3.0, t1=8))
    s.description = """
A pedestrian leaves the kerb at cw1 walking south, away from the road (1.4 m/s), as the car
passes at 50 km/h: the predicted path moves away from the car's; no conflict.
"""
    s.expect = {"warn": False}
    scenarios.append(s)

    # --- Stopping in the lane -------------------------------------------------------------------
    v, vp = 40 * KMH, 1.4
    t_stop, y_stop = 5.0, -2.0
    tc = t_stop + 3.0
    s = Scenario("stopping_in_lane_40kmh.yaml", "Pedestrian stops in the lane", "")
    s.ped(1, [(2.0, 0.0, y_stop - vp * (t_stop - 2.0)), (t_stop, 0.0, y_stop), (12.0, 0.0, y_stop)])
    s.veh(1, eastbound_car(v, 0.0, tc))
    t_leave = t_stop + (y_stop - -0.55) / -vp
    pet_walk = (tc - 0.3 / v) - t_leave
    by = t_stop + 0.6
    s.description = f"""
A pedestrian walks north across cw1 (1.4 m/s) and stops at t = {t_stop:g} s in the eastbound lane
(y = {y_stop:g}, in the car's path) and stays. The car (40 km/h, {v:.3f} m/s) would reach it at
t = {tc:g} s. Had it walked on, it would have cleared the car's path at t = {t_leave:.2f} s, {pet_walk:.2f} s
before the car: PET > 1.0 s, no conflict while it walks. Once it stands, it is an obstacle in the
lane: time to conflict {tc - t_stop:g} s at the stop, below T_warn = {t_warn(v):.2f} s, so a warning is
due as soon as the stop is seen (and it is imminent from {tc:g} - T_imm {t_imm(v):.2f} = {tc - t_imm(v):.2f} s).
Allowance to see the stop: 0.6 s (the filtered speed must fall from 1.4 m/s below 0.3 m/s; the
longest of 20 seeded runs in the noise study of docs/WARNINGS.md); by_s = {t_stop:g} + 0.6 =
{by:.2f} s.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(by, 2),
                "conflict_s": tc}
    scenarios.append(s)

    # --- Slow crossers --------------------------------------------------------------------------
    for vp, v_kmh, label in ((0.8, 30, "08"), (0.5, 40, "05")):
        v, tc = v_kmh * KMH, 9.0
        s = Scenario(f"slow_crosser_{label}mps_{v_kmh}kmh.yaml",
                     f"Slow crosser {vp} m/s, car {v_kmh} km/h", "")
        s.ped(1, walker((0, -1.75), tc, (0, vp), 1.0, tc + 8 / vp))
        s.veh(1, eastbound_car(v, 0.0, tc))
        due = warn_due(tc, v)
        s.description = f"""
A slow pedestrian ({vp} m/s: {'an older pedestrian; MUTCD 4E.06 designs for 1.07 m/s' if vp > 0.6 else 'with a walking aid, still above the 0.3 m/s standing threshold'})
crosses cw1 northwards and reaches the eastbound lane's centre (y = -1.75) at t = {tc:g} s,
when the car ({v_kmh} km/h, {v:.3f} m/s) reaches x = 0. T_warn = {t_warn(v):.3f} s: due at {due:.3f} s;
by_s = {due:.3f} + {ALLOW:.3f} = {due + ALLOW:.2f} s.
"""
        s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(due + ALLOW, 2),
                    "conflict_s": tc}
        scenarios.append(s)

    # --- Diagonal jaywalker ---------------------------------------------------------------------
    v, vp, tc = 50 * KMH, 1.6, 8.0
    vel = (vp / math.sqrt(2), vp / math.sqrt(2))
    x_imp = 30.0
    s = Scenario("diagonal_jaywalker_50kmh.yaml", "Diagonal jaywalker mid-block", "")
    s.ped(1, walker((x_imp, -1.75), tc, vel, 2.0, tc + 5))
    s.veh(1, eastbound_car(v, x_imp, tc))
    due = warn_due(tc, v)
    s.description = f"""
A pedestrian crosses mid-block (30 m east of cw1, no crosswalk) diagonally north-east at
1.6 m/s (45 deg), from the south pavement, and is at the eastbound lane's centre (x = {x_imp:g},
y = -1.75) at t = {tc:g} s when the car (50 km/h) arrives there. T_warn = {t_warn(v):.3f} s: due at
{due:.3f} s; by_s = {due:.3f} + {ALLOW:.3f} = {due + ALLOW:.2f} s. The decision carries no crosswalk id.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(due + ALLOW, 2),
                "conflict_s": tc}
    scenarios.append(s)

    # --- Two pedestrians, two vehicles ----------------------------------------------------------
    v1, v2, tc = 50 * KMH, 40 * KMH, 8.0
    s = Scenario("two_pedestrians_two_vehicles.yaml", "Two pedestrians, two vehicles", "")
    s.ped(1, [(0.0, -15.0, -4.5), (12.0, -15.0 + 1.4 * 12, -4.5)])  # walks along the pavement
    s.ped(2, walker((0, 1.75), tc, (0, -1.4), 2.0, tc + 5))  # crosses from the north
    s.veh(1, eastbound_car(v1, 0.0, 4.0, t1=10))  # passes cw1 before pedestrian 2 gets there
    s.veh(2, westbound_car(v2, 0.0, tc))
    due = warn_due(tc, v2)
    s.description = f"""
Pedestrian 1 walks east on the south pavement (never enters the road); pedestrian 2 crosses
cw1 southwards from the north kerb at 1.4 m/s and reaches the westbound lane's centre
(y = 1.75) at t = {tc:g} s, when the westbound car 2 (40 km/h) reaches x = 0. The eastbound
car 1 (50 km/h) passes cw1 at t = 4 s, long before pedestrian 2 gets to its lane (PET > 2 s).
Only pair (2, 2) conflicts: T_warn({v2:.3f}) = {t_warn(v2):.3f} s, due at {due:.3f} s;
by_s = {due:.3f} + {ALLOW:.3f} = {due + ALLOW:.2f} s. No other pair may warn (asserted by
tests/warn/test_scenario_bench.cpp).
"""
    s.expect = {"warn": True, "pedestrian": 2, "vehicle": 2, "by_s": round(due + ALLOW, 2),
                "conflict_s": tc}
    scenarios.append(s)

    # --- Noisy waiting pedestrian, parked van ---------------------------------------------------
    s = Scenario("noisy_waiting_no_intention.yaml", "Waiting at the kerb, no intention, noise 0.3 m",
                 "", noise=0.3, seed=3)
    s.ped(1, [(0.0, 0.0, -4.0), (12.0, 0.0, -4.0)])
    s.veh(1, eastbound_car(50 * KMH, 0.0, 6.0, t1=10))
    s.description = """
A pedestrian stands at the kerb of cw1 (y = -4.0) with no intention estimate while a car passes
at 50 km/h; every observed position carries 0.3 m of Gaussian noise. Without P(crossing) a
standing pedestrian is not assumed to start, and the noise must not make it walk: the estimated
velocity must be significant (chi-square 99 %) before it counts. No warning.
"""
    s.expect = {"warn": False}
    scenarios.append(s)

    s = Scenario("parked_van_pedestrian_crossing.yaml", "Pedestrian crosses in front of a parked van",
                 "")
    s.ped(1, walker((0, -1.75), 6.0, (0, 1.4), 2.0, 11.0))
    s.veh(1, [(0.0, -3.5, -1.75), (12.0, -3.5, -1.75)], length=5.5, width=2.0)
    s.description = """
A 5.5 m x 2.0 m van stands in the eastbound lane with its front 0.75 m before cw1; a pedestrian
crosses cw1 right in front of it (0.45 m from its front). A standing vehicle (speed below
0.5 m/s) cannot hit anyone: no conflict, no warning.
"""
    s.expect = {"warn": False}
    scenarios.append(s)

    scenarios += intersection_scenarios()

    for s in scenarios:
        s.write()
    print(f"wrote {len(scenarios)} scenarios to {HERE}")


# --- Signalised intersection: turns over the lane graph, signals (issue 22) -----------------------
#
# Two two-lane roads cross at the origin (right-hand traffic): main road east-west, y in
# [-3.5, 3.5]; cross road north-south, x in [-3.5, 3.5]. The eastbound approach ends at the stop
# line x = -8 and branches into straight (y = -1.75), left (a quarter circle of radius 9.75 m from
# (-8, -1.75) into the northbound lane x = 1.75) and right (radius 6.25 m into the southbound lane
# x = -1.75). Crosswalks 3 m wide, 1 m outside the junction box: cw-west (x in [-7.5, -4.5]),
# cw-north (y in [4.5, 7.5]), cw-south (y in [-7.5, -4.5]). Signal groups: 1 the eastbound
# approach, 2 / 3 / 4 the pedestrian signals of cw-west / cw-north / cw-south.
R_LEFT, R_RIGHT = 9.75, 6.25
A_LAT = 3.0  # comfortable lateral acceleration (docs/WARNINGS.md)
V_LEFT, V_RIGHT = math.sqrt(A_LAT * R_LEFT), math.sqrt(A_LAT * R_RIGHT)
APP_LEN = 112.0  # the approach from x = -120 to the stop line
APPROACH = [(-8 - APP_LEN, -1.75), (-8, -1.75)]
STRAIGHT = [(-8, -1.75), (80, -1.75)]
LEFT = [(-8 + R_LEFT * math.sin(math.pi / 2 * i / 15), 8 - R_LEFT * math.cos(math.pi / 2 * i / 15))
        for i in range(16)] + [(1.75, 80)]
RIGHT = [(-8 + R_RIGHT * math.sin(math.pi / 2 * i / 15),
          -8 + R_RIGHT * math.cos(math.pi / 2 * i / 15)) for i in range(16)] + [(-1.75, -80)]
WESTBOUND = [(80, 1.75), (-120, 1.75)]


def rect(x0, x1, y0, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def inter_site(signals=False):
    g = (lambda v: v) if signals else (lambda v: None)
    return {
        "crosswalks": [("cw-west", rect(-7.5, -4.5, -3.5, 3.5), g(2)),
                       ("cw-north", rect(-3.5, 3.5, 4.5, 7.5), g(3)),
                       ("cw-south", rect(-3.5, 3.5, -7.5, -4.5), g(4))],
        "roads": [("main", rect(-120, 80, -3.5, 3.5)), ("cross", rect(-3.5, 3.5, -80, 80))],
        "lanes": [("eb-approach", APPROACH, 3.5,
                   {"next": ["eb-straight", "eb-left", "eb-right"], "signal_group": g(1),
                    "stop_line_m": [(-8, -3.5), (-8, 0)]}),
                  ("eb-straight", STRAIGHT, 3.5), ("eb-left", LEFT, 3.5),
                  ("eb-right", RIGHT, 3.5), ("westbound", WESTBOUND, 3.5)],
    }


def join(*lines):
    out = []
    for line in lines:
        for p in line:
            if not out or math.dist(out[-1], p) > 1e-9:
                out.append(p)
    return out


def at_s(line, s):
    """Point and unit tangent at arc length s (extended along the end segments)."""
    for i in range(1, len(line)):
        a, b = line[i - 1], line[i]
        seg = math.dist(a, b)
        if s <= seg or i == len(line) - 1:
            t = ((b[0] - a[0]) / seg, (b[1] - a[1]) / seg)
            return (a[0] + t[0] * s, a[1] + t[1] * s), t
        s -= seg
    raise ValueError


def front_at(line, s):
    p, t = at_s(line, s)
    return (p[0] + L / 2 * t[0], p[1] + L / 2 * t[1])


def s_where(line, fn, lo, hi):
    """Smallest arc length in [lo, hi] where fn(front point) changes sign (bisection on a scan)."""
    prev, k = fn(front_at(line, lo)), lo
    while k < hi:
        k2 = min(hi, k + 0.25)
        cur = fn(front_at(line, k2))
        if (cur > 0) != (prev > 0):
            a, b = k, k2
            for _ in range(60):
                m = 0.5 * (a + b)
                if (fn(front_at(line, m)) > 0) == (prev > 0):
                    a = m
                else:
                    b = m
            return 0.5 * (a + b)
        prev, k = cur, k2
    raise ValueError("no crossing")


def drive(line, s_of_t, t0, t1, dt=0.1):
    path, t = [], t0
    while t <= t1 + 1e-9:
        p, _ = at_s(line, s_of_t(t))
        path.append((round(t, 4), p[0], p[1]))
        t += dt
    return path


def turn_case(file, name, turn, side, v_kmh, signals=None, indicator=None, extra=""):
    """Euro NCAP CPTA-like: the eastbound car turns (left: into the north arm across cw-north;
    right: into the south arm across cw-south) at constant speed; an adult (5 km/h) crosses that
    arm's crosswalk from the near kerb (the kerb of the lane the car turns into) or the far one."""
    v, vp = v_kmh * KMH, 5 * KMH
    line = join(APPROACH, LEFT if turn == "left" else RIGHT)
    y_cw = 6.0 if turn == "left" else -6.0
    s_arc0 = APP_LEN  # the approach's length: the arc starts at the stop line
    s_c = s_where(line, lambda p: p[1] - y_cw if turn == "left" else y_cw - p[1], s_arc0, s_arc0 + 30)
    x_imp = front_at(line, s_c)[0]
    tc = 9.0
    # Near kerb: east (x = 3.5) for the left turn into x = +1.75, west for the right turn into
    # x = -1.75. The pedestrian walks from 2 m outside the road.
    from_east = (turn == "left") == (side == "near")
    vel = (-vp, 0) if from_east else (vp, 0)
    x_start = 5.5 if from_east else -5.5
    t_start = tc - abs(x_imp - x_start) / vp
    s = Scenario(file, name, "", site=inter_site(bool(signals)))
    if signals:
        s.signals = signals
    s.ped(1, walker((x_imp, y_cw), tc, vel, max(0.0, t_start - 1.0), tc + 4))
    s.veh(1, drive(line, lambda t: s_c + v * (t - tc), 0.0, tc + 3), indicator=indicator)
    due = tc - t_warn(v)
    vc = V_LEFT if turn == "left" else V_RIGHT
    s.description = f"""
Euro NCAP CPTA-like ({turn} turn, {side} side): the eastbound car at {v_kmh:g} km/h ({v:.3f} m/s)
turns {turn} along eb-{turn} (radius {R_LEFT if turn == 'left' else R_RIGHT:g} m from the stop line x = -8; its
comfortable curve speed sqrt(3 R) = {vc:.2f} m/s is not below the car's: the turn is plausible
all along); an adult walks {'west' if from_east else 'east'} at 5 km/h across
{'cw-north (y = 6)' if turn == 'left' else 'cw-south (y = -6)'} from the {side} kerb
(x = {x_start:g}, seen from t = {max(0.0, t_start - 1.0):.2f} s). The car's front reaches the
pedestrian's line at x = {x_imp:.2f} at t = {tc:g} s (conflict_s), when the pedestrian is there.
On the approach the car's three successors are hypotheses (1/3 each, the speed factor 1 for
every one{', the indicator ' + indicator + ' favouring it' if indicator else ''}): the {turn} one predicts
the conflict. T_warn({v:.3f}) = {t_warn(v):.3f} s: due at {due:.3f} s; by_s = {due:.3f} +
{ALLOW:.3f} = {due + ALLOW:.2f} s.{extra}
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(due + ALLOW, 2),
                "conflict_s": tc}
    return s


def intersection_scenarios():
    out = []
    out.append(turn_case("cpta_left_far_15kmh.yaml",
                         "CPTA left turn 15 km/h, far side (issue 22)", "left", "far", 15))
    out.append(turn_case("cpta_left_near_10kmh.yaml", "CPTA left turn 10 km/h, near side",
                         "left", "near", 10))
    out.append(turn_case("cpta_left_far_19kmh.yaml", "CPTA left turn 19 km/h, far side",
                         "left", "far", 19))
    out.append(turn_case("cpta_left_near_19kmh.yaml", "CPTA left turn 19 km/h, near side",
                         "left", "near", 19))
    out.append(turn_case("cpta_right_near_10kmh.yaml", "CPTA right turn 10 km/h, near side",
                         "right", "near", 10))
    out.append(turn_case("cpta_right_far_15kmh.yaml", "CPTA right turn 15 km/h, far side",
                         "right", "far", 15))
    out.append(turn_case("cpta_right_near_15kmh_indicator.yaml",
                         "CPTA right turn 15 km/h, near side, indicator on", "right", "near", 15,
                         indicator="right"))
    walk = [(1, [(0, "green")]), (2, [(0, "red")]), (3, [(0, "green")]), (4, [(0, "red")])]
    out.append(turn_case("walk_permissive_left_15kmh.yaml",
                         "Walk phase with a permissive left turn, 15 km/h", "left", "far", 15,
                         signals=walk, indicator="left",
                         extra="\nSignals: the car's group 1 and cw-north's walk (group 3) are green together (a\n"
                               "permissive left turn must yield): no signal rule suppresses the conflict."))

    # Straight on at 30 km/h past the left-turn arm's crosswalk: no warning.
    v, vp = 30 * KMH, 5 * KMH
    line = join(APPROACH, STRAIGHT)
    s = Scenario("straight_past_left_arm_30kmh.yaml",
                 "Straight on at 30 km/h past a crosswalk on the left-turn arm", "",
                 site=inter_site())
    t_front0 = 6.0  # the car's front reaches x = -8 (the branch) at t = 6
    s_front0 = APP_LEN - L / 2
    s.veh(1, drive(line, lambda t: s_front0 + v * (t - t_front0), 0.0, 12.0))
    s.ped(1, walker((-3.5, 6.0), t_front0, (vp, 0), 3.0, 12.0))
    d_plaus = (v * v - V_LEFT ** 2) / (2 * 2.5)
    d_impl = (v * v - V_LEFT ** 2) / (2 * 3.4)
    s.description = f"""
The eastbound car drives straight on at 30 km/h ({v:.3f} m/s) through the intersection while an
adult crosses cw-north (the left-turn arm) eastwards at 5 km/h, at the kerb x = -3.5 when the
car's front reaches the branch (x = -8, t = {t_front0:g} s): a left-turning car would meet them.
Turning left needs the curve speed sqrt(3 x {R_LEFT}) = {V_LEFT:.2f} m/s at the arc: from
{d_plaus:.1f} m before it the deceleration needed exceeds 2.5 m/s^2 and at {d_impl:.1f} m it reaches
3.4 m/s^2 (the left hypothesis is then implausible, x 0.02). Until then the left hypothesis' own
prediction slows to the curve speed, which puts its time to the crosswalk above
T_warn({v:.3f}) = {t_warn(v):.2f} s: advisories at most, no warning.
"""
    s.expect = {"warn": False}
    out.append(s)

    # --- Signals ------------------------------------------------------------------------------
    red = [(1, [(0, "red")]), (2, [(0, "green")]), (3, [(0, "red")]), (4, [(0, "red")])]
    v, vp, tc = 40 * KMH, 5 * KMH, 8.0
    line = join(APPROACH, STRAIGHT)
    s_front_c = APP_LEN + 2.0  # the front at x = -6 (cw-west's centre line)
    d_run = v * 1.0 + v * v / (2 * 3.0)
    t_run = tc - (d_run + 2.0) / v
    y_imp = -1.75 + W / 2 - 0.5 * W
    s = Scenario("red_light_runner_40kmh.yaml", "Red-light runner at 40 km/h, pedestrian on walk",
                 "", site=inter_site(True))
    s.signals = red
    s.veh(1, drive(line, lambda t: s_front_c - L / 2 + v * (t - tc), 0.0, tc + 3))
    s.ped(1, walker((-6.0, y_imp), tc, (0, -vp), 2.5, tc + 4))
    s.description = f"""
The eastbound car approaches its red (group 1 red all along) at 40 km/h ({v:.3f} m/s) and does
not slow down; an adult crosses cw-west southwards on its walk (group 2 green) at 5 km/h and
would be hit at x = -6, y = {y_imp:.2f} at t = {tc:g} s. While the car can still stop comfortably
(ITE: 1.0 s reaction + v^2 / (2 x 3.0) = {d_run:.2f} m before the stop line x = -8) it is predicted
to stop there, 1.7 m short of the pedestrian's path: no conflict. From t = {t_run:.3f} s (front
{d_run:.2f} m before the line) it cannot: a red-light runner, warned at once (level warning, no
onset ticks) although T_warn({v:.3f}) = {t_warn(v):.3f} s was due at {tc - t_warn(v):.3f} s, when
the car could still stop. by_s = {t_run:.3f} + {ALLOW:.3f} = {t_run + ALLOW:.2f} s.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(t_run + ALLOW, 2),
                "conflict_s": tc}
    out.append(s)

    # A car that stops at red: brakes at 1.5 m/s^2 from 41 m.
    a_b = 1.5
    d_b = v * v / (2 * a_b)
    s_stop_c = APP_LEN - L / 2  # centre when the front is at the stop line
    t_b = tc - (d_b + 2.0) / v  # when the undisturbed car would hit at tc

    def s_brake(t):
        if t <= t_b:
            return s_stop_c - d_b - v * (t_b - t)
        u = min(t - t_b, v / a_b)
        return s_stop_c - d_b + v * u - a_b * u * u / 2
    s = Scenario("stopping_at_red_40kmh.yaml", "Car stops at its red, pedestrian on walk", "",
                 site=inter_site(True))
    s.signals = red
    s.veh(1, drive(line, s_brake, 0.0, 14.0))
    s.ped(1, walker((-6.0, y_imp), tc, (0, -vp), 2.5, tc + 4))
    s.description = f"""
The same approach at 40 km/h to a red, but the driver brakes at {a_b} m/s^2 from {d_b:.1f} m before the
stop line (t = {t_b:.2f} s) and stops with the front at x = -8 at t = {t_b + v / a_b:.2f} s; the
pedestrian crosses cw-west on walk as in red_light_runner_40kmh (the car undisturbed would hit
them at t = {tc:g} s). Before the braking the car can stop comfortably (front {d_b:.1f} m >=
{d_run:.2f} m): predicted to stop at the line; once it brakes, its own deceleration stops it
there (v^2 / (2 d) <= 3 m/s^2). It stops 1.7 m short of the pedestrian's path: no warning.
"""
    s.expect = {"warn": False}
    out.append(s)

    # Amber (ITE dilemma zone): a car that can stop comfortably is predicted to stop; one that
    # cannot goes on legally (not a red-light runner). Amber 3 s: ITE's change interval
    # t_r + v / (2 a) = 1 + 11.11 / 6.1 = 2.8 s at 40 km/h, rounded up.
    t_a, y_imp = 3.8, -1.75
    d_a = v * (tc - t_a) - 2.0  # front to the stop line at the amber onset (x = -6 at tc)
    t_b = t_a + 1.0  # the driver reacts in 1.0 s ...
    d_b = d_a - v * 1.0
    a_b = v * v / (2 * d_b)  # ... and brakes to stop with the front at the line

    def s_amber_stop(t):
        if t <= t_b:
            return s_stop_c - d_b - v * (t_b - t)
        u = min(t - t_b, v / a_b)
        return s_stop_c - d_b + v * u - a_b * u * u / 2
    amber = [(1, [(0, "green"), (t_a, "amber"), (t_a + 3, "red")]),
             (2, [(0, "red"), (t_a + 4, "green")]), (3, [(0, "red")]), (4, [(0, "red")])]
    s = Scenario("amber_stop_40kmh.yaml",
                 "Amber, car far enough to stop, pedestrian beyond the stop line", "",
                 site=inter_site(True))
    s.signals = amber
    s.veh(1, drive(line, s_amber_stop, 0.0, 14.0))
    s.ped(1, walker((-6.0, y_imp), tc, (0, -vp), 2.5, tc + 4))
    s.description = f"""
Group 1 turns amber at t = {t_a:g} s (red 3 s later) when the eastbound car, at 40 km/h
({v:.3f} m/s), has its front {d_a:.2f} m before the stop line x = -8: more than ITE's stopping
distance 1.0 s x v + v^2 / (2 x 3.0) = {d_run:.2f} m, so it can stop comfortably and is predicted
to stop at the line. The driver reacts in 1.0 s and brakes at {a_b:.2f} m/s^2 from {d_b:.2f} m,
stopping with the front at the line at t = {t_b + v / a_b:.2f} s (once it brakes, v^2 / (2 d) <=
3 m/s^2 keeps it a stopping car). An adult crosses cw-west southwards from the far (north) kerb at
5 km/h, just beyond the stop line, where the car undisturbed would hit them (x = -6, y = {y_imp:g}) at
t = {tc:g} s: T_warn({v:.3f}) = {t_warn(v):.3f} s would be due at {tc - t_warn(v):.3f} s, before
the braking starts ({t_b:g} s; facing green it is warned then). Predicted to stop 2 m short of
their path: no warning.
"""
    s.expect = {"warn": False}
    out.append(s)

    t_a, x_imp = 4.0, 12.0
    d_a = v * (tc - t_a) - (x_imp + 8)  # front to the stop line at the amber onset
    s = Scenario("amber_too_close_to_stop_40kmh.yaml",
                 "Amber, car too close to stop, goes on, pedestrian past the junction", "",
                 site=inter_site(True))
    s.signals = [(1, [(0, "green"), (t_a, "amber"), (t_a + 3, "red")]),
                 (2, [(0, "red"), (t_a + 4, "green")]), (3, [(0, "red")]), (4, [(0, "red")])]
    s.veh(1, drive(line, lambda t: APP_LEN + x_imp + 8 - L / 2 + v * (t - tc), 0.0, tc + 3))
    s.ped(1, walker((x_imp, y_imp), tc, (0, -vp), 2.5, tc + 4))
    due = tc - t_warn(v)
    s.description = f"""
Group 1 turns amber at t = {t_a:g} s (red 3 s later) when the eastbound car, at 40 km/h
({v:.3f} m/s) and not braking, has its front {d_a:.2f} m before the stop line: less than ITE's
stopping distance {d_run:.2f} m, so it cannot stop comfortably (the dilemma zone's "go" side). It
goes on and crosses the line at t = {t_a + d_a / v:.2f} s, on amber: it entered legally and is not a
red-light runner (red_light_runner false in every event). An adult crosses the main road
southwards from the far (north) pavement at x = {x_imp:g}, past the junction, and would be hit at
y = {y_imp:g} at t = {tc:g} s. Predicted through (a car predicted to stop at amber would not be
warned before it passed the line), it is warned by the common rule: T_warn({v:.3f}) =
{t_warn(v):.3f} s due at {due:.3f} s (front {d_a - v * (due - t_a):.2f} m before the line, amber);
by_s = {due:.3f} + {ALLOW:.3f} = {due + ALLOW:.2f} s.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(due + ALLOW, 2),
                "conflict_s": tc}
    out.append(s)

    # A pedestrian at a red pedestrian signal: P(crossing) 0.6 is not enough to start (0.8 is).
    green_car = [(1, [(0, "green")]), (2, [(0, "red")]), (3, [(0, "red")]), (4, [(0, "red")])]
    t_s, y_wait = 5.0, -4.0
    y_imp = -1.75 - W / 2 + 0.25 * W
    tc = t_s + (y_imp - y_wait) / vp
    for starts in (True, False):
        file = "pedestrian_starting_on_red_40kmh.yaml" if starts else "waiting_at_red_p06_40kmh.yaml"
        s = Scenario(file, "Pedestrian starts on red, car 40 km/h" if starts else
                     "Pedestrian waits at red, P(crossing) 0.6, car 40 km/h", "",
                     site=inter_site(True))
        s.signals = green_car
        if starts:
            s.ped(1, [(1.0, -6.0, y_wait), (t_s, -6.0, y_wait), (tc + 4, -6.0, y_wait + vp * (tc + 4 - t_s))],
                  p_cross=[(1.0, 0.6)])
        else:
            s.ped(1, [(1.0, -6.0, y_wait), (tc + 4, -6.0, y_wait)], p_cross=[(1.0, 0.6)])
        s.veh(1, drive(line, lambda t: APP_LEN + 2.0 - L / 2 + v * (t - tc), 0.0, tc + 3))
        if starts:
            s.description = f"""
An adult waits at cw-west's south kerb (x = -6, y = {y_wait:g}) at its red (group 2), the
intention model saying P(crossing) = 0.6: below p_enter_red = 0.8, so no starting hypothesis (at a
green or without a signal 0.6 >= p_enter = 0.5 would start them). At t = {t_s:g} s they step off on
red at 5 km/h; the eastbound car (green, 40 km/h) would hit them at y = {y_imp:.2f} at
t = {tc:.3f} s ({tc - t_s:.2f} s later: no warning can be on time). The walk is seen like the
child behind parked cars: by_s = {t_s:g} + 0.4 = {t_s + 0.4:.2f} s.
"""
            s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(t_s + 0.4, 2),
                        "conflict_s": round(tc, 3)}
        else:
            s.description = f"""
An adult waits at cw-west's south kerb at its red (group 2) with P(crossing) = 0.6 and never
steps off; the eastbound car passes at 40 km/h on its green. At a red pedestrian signal the
starting hypothesis needs P >= p_enter_red = 0.8: no conflict, no warning (without the signal,
P = 0.6 >= 0.5 would predict them starting into the car's path at t = {tc:.2f} s).
"""
            s.expect = {"warn": False}
        out.append(s)

    # The walk turns green: a waiting pedestrian is assumed to start (HCM start-up 3.2 s).
    v = 15 * KMH
    line = join(APPROACH, LEFT)
    s_c = s_where(line, lambda p: p[1] - 6.0, APP_LEN, APP_LEN + 30)
    x_imp = front_at(line, s_c)[0]
    t_green, t_s, x_wait = 4.0, 5.5, 4.0
    tc = t_s + (x_wait - x_imp) / vp
    sig = [(1, [(0, "green")]), (2, [(0, "red")]), (3, [(0, "red"), (t_green, "green")]),
           (4, [(0, "red")])]
    s = Scenario("walk_onset_waiting_pedestrian_left_15kmh.yaml",
                 "Walk turns green for a waiting pedestrian, left turn 15 km/h", "",
                 site=inter_site(True))
    s.signals = sig
    s.ped(1, [(1.0, x_wait, 6.0), (t_s, x_wait, 6.0), (tc + 4, x_wait - vp * (tc + 4 - t_s), 6.0)],
          p_cross=[(1.0, 0.2)])
    s.veh(1, drive(line, lambda t: s_c + v * (t - tc), 0.0, tc + 3), indicator="left")
    due = tc - t_warn(v)
    s.description = f"""
An adult waits at cw-north's east kerb (x = {x_wait:g}, y = 6) at red, P(crossing) 0.2; their walk
(group 3) turns green at t = {t_green:g} s and they step off {t_s - t_green:g} s later (a start-up
time within HCM's 3.2 s), walking west at 5 km/h. The car (group 1 green, indicator left) turns
left at 15 km/h ({v:.3f} m/s) and its front reaches their line at x = {x_imp:.2f} at t = {tc:.3f} s.
T_warn = {t_warn(v):.3f} s is due at {due:.3f} s, before the step-off ({t_s:g} s): only the rule
"a waiting pedestrian whose walk has just turned green starts" (for walk_start_s = 3.2 s) can warn
in time; P = 0.2 alone would not. by_s = {due:.3f} + {ALLOW:.3f} = {due + ALLOW:.2f} s.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(due + ALLOW, 2),
                "conflict_s": round(tc, 3)}
    out.append(s)

    # A right turn on green while the pedestrians of cw-south have red and wait (P 0.6).
    v = 15 * KMH
    line = join(APPROACH, RIGHT)
    s = Scenario("right_turn_pedestrian_waits_at_red.yaml",
                 "Right turn 15 km/h, pedestrian waits at red (P 0.6)", "", site=inter_site(True))
    s.signals = green_car
    s_c = s_where(line, lambda p: -6.0 - p[1], APP_LEN, APP_LEN + 23)
    tc = 8.0
    s.veh(1, drive(line, lambda t: s_c + v * (t - tc), 0.0, tc + 3))
    s.ped(1, [(1.0, -4.0, -6.0), (tc + 4, -4.0, -6.0)], p_cross=[(1.0, 0.6)])
    s.description = f"""
The eastbound car turns right at 15 km/h on its green across cw-south, reaching y = -6 at
t = {tc:g} s; an adult waits at cw-south's west kerb (x = -4, y = -6) at their red (group 4),
P(crossing) 0.6 < p_enter_red = 0.8, and does not step off: no warning.
"""
    s.expect = {"warn": False}
    out.append(s)

    # Approach at 30 km/h, slow to 15 km/h, turn left (far-side pedestrian).
    v1, v2, a_d = 30 * KMH, 15 * KMH, 2.0
    line = join(APPROACH, LEFT)
    s_c = s_where(line, lambda p: p[1] - 6.0, APP_LEN, APP_LEN + 30)
    x_imp = front_at(line, s_c)[0]
    tc = 10.0
    t_d = (v1 - v2) / a_d
    s_d = (v1 * v1 - v2 * v2) / (2 * a_d)
    s_end_dec = APP_LEN - 15.0  # the deceleration ends 15 m (centre) before the arc
    t_end_dec = tc - (s_c - s_end_dec) / v2

    def s_slow(t):
        if t >= t_end_dec:
            return s_end_dec + v2 * (t - t_end_dec)
        if t >= t_end_dec - t_d:
            u = t_end_dec - t
            return s_end_dec - v2 * u - a_d * u * u / 2
        return s_end_dec - s_d - v1 * (t_end_dec - t_d - t)
    s = Scenario("cpta_left_far_slowing_30to15kmh.yaml",
                 "Slows from 30 to 15 km/h and turns left, far side", "", site=inter_site())
    s.ped(1, walker((x_imp, 6.0), tc, (vp, 0), max(0.0, tc - (x_imp + 5.5) / vp - 1), tc + 4))
    s.veh(1, drive(line, s_slow, 0.0, tc + 3))
    due = tc - t_warn(v2)
    s.description = f"""
The eastbound car approaches at 30 km/h, brakes at {a_d:g} m/s^2 from t = {t_end_dec - t_d:.2f} s to
15 km/h (reached at t = {t_end_dec:.2f} s, 15 m before the arc) and turns left at 15 km/h; an adult
crosses cw-north eastwards from the far kerb and is at x = {x_imp:.2f} when the car's front is, at
t = {tc:g} s. At 30 km/h the left turn is still plausible on the approach (curve speed
{V_LEFT:.2f} m/s reachable at <= 2.5 m/s^2 from more than {(v1 * v1 - V_LEFT ** 2) / 5:.1f} m); the
deceleration favours the turns (x 2). T_warn(15 km/h) = {t_warn(v2):.3f} s: due at {due:.3f} s,
{due - t_end_dec:.2f} s after the deceleration ended; by_s = {due:.3f} + {ALLOW:.3f} =
{due + ALLOW:.2f} s.
"""
    s.expect = {"warn": True, "pedestrian": 1, "vehicle": 1, "by_s": round(due + ALLOW, 2),
                "conflict_s": tc}
    out.append(s)

    # Two vehicles, one turning: the turning one warns, the straight one does not.
    s = turn_case("two_vehicles_one_turning.yaml", "Two vehicles, one turning left", "left", "far",
                  15, extra="\nVehicle 2 drives west at 30 km/h on the westbound lane through the "
                            "intersection\n(never near cw-north): it must not warn.")
    s.veh(2, westbound_car(30 * KMH, -20.0, 6.0, t1=10.0))
    out.append(s)
    return out

if __name__ == "__main__":
    main()
