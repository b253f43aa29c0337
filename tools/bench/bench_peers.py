#!/usr/bin/python3
"""Ours against the peers, interleaved in one run: ms per inference per model and thread count for
our two backends (nn::Model on xnnpack and opencv, bench/bench_nn) and the peers ONNX Runtime
(onnxruntime-node, tools/bench/ort_runner.js) and TF.js WASM (tools/bench/tfjs_wasm_runner.js),
plus the ratio ours / peer. Called by tools/bench_peers.sh, which prepares everything.

Usage: /usr/bin/python3 tools/bench/bench_peers.py --spec SPEC.json --bench-nn BIN
           [--rounds 5] [--min-ms 400] [--threads 1,2] [--models a,b] [--json OUT.json]

Method: one long-lived process per runner, all given the same input tensors (real frames, written
by bench_nn --make-inputs). A round runs every (model, threads) pair once on every runner, the pair
order and the runner order rotating from round to round; only one runner computes at a time. One
request = a warm-up inference, then inferences until MIN_MS have passed (at least 5); its figures
are the medians of the wall-clock time and of the CPU time the runner's process used (all its
threads) per inference. Reported, for each metric: the median over rounds and the spread (min-max
over rounds); a ratio is computed within each round (same machine state) and its median is
reported. On a shared machine the CPU time is the robust figure for one thread (waiting for a
core does not count); with two threads it is the sum over both, so latency needs the wall clock
of a quiet machine.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

# "xnnpack" runs our kernels of the CPU's best set; "xnnpack-<set>" forces one (P2CWS_NN_ISA,
# nn/isa.h): every set this CPU has is measured, baseline being XNNPACK's kernels alone.
ISAS = ["avx512", "avx2", "baseline"]
RUNNERS = ["xnnpack"] + [f"xnnpack-{i}" for i in ISAS] + ["opencv", "ort", "tfjs-wasm"]
LABELS = {"xnnpack": "ours: XNNPACK", "opencv": "ours: OpenCV DNN", "ort": "ONNX Runtime",
          "tfjs-wasm": "TF.js WASM", "xnnpack-avx512": "ours: avx512",
          "xnnpack-avx2": "ours: avx2", "xnnpack-baseline": "ours: XNNPACK only"}
# Single-precision flops per cycle and core of each set's FMA units: 2 FMA pipes x lanes x 2.
# Zen 4 runs a 512-bit FMA as two 256-bit halves: its AVX-512 peak equals AVX2's (32).
FLOPS_PER_CYCLE = {"avx512": 64, "avx2": 32, "baseline": 32}


def cpu_isas():
    """The kernel sets this CPU has, from /proc/cpuinfo's flags (as nn/isa.cpp decides)."""
    flags = set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    break
    except OSError:
        pass
    have = []
    if "avx512f" in flags:
        have.append("avx512")
    if "avx2" in flags and "fma" in flags:
        have.append("avx2")
    return have + ["baseline"]


def clock_ghz():
    try:
        with open("/proc/cpuinfo") as f:
            mhz = [float(l.split(":")[1]) for l in f if l.startswith("cpu MHz")]
        return max(mhz) / 1000 if mhz else None
    except OSError:
        return None


