# p2cws serve --config configs/service.yaml — every key, with its default, documented in
# docs/SERVICE.md. Paths are relative to the working directory (or to this file).
rsu_id: rsu-1                     # names this unit in MQTT topics (p2cws/<rsu_id>/...)

source:
  uri: demo                       # rtsp://cam/stream | http://... | cam:0 | file | folder | demo (vtest.avi)
  loop: true                      # files: start again at the end (a stand-in camera)
  realtime: true                  # files: deliver at the file's own frame rate
  reconnect_delay_s: 1.0          # live: first backoff, doubled per failure, +-30 % jitter
  reconnect_max_delay_s: 30       # live: backoff cap (reconnects forever)
  open_timeout_s: 10              # live: connect + probe
  read_timeout_s: 5               # live: no frame this long = stream lost
  frozen_after_s: 3               # live: identical frames / stuck timestamps this long = frozen
  frozen_reconnect_s: 10          # live: frozen this long = reopen the stream

# site: sites/vtest.yaml          # site YAML: crosswalks, regions, ground plane (the editor saves here)

pipeline:
  enabled: true                   # false: camera + MQTT + dashboard only (e.g. to calibrate the site)
  config: sites/vtest.yaml        # detector / pose / schedule / tracker sections
  pose_variant: lite              # lite | full | heavy (lite meets 1080p30, docs/PERFORMANCE.md)
  threads: 1                      # inference threads per model: 1 on a 2-core unit (two pipeline
                                  # threads below use both cores; 2 per model was slower)

mqtt:
  enabled: true
  host: 127.0.0.1
  port: 1883
  # topic_prefix: p2cws/rsu-1     # default p2cws/<rsu_id>
  # username: rsu-1
  # password_file: /etc/p2cws/mqtt-password
  # tls: {ca_file: /etc/p2cws/ca.pem, cert_file: /etc/p2cws/rsu.pem, key_file: /etc/p2cws/rsu.key}
  warning_validity_s: 2.5         # DENM-like validity; MQTT 5 message expiry of each warning
  objects_rate_hz: 10             # object lists (QoS 0)
  status_period_s: 5              # retained status refresh

http:
  enabled: true
  bind: 127.0.0.1                 # loopback only; put a reverse proxy in front for remote access
  port: 8080
  jpeg_rate_hz: 5
  allowed_hosts: []               # names besides the bind address, localhost, 127.0.0.1, [::1]
                                  # (e.g. [rsu-7.example, "proxy.example:8443"]); others get 421
  auth:
    enabled: true                 # false: anyone reaching the port may change the site (loopback only!)
    # token_file: /var/lib/p2cws/dashboard.token   # default <state_dir>/dashboard.token, made 0600
  threads: 32                     # request workers; slow clients never hold one (docs/SERVICE.md)
  header_timeout_s: 5             # request head complete within this of the accept, else 408
  request_timeout_s: 10           # whole request (body too) within this, else 408
  max_connections: 512            # waiting for their request, all clients
  max_connections_per_client: 128 # open per client address (its oldest waiting one makes room)

# state_dir: /var/lib/p2cws       # kept across restarts (the dashboard token); default
                                  # /var/lib/p2cws when writable, else ./var

analytics:                        # the conflict record (docs/ANALYTICS.md); also MQTT <prefix>/conflicts
  enabled: true
  # db: /var/lib/p2cws/conflicts.sqlite   # default <state_dir>/conflicts.sqlite
  retention_days: 90              # older conflicts and counts are deleted (0: keep all)
  max_megabytes: 1024             # the oldest conflicts go first beyond this (0: no cap)
  camera: main                    # names this camera in the record
  clips: true                     # <dir of db>/clips/<rsu_id>-<id>.mp4 per warning-level conflict
  max_clip_megabytes: 2048        # all clips together; the oldest go first (0: no cap)

privacy:                          # every image out of the unit (clips, live view, annotated video)
  faces: blur                     # blur | off; replaces the pipeline config's privacy: section

v2x:                              # ETSI DENM/CPM out, CAM in (docs/V2X.md); needs site.reference_position
  enabled: false                  # the section alone turns it on; false keeps it off
  forward_host: 127.0.0.1         # the RSU's GeoNetworking/BTP forwarder (UDP) ...
  forward_port: 4400
  pcap: ""                        # ... and/or a pcap file (tshark dissects it)
  station_id: 1                   # this RSU's ITS station id
  clock: unsynchronised           # synchronised only when GNSS/PTP disciplines the clock; else nothing is sent
  cam_listen_port: 0              # > 0: receive CAMs here (they join the vehicle reports)
  mapem_listen_port: 0            # > 0: receive MAPEMs here (BTP port 2003)
  spatem_listen_port: 0           # > 0: SPATEMs (BTP 2004); = mapem_listen_port: one socket
  # intersection_id: 12           # only this intersection's SPATEM states reach the engine
  cam_bind: 127.0.0.1

vehicle_reports:                  # OBU reports on p2cws/<rsu_id>/vehicle_reports (docs/MQTT.md)
  max_speed_mps: 70
  max_age_s: 2.0
  max_future_s: 0.1
  max_rate_hz: 20
  expiry_s: 1.5

watchdog_progress_s: 5            # systemd WATCHDOG=1 only while a frame was processed this recently
status_period_s: 1                # health -> MQTT status / systemd STATUS

runtime:
  pipeline_threads: 2             # 2: next frame's detection beside this frame's pose etc.; 1: one thread
