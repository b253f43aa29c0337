#!/usr/bin/env bash
# Runs the list of attacks docs/SERVICE.md ("Attacks and what stops them") records against a
# running local `p2cws serve`, one PASS/FAIL line each, and exits with the number of FAILs.
#
#   tools/attack.sh --url http://127.0.0.1:8080 [--site FILE] [--token-file FILE]
#                   [--mqtt HOST:PORT --rsu-id ID] [--cam-port N] [--quick]
#
#   --site        the site file the dashboard edits: checked byte for byte after every attempt
#                 to change it (without it, GET /api/site is compared instead)
#   --token-file  the dashboard token (http.auth.token_file): also try a valid-token save of a
#                 site for another camera size, which must be refused
#   --mqtt        broker of the unit, with --rsu-id: huge / deep / NaN vehicle reports
#                 (mosquitto_pub when installed, else a minimal publisher in python3)
#   --cam-port    the unit's v2x.cam_listen_port: garbage CAM datagrams
#   --quick       the slow-connection attacks hold for 6 s instead of 12
#   --skip LIST   leave out attacks (comma-separated): deep, csrf, host, traversal, huge, camera,
#                 parallel, slow, mqtt, cam (e.g. --skip deep to see what else an unfixed
#                 unit fails once the deep body no longer kills it first)
#
# Needs curl and python3 (the raw-socket attacks). Nothing here needs root; nothing is sent
# anywhere but the unit's own addresses.
set -uo pipefail

URL=http://127.0.0.1:8080 SITE="" TOKEN_FILE="" MQTT="" RSU_ID="" CAM_PORT="" HOLD=12 SKIP=""
while [ $# -gt 0 ]; do
  case "$1" in
    --url) URL="$2"; shift 2 ;;
    --site) SITE="$2"; shift 2 ;;
    --token-file) TOKEN_FILE="$2"; shift 2 ;;
    --mqtt) MQTT="$2"; shift 2 ;;
    --rsu-id) RSU_ID="$2"; shift 2 ;;
    --cam-port) CAM_PORT="$2"; shift 2 ;;
    --quick) HOLD=6; shift ;;
    --skip) SKIP=",$2,"; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "attack.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