class Runner:
    def __init__(self, name, argv, env=None):
        self.name = name
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, bufsize=1, env=env)
        self.note = ""
        if name == "tfjs-wasm":
            first = self.proc.stdout.readline().split()
            if not first or first[0] != "ready":
                raise RuntimeError(f"tfjs-wasm runner did not start: {' '.join(first)}")
            self.note = f"{first[1]} thread(s), SIMD {'on' if first[2] == '1' else 'off'}"

    def run(self, model, threads, min_ms):
        self.proc.stdin.write(f"run {model} {threads} {min_ms} 5\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"runner {self.name} exited")
        parts = line.split()
        if parts[0] != "ok":
            return None, line.strip()
        pairs = [t.split(":") for t in parts[1:]]
        wall = statistics.median(float(w) for w, _ in pairs)
        cpu = statistics.median(float(c) for _, c in pairs)
        return (wall, cpu), None

    def close(self):
        try:
            self.proc.stdin.write("quit\n")
            self.proc.stdin.flush()
            self.proc.wait(timeout=30)
        except Exception:  # noqa: BLE001 - best effort at the end of the run
            self.proc.kill()


def machine():
    model = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = os.getloadavg()
    return (f"{model}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, "
            f"load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}")


def fmt(values):
    if not values:
        return "n/a"
    med = statistics.median(values)
    digits = 1 if med >= 10 else 2
    return f"{med:.{digits}f} ({min(values):.{digits}f}–{max(values):.{digits}f})"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spec", required=True)
    ap.add_argument("--bench-nn", required=True)
    ap.add_argument("--node", default="node")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--min-ms", type=float, default=400)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--models", default="")
    ap.add_argument("--runners", default="xnnpack,isas,opencv,ort,tfjs-wasm",
                    help="comma list of " + ", ".join(RUNNERS) + "; isas = every xnnpack-<set> "
                    "this CPU has")
    ap.add_argument("--json", default="")
    args = ap.parse_args(argv[1:])
    with open(args.spec) as f:
        spec = json.load(f)
    models = [m for m in (args.models.split(",") if args.models else spec["order"])]
    threads = [int(t) for t in args.threads.split(",")]
    tools = os.path.dirname(os.path.abspath(__file__))
    wanted = args.runners.split(",")
    runners = {}
    if "xnnpack" in wanted:
        runners["xnnpack"] = Runner("xnnpack", [args.bench_nn, "--serve", "xnnpack", args.spec])
    for isa in cpu_isas():
        if f"xnnpack-{isa}" in wanted or "isas" in wanted:
            env = dict(os.environ, P2CWS_NN_ISA=isa)
            runners[f"xnnpack-{isa}"] = Runner(
                f"xnnpack-{isa}", [args.bench_nn, "--serve", "xnnpack", args.spec], env=env)
    if "opencv" in wanted:
        runners["opencv"] = Runner("opencv", [args.bench_nn, "--serve", "opencv", args.spec])
    if "ort" in wanted:
        runners["ort"] = Runner("ort", [args.node, os.path.join(tools, "ort_runner.js"), args.spec])
    if "tfjs-wasm" in wanted:
        runners["tfjs-wasm"] = Runner("tfjs-wasm", [args.node, os.path.join(tools, "tfjs_wasm_runner.js"), args.spec, "1"])

    def applicable(runner, model, th):
        m = spec["models"][model]
        if runner == "tfjs-wasm":
            return th == 1 and "tfjs_json" in m  # one thread in Node; native input sizes only
        return True

    pairs = [(m, t) for m in models for t in threads]
    results = {}  # (runner, model, threads) -> [per-round medians]
    errors = {}
    start_machine = machine()
    t_start = time.time()
    for r in range(args.rounds):
        order = pairs[r % len(pairs):] + pairs[:r % len(pairs)]
        for k, (model, th) in enumerate(order):
            names = [n for n in runners if applicable(n, model, th)]
            shift = (r + k) % len(names)
            for name in names[shift:] + names[:shift]:
                ms, err = runners[name].run(model, th, args.min_ms)
                if err:
                    errors[(name, model, th)] = err
                    continue
                results.setdefault((name, model, th), []).append(ms)
        print(f"bench_peers: round {r + 1}/{args.rounds} done ({time.time() - t_start:.0f} s)",
              file=sys.stderr)
    end_machine = machine()
    notes = {n: runners[n].note for n in runners if runners[n].note}
    for runner in runners.values():
        runner.close()

    def series(name, model, th, k):
        return [v[k] for v in results.get((name, model, th), [])]

    def ratio(a, b, model, th, k):
        xa, xb = series(a, model, th, k), series(b, model, th, k)
        if len(xa) != len(xb) or not xa:
            return "n/a"
        vals = [p / q for p, q in zip(xa, xb)]
        return f"{statistics.median(vals):.2f}"

    cols = [n for n in RUNNERS if n in runners]
    peers = [p for p in ("ort", "tfjs-wasm") if p in runners]

    def table(k):
        head = ["model", "threads"] + [LABELS[n] + " ms" for n in cols]
        if "xnnpack" in runners:
            head += [f"XNNPACK / {LABELS[p]}" for p in peers]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for model in models:
            for th in threads:
                row = [spec["models"][model].get("label", model), str(th)]
                row += [fmt(series(n, model, th, k)) for n in cols]
                if "xnnpack" in runners:
                    row += [ratio("xnnpack", p, model, th, k) for p in peers]
                lines.append("| " + " | ".join(row) + " |")
        return "\n".join(lines)

    print(f"Machine: {start_machine} (start); {end_machine} (end).")
    print(f"{args.rounds} rounds, {args.min_ms:.0f} ms per request, {time.strftime('%Y-%m-%d %H:%M %Z')}; "
          f"median over rounds (min–max); ratios: median of per-round ratios.")
    for n, note in notes.items():
        print(f"{LABELS[n]}: {note}.")
    print("\nCPU time per inference (the runner's process, all threads):\n")
    print(table(1))
    print("\nWall-clock time per inference:\n")
    print(table(0))
    ghz = clock_ghz()
    isa_cols = [n for n in cols if n.startswith("xnnpack-")]
    if isa_cols and ghz and 1 in threads:
        # Roofline: achieved GFLOP/s (2 flops per multiply-add, one thread, wall time) against
        # one core's FMA peak for the set (baseline: XNNPACK picks its own best kernels).
        print(f"\nAchieved GFLOP/s on one thread against one core's FMA peak ({ghz:.2f} GHz "
              "from /proc/cpuinfo; peak = clock x FMA flops per cycle):\n")
        head = ["model", "G multiply-adds"] + [f"{LABELS[n]} GFLOP/s (% of peak)" for n in isa_cols]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for model in models:
            macs = spec["models"][model].get("multiply_adds")
            if not macs:
                continue
            row = [spec["models"][model].get("label", model), f"{macs / 1e9:.2f}"]
            for n in isa_cols:
                wall = series(n, model, 1, 0)
                if not wall:
                    row.append("n/a")
                    continue
                gflops = 2 * macs / (statistics.median(wall) * 1e6)
                peak = ghz * FLOPS_PER_CYCLE[n.split("-", 1)[1]]
                row.append(f"{gflops:.1f} ({100 * gflops / peak:.0f} % of {peak:.0f})")
            lines.append("| " + " | ".join(row) + " |")
        print("\n".join(lines))
    for (name, model, th), err in sorted(errors.items()):
        print(f"\n{LABELS[name]} on {model} at {th} thread(s): {err}")
    if args.json:
        out = {"machine_start": start_machine, "machine_end": end_machine, "rounds": args.rounds,
               "min_ms": args.min_ms, "notes": notes,
               "results": [{"runner": n, "model": m, "threads": t,
                            "wall_ms": [w for w, _ in v], "cpu_ms": [c for _, c in v]}
                           for (n, m, t), v in sorted(results.items())],
               "errors": [{"runner": n, "model": m, "threads": t, "error": e}
                          for (n, m, t), e in sorted(errors.items())]}
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
