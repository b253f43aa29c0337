#!/usr/bin/env bash
# The 1080p30 live measurement (docs/PERFORMANCE.md, "Live at 1080p30"):
# vtest.avi scaled to 1920x1080 and resampled to 30 fps with ffmpeg (H.264, as cameras send
# it; made once and kept in OUT), played by `p2cws serve` in real time as a stand-in camera
# (live mode: the capture thread keeps only the newest frame, drops are counted), with the demo
# site scaled to the new size (tools/scale_site.py) and its OBU car, so the whole chain runs:
# detection, tracking, pose, scene, intention, warning decision. No broker: the measured
# latency is glass-to-decision (frame arrival at the capture thread -> the pipeline's result,
# warnings included), the runtime's `latency_ms`.
#
#   tools/bench_live.sh [SECONDS=60] [OUT=out/bench-live] [POSE=lite] [PIPELINE_THREADS=2]
#                       [DETECTOR_INPUT=512 | WxH, e.g. 512x288] [DETECTOR_RESIZE=stretch]
#                       [POSE_FAR_RATE_HZ=]
#                       [DETECT_EVERY_N_FRAMES_MAX=] (the adaptive detect interval)
#                       [SOURCE=file | rtsp]
#
# SOURCE=rtsp serves the same H.264 over RTSP from 127.0.0.1 (tools/rtsp_test_server.py
# --passthrough: packets only, no encoding on this machine, paced at the file's timestamps) and
# serve reads rtsp://127.0.0.1:PORT/cam, as from a camera on the network; the file source
# decodes the same stream on the capture thread without the network.
#
# Prints serve's JSON summary and one line: captured / processed FPS, dropped, latency p50 /
# p99, pedestrians analysed per second, peak RSS. Everything stays on this machine.
set -euo pipefail
SECS=${1:-60}
OUT=${2:-out/bench-live}
POSE=${3:-lite}
PT=${4:-2}
DET=${5:-512}
RESIZE=${6:-stretch}
FAR=${7:-}
KMAX=${8:-}
SOURCE=${9:-file}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BIN=${P2CWS_BIN:-$ROOT/build/p2cws}
SRC=${P2CWS_DEMO_VIDEO:-/usr/share/doc/opencv-doc/examples/data/vtest.avi}
[ -x "$BIN" ] || { echo "bench_live: no p2cws binary at $BIN (build first)" >&2; exit 2; }
[ -f "$SRC" ] || { echo "bench_live: no demo video at $SRC (apt-get install opencv-doc)" >&2; exit 2; }
command -v ffmpeg > /dev/null || { echo "bench_live: needs ffmpeg (apt-get install ffmpeg)" >&2; exit 2; }
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
VIDEO=$OUT/vtest-1080p30.mp4
if [ ! -s "$VIDEO" ]; then
  echo "bench_live: making $VIDEO (1920x1080, 30 fps, H.264) ..." >&2
  ffmpeg -loglevel error -y -i "$SRC" -vf "scale=1920:1080,fps=30" -c:v libx264 -preset veryfast \
    -pix_fmt yuv420p -g 30 -bf 0 "$VIDEO.tmp.mp4"
  mv "$VIDEO.tmp.mp4" "$VIDEO"
fi
python3 "$ROOT/tools/scale_site.py" "$ROOT/sites/vtest.yaml" 1920 1080 "$OUT/site-1080p.yaml"
# The site file carries the pipeline sections too (serve's pipeline.config): set the detector.
python3 - "$OUT/site-1080p.yaml" "$DET" "$RESIZE" "$FAR" "$KMAX" <<'PY'
import sys, yaml
path, size, resize, far, kmax = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5]
# 512 (square) or WxH, e.g. 512x288: the aspect-matched conversion for 16:9 (models/manifest)
size = [int(v) for v in size.split("x")] if "x" in size else int(size)
site = yaml.safe_load(open(path))
site.setdefault("detector", {}).update({"input_size": size, "resize": resize})
if far:
    site.setdefault("schedule", {})["pose_far_rate_hz"] = float(far)
