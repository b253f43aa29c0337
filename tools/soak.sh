#!/usr/bin/env bash
# Soak and glass-to-MQTT latency run of `p2cws serve` (docs/PERFORMANCE.md, "Service soak"):
# the full pipeline on the demo video looped at its own 10 fps as a stand-in camera, a local
# mosquitto on a free loopback port, a scripted warning re-issued every 100 ms (so every
# processed frame carries one: glass-to-MQTT is measured on each), /metrics sampled every
# minute into a CSV (RSS, FPS in / processed, drops, latency, glass-to-MQTT).
#   tools/soak.sh [MINUTES=30] [OUT=out/soak] [POSE=lite] [THREADS=2]
# Stops by itself; prints the CSV and the final summary. Everything stays on 127.0.0.1.
set -euo pipefail
MIN=${1:-30}
OUT=${2:-out/soak}
POSE=${3:-lite}
THREADS=${4:-2}
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BIN=${P2CWS_BIN:-$ROOT/build/p2cws}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
MQTT_PORT=$(free_port)
HTTP_PORT=$(free_port)
printf 'listener %s 127.0.0.1\nallow_anonymous true\nuser %s\n' "$MQTT_PORT" "$(id -un)" > "$OUT/mosquitto.conf"
mosquitto -c "$OUT/mosquitto.conf" > "$OUT/mosquitto.log" 2>&1 &
BROKER=$!
trap 'kill $BROKER 2>/dev/null || true; [ -n "${SERVE:-}" ] && kill $SERVE 2>/dev/null || true' EXIT
SECONDS_TOTAL=$((MIN * 60))
python3 - "$OUT/warn.jsonl" "$SECONDS_TOTAL" <<'PY'
import json, sys
path, total = sys.argv[1], int(sys.argv[2])
with open(path, "w") as f:
    # One conflict per 10 s of video time, re-issued at 10 Hz (the engine's rate).
    for k in range(total * 10 + 50):
        t = k / 10
        cid = f"soak-{int(t // 10)}"
        f.write(json.dumps({"t_s": t, "conflict_id": cid, "kind": "new" if k % 100 == 0 else "update",
                            "level": "warning", "pedestrian_id": 1, "vehicle_id": "obu-1",
                            "time_to_conflict_s": 2.0, "p_crossing": 0.8}) + "\n")
PY
cat > "$OUT/service.yaml" <<YAML
rsu_id: soak
source: {uri: demo, loop: true, realtime: true}
pipeline: {enabled: true, config: $ROOT/sites/vtest.yaml, pose_variant: $POSE, threads: $THREADS}
mqtt: {host: 127.0.0.1, port: $MQTT_PORT}
http: {port: $HTTP_PORT}
scripted_warnings: $OUT/warn.jsonl
YAML
"$BIN" serve --config "$OUT/service.yaml" --run-for $((SECONDS_TOTAL + 5)) > "$OUT/summary.json" 2> "$OUT/serve.log" &
SERVE=$!
metric() { grep -E "^$1 " "$OUT/metrics.txt" | awk '{print $2}' | head -1; }
echo "minute,rss_mb,fps_in,fps_processed,captured,processed,dropped_capture,latency_p50_ms,latency_p99_ms,glass_to_mqtt_p50_ms,glass_to_mqtt_p99_ms,warnings_acked" > "$OUT/soak.csv"
for m in $(seq 1 "$MIN"); do
  sleep 60
  curl -s "http://127.0.0.1:$HTTP_PORT/metrics" > "$OUT/metrics.txt" || { echo "serve not answering"; break; }
  echo "$m,$(awk -v b="$(metric p2cws_resident_bytes)" 'BEGIN{printf "%.1f", b/1048576}'),$(metric 'p2cws_fps\{kind="in"\}'),$(metric 'p2cws_fps\{kind="processed"\}'),$(metric 'p2cws_frames_total\{fate="captured"\}'),$(metric 'p2cws_frames_total\{fate="processed"\}'),$(metric 'p2cws_frames_total\{fate="dropped_capture"\}'),$(metric 'p2cws_latency_ms\{quantile="0.5"\}'),$(metric 'p2cws_latency_ms\{quantile="0.99"\}'),$(metric 'p2cws_glass_to_mqtt_ms\{quantile="0.5"\}'),$(metric 'p2cws_glass_to_mqtt_ms\{quantile="0.99"\}'),$(metric 'p2cws_mqtt_warnings_total\{outcome="acked"\}')" >> "$OUT/soak.csv"
  tail -1 "$OUT/soak.csv"
done
wait $SERVE || true
SERVE=
cat "$OUT/soak.csv"
cat "$OUT/summary.json"
