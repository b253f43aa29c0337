# Demo of the whole service on the bundled video: the pipeline with the site and warning engine
# of sites/vtest.yaml, the scripted OBU vehicle of sites/vtest-obu.jsonl replayed in video time,
# MQTT to a local mosquitto (start one: `mosquitto -p 1883`), dashboard on http://127.0.0.1:8080/
# (saving the site needs the token the log names: ./var/dashboard.token unless /var/lib/p2cws is
# writable).
#   build/p2cws serve --config configs/service-demo.yaml
rsu_id: demo
source: {uri: demo, realtime: true}      # the file at its own 10 fps, once (add loop: true to repeat)
site: ../sites/vtest.yaml
pipeline: {enabled: true, config: ../sites/vtest.yaml, pose_variant: lite}
mqtt: {host: 127.0.0.1, port: 1883}
http: {port: 8080}
vehicle_reports_file: ../sites/vtest-obu.jsonl