if kmax:
    site.setdefault("schedule", {})["detect_every_n_frames_max"] = int(kmax)
open(path, "w").write(yaml.safe_dump(site, sort_keys=False, default_flow_style=None, width=100))
PY
URI=$VIDEO
SERVER_PID=
if [ "$SOURCE" = rtsp ]; then
  PORT=$((20000 + RANDOM % 20000))
  /usr/bin/python3 "$ROOT/tools/rtsp_test_server.py" --port "$PORT" --file "$VIDEO" --passthrough \
    > "$OUT/rtsp.log" 2>&1 &
  SERVER_PID=$!
  trap 'kill "$SERVER_PID" 2> /dev/null || true' EXIT
  for _ in $(seq 50); do grep -q READY "$OUT/rtsp.log" && break; sleep 0.1; done
  grep -q READY "$OUT/rtsp.log" || { echo "bench_live: RTSP server did not start:" >&2; cat "$OUT/rtsp.log" >&2; exit 1; }
  URI=rtsp://127.0.0.1:$PORT/cam
elif [ "$SOURCE" != file ]; then
  echo "bench_live: SOURCE must be file or rtsp, not '$SOURCE'" >&2
  exit 2
fi
cat > "$OUT/service.yaml" <<YAML
rsu_id: bench-live
source: {uri: $URI, realtime: true}
site: $OUT/site-1080p.yaml
pipeline: {enabled: true, config: $OUT/site-1080p.yaml, pose_variant: $POSE}
http: {enabled: false}
vehicle_reports_file: $ROOT/sites/vtest-obu.jsonl
runtime: {pipeline_threads: $PT}
YAML
"$BIN" serve --config "$OUT/service.yaml" --run-for "$SECS" > "$OUT/summary.json" 2> "$OUT/serve.log" || {
  echo "bench_live: serve failed, see $OUT/serve.log" >&2
  tail -5 "$OUT/serve.log" >&2
  exit 1
}
cat "$OUT/summary.json"
if [ -n "$SERVER_PID" ]; then
  # The stand-in camera shares the cores: say how much of them it took.
  ticks=$(awk '{print $14 + $15}' "/proc/$SERVER_PID/stat" 2> /dev/null || echo 0)
  echo "bench_live: the RTSP server used $(awk -v t="$ticks" -v hz="$(getconf CLK_TCK)" \
    -v s="$SECS" 'BEGIN { printf "%.1f", 100 * t / hz / s }') % of one core" >&2
fi
python3 - "$OUT/summary.json" "$POSE" "$PT" "$DET" "$RESIZE" "$SOURCE" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
f, p = s["runtime"], s
w = s["wall_s"]
stages = {k: v["ms_per_frame"] for k, v in s.get("stages", {}).items()}
print(f"1080p30 live from {sys.argv[6]}, pose {sys.argv[2]} (far {p.get('poses_far_from_crosswalks', 0)} crops), detector {sys.argv[4]} {sys.argv[5]}, pipeline threads "
      f"{sys.argv[3]}: {w:.0f} s, captured {f['captured'] / w:.1f} fps, processed "
      f"{f['processed'] / w:.1f} fps, dropped at capture {f['dropped_capture']} "
      f"({100 * f['dropped_capture'] / max(1, f['captured']):.0f} %), glass-to-decision p50 "
      f"{f['latency_ms']['p50']:.1f} / p99 {f['latency_ms']['p99']:.1f} ms, pedestrians analysed "
      f"{p.get('pedestrians_per_s', 0):.0f}/s ({p.get('pedestrian_rows', 0) / max(1, f['processed']):.1f} "
      f"per frame), detector interval {p.get('detect_interval', 1)} (max seen "
      f"{p.get('detect_interval_max_seen', 1)}), peak RSS {s['peak_rss_mb']:.0f} MiB, stages ms/frame "
      + ", ".join(f"{k} {v:.1f}" for k, v in stages.items() if v >= 0.05))
PY