HOSTPORT=${URL#http://}; HOSTPORT=${HOSTPORT%%/*}
HOST=${HOSTPORT%:*}; PORT=${HOSTPORT##*:}
FAILS=0
TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT

want() { case "$SKIP" in *",$1,"*) echo "SKIP $1 (--skip)"; return 1 ;; esac; }
pass() { echo "PASS $*"; }
fail() { echo "FAIL $*"; FAILS=$((FAILS + 1)); }
code() { curl -s -o "$TMP/body" -w '%{http_code}' -m 5 "$@"; }  # status, body in $TMP/body
alive() { [ "$(code "$URL/healthz")" != "000" ]; }
site_state() {
  if [ -n "$SITE" ]; then sha256sum < "$SITE"; else curl -s -m 5 "$URL/api/site" | sha256sum; fi
}
metric() {  # sum of the samples of a metric whose line starts with $1
  curl -s -m 5 "$URL/metrics" | awk -v m="$1" 'index($0, m) == 1 { s += $NF } END { print s + 0 }'
}

alive || { echo "attack.sh: nothing answers $URL/healthz" >&2; exit 2; }
echo "attack.sh: $URL ($(date -u +%FT%TZ))"
BEFORE=$(site_state)
WIPE='{"crosswalks":null,"lanes":null}'
python3 -c "print('{\"regions\": ' + '[' * 10000 + ']' * 10000 + '}')" > "$TMP/deep.json"

# 1. A 20 KB body nested 10 000 levels deep (it once crashed the editor's JSON -> YAML).
if want deep; then
c=$(code -X POST -H 'Content-Type: application/json' --data-binary @"$TMP/deep.json" \
  "$URL/api/site?dry_run=1")
if [ "$c" = 400 ] && alive; then pass "deep JSON body (10 000 levels): $c, service alive"
else fail "deep JSON body (10 000 levels): got '$c', alive: $(alive && echo yes || echo no)"; fi
fi

# 2. Cross-origin writes: a page's no-cors text/plain fetch, a JSON one with a foreign Origin,
#    a text/plain form, and a request without the token.
if want csrf; then
c1=$(code -X POST -H 'Origin: http://evil.example' -H 'Content-Type: text/plain' \
  --data "$WIPE" "$URL/api/site")
c2=$(code -X POST -H 'Origin: http://evil.example' -H 'Content-Type: application/json' \
  --data "$WIPE" "$URL/api/site")
c3=$(code -X POST -H 'Origin: null' -H 'Content-Type: application/x-www-form-urlencoded' \
  --data 'crosswalks=' "$URL/api/site")
c4=$(code -X POST -H 'Content-Type: application/json' --data "$WIPE" "$URL/api/site")
if [ "$(site_state)" = "$BEFORE" ] && [[ "$c1$c2$c3$c4" =~ ^(4[0-9][0-9]){4}$ ]]; then
  pass "cross-origin / unauthenticated POST /api/site: $c1 $c2 $c3 $c4, site unchanged"
else
  fail "cross-origin / unauthenticated POST /api/site: $c1 $c2 $c3 $c4, site changed: " \
       "$([ "$(site_state)" = "$BEFORE" ] && echo no || echo YES)"
  BEFORE=$(site_state)
fi
fi

# 3. A forged Host (DNS rebinding: the attacker's name pointed at the unit).
if want host; then
bad=""
for p in / /editor "/frame.jpg?raw=1" /api/site /api/state /metrics /healthz; do
  c=$(code -H 'Host: evil.example' "$URL$p"); [ "$c" = 421 ] || bad="$bad $p:$c"
done
if [ -z "$bad" ]; then pass "forged Host evil.example: 421 on every route"
else fail "forged Host evil.example answered:$bad"; fi
fi

# 4. Path traversal (the dashboard serves no files; nothing outside its routes).
if want traversal; then
bad=""
for p in /../../etc/passwd /%2e%2e/%2e%2e/etc/passwd "/frame.jpg/../../../etc/passwd" \
         "/..%2f..%2f..%2fetc%2fpasswd" "/api/site/../../../../etc/shadow"; do
  c=$(curl -s -o "$TMP/body" -w '%{http_code}' -m 5 --path-as-is "$URL$p")
  if grep -q 'root:' "$TMP/body" || [[ ! "$c" =~ ^4 ]]; then bad="$bad $p:$c"; fi
done
if [ -z "$bad" ]; then pass "path traversal: nothing served outside the routes"
else fail "path traversal answered:$bad"; fi
fi

# 5. Huge URL, huge header, many headers.
if want huge; then
big=$(head -c 100000 /dev/zero | tr '\0' a)
c1=$(code "$URL/$big")
c2=$(code -H "X-Big: $big" "$URL/healthz")
hdrs=(); for i in $(seq 1 2000); do hdrs+=(-H "X-H$i: v"); done
c3=$(code "${hdrs[@]}" "$URL/healthz")
if [[ "$c1" =~ ^4 ]] && [[ "$c2" =~ ^4 ]] && [[ "$c3" =~ ^4 ]] && alive; then
  pass "huge URL / header / 2000 headers: $c1 $c2 $c3, service alive"
else fail "huge URL / header / 2000 headers: $c1 $c2 $c3"; fi
fi

# 6. A site for a camera the unit does not have, with a valid token (the next start would exit).
if want camera; then
if [ -n "$TOKEN_FILE" ]; then
  c=$(code -X POST -H 'Content-Type: application/json' \
    -H "Authorization: Bearer $(tr -d ' \n' < "$TOKEN_FILE")" \
    --data '{"image_size_px": [1920, 1080]}' "$URL/api/site")
  if [ "$c" = 422 ] && [ "$(site_state)" = "$BEFORE" ]; then
    pass "site for another camera size (valid token): $c, site unchanged"
  else fail "site for another camera size (valid token): $c"; BEFORE=$(site_state); fi
fi
fi

# 7. 200 parallel clients.
if want parallel; then
n=$(seq 200 | xargs -P 200 -I{} curl -s -o /dev/null -w '%{http_code}\n' -m 10 "$URL/healthz" |
    grep -cE '^(200|503)$')
if [ "$n" = 200 ]; then pass "200 parallel clients: all 200 answered"
else fail "200 parallel clients: $n of 200 answered"; fi
fi

# 8. Slow connections (one header line every 4 s), 8 then 64: /healthz and /metrics meanwhile.
if want slow; then
for N in 8 64; do
  out=$(python3 - "$HOST" "$PORT" "$N" "$HOLD" <<'EOF'
import socket, sys, time
host, port, n, hold = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
slow = []
try:
    for i in range(n):
        s = socket.create_connection((host, port))
        s.send(b"GET / HTTP/1.1\r\nHost: %s\r\n" % host.encode())
        slow.append(s)
except OSError as e:
    print("99 (%s)" % e.strerror)
    sys.exit(0)
def probe(path):
    t = time.time()
    try:
        s = socket.create_connection((host, port), timeout=5)
        s.send(b"GET %s HTTP/1.1\r\nHost: %s\r\nConnection: close\r\n\r\n" % (path.encode(), host.encode()))
        d = s.recv(16)
        s.close()
        return time.time() - t if d.startswith(b"HTTP/1.1") else 99
    except OSError:
        return 99
worst, t0, last = 0.0, time.time(), time.time()
while time.time() - t0 < hold:
    worst = max(worst, probe("/healthz"), probe("/metrics"))
    if time.time() - last >= 4:
        for s in slow:
            try: s.send(b"X-Slow: 1\r\n")
            except OSError: pass
        last = time.time()
    time.sleep(0.25)
print("%.3f" % worst)
EOF
)
  if [[ "$out" =~ ^[0-9.]+$ ]] && awk -v w="$out" 'BEGIN { exit !(w < 1.0) }'; then
    pass "$N slow connections for ${HOLD} s: /healthz and /metrics within ${out} s"
  else fail "$N slow connections for ${HOLD} s: slowest /healthz or /metrics ${out} s"; fi
done
fi

# 9. Vehicle reports over MQTT: huge, deep, NaN. mosquitto_pub when installed, else a minimal
#    MQTT 3.1.1 publisher (CONNECT, PUBLISH QoS 0, DISCONNECT: OASIS MQTT 3.1.1 §3.1, §3.3).
if want mqtt; then
pub() {  # pub FILE
  if command -v mosquitto_pub > /dev/null; then
    mosquitto_pub -h "${MQTT%:*}" -p "${MQTT##*:}" -t "p2cws/$RSU_ID/vehicle_reports" -f "$1"
  else
    python3 - "${MQTT%:*}" "${MQTT##*:}" "p2cws/$RSU_ID/vehicle_reports" "$1" <<'PY'
import socket, sys
host, port, topic, path = sys.argv[1], int(sys.argv[2]), sys.argv[3].encode(), sys.argv[4]
payload = open(path, 'rb').read()
def packet(kind, body):
    n, out = len(body), bytearray([kind])
    while True:
        b, n = n % 128, n // 128
        out.append(b | (128 if n else 0))
        if not n: break
    return bytes(out) + body
s = socket.create_connection((host, port), timeout=5)
cid = b"p2cws-attack"
s.sendall(packet(0x10, b"\x00\x04MQTT\x04\x02\x00\x0a" + len(cid).to_bytes(2, "big") + cid))
s.recv(4)  # CONNACK
s.sendall(packet(0x30, len(topic).to_bytes(2, "big") + topic + payload))
s.sendall(b"\xe0\x00")
s.close()
PY
  fi
}
if [ -n "$MQTT" ] && [ -n "$RSU_ID" ]; then
  r0=$(metric p2cws_vehicle_reports_rejected_total)
  head -c 1000000 /dev/zero | tr '\0' x > "$TMP/huge"
  echo '{"id":"nan","t_s":NaN,"x_m":NaN,"y_m":1e999,"speed_mps":-Infinity}' > "$TMP/nan"
  echo '{"id":"x","t_s":1e308,"x_m":1e308,"y_m":-1e308,"speed_mps":1e308,"heading_deg":1e308}' \
    > "$TMP/inf"
  for f in "$TMP/huge" "$TMP/deep.json" "$TMP/nan" "$TMP/inf"; do pub "$f"; done
  sleep 1
  r1=$(metric p2cws_vehicle_reports_rejected_total)
  if alive && [ "$((r1 - r0))" -ge 4 ]; then
    pass "huge / deep / NaN MQTT vehicle reports: $((r1 - r0)) rejected, service alive"
  else fail "huge / deep / NaN MQTT vehicle reports: $((r1 - r0)) of 4 rejected"; fi
else
  echo "SKIP MQTT vehicle reports (give --mqtt HOST:PORT --rsu-id ID)"
fi
fi

# 10. Garbage CAM datagrams.
if want cam; then
if [ -n "$CAM_PORT" ]; then
  c0=$(metric 'p2cws_cam_total{outcome="rejected"}')
  for i in $(seq 1 50); do
    head -c $((RANDOM % 1400 + 1)) /dev/urandom > /dev/udp/127.0.0.1/"$CAM_PORT"
  done
  head -c 65000 /dev/urandom > /dev/udp/127.0.0.1/"$CAM_PORT" 2> /dev/null
  sleep 1
  c1=$(metric 'p2cws_cam_total{outcome="rejected"}')
  if alive && [ "$((c1 - c0))" -ge 50 ]; then
    pass "garbage CAM datagrams: $((c1 - c0)) rejected and counted, service alive"
  else fail "garbage CAM datagrams: $((c1 - c0)) of 50 counted (p2cws_cam_total on /metrics)"; fi
else
  echo "SKIP garbage CAM datagrams (give --cam-port N: the unit's v2x.cam_listen_port)"
fi
fi

if alive; then pass "the service still answers /healthz"; else fail "the service is gone"; fi
echo "attack.sh: $FAILS failed"
exit $FAILS
