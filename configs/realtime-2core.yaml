# 30 FPS on a 2-core road-side unit with detection on every frame and every confirmed pedestrian
# posed at the camera's rate (the vtest real-time target; docs/PERFORMANCE.md "Two cores"). Layer
# it over a site file; only these keys change, the site's other detector/pose keys stay:
#
#   p2cws run --site sites/vtest.yaml --config configs/realtime-2core.yaml --input vtest.avi
#
# vtest.avi on 2 idle AMD EPYC vCPUs: 33.9 FPS with the annotated video (512 + full, the
# defaults: 22.6). What it costs there, against the defaults (tools/compare_runs.py): the same
# pedestrians >= 40 px tall (98.9-99.6 %), P(crossing) within 0.019 on average, the four
# conflicts that reach the warning level at the same times, and two more: one pedestrian's track
# breaks and its new id gets a second conflict (15.5 s), and the parked van's camera track
# makes one (74.7 s); people under 40 px tall are found differently (the 384-row input sees
# them 25 % smaller than the stretched 512 input does).
detector:
  # The aspect-matched conversion for 4:3 cameras (768x576, 640x480): the 512 model's
  # horizontal resolution without stretching, 75 % of its time. 16:9 cameras: [512, 288].
  input_size: [512, 384]
pose:
  variant: lite              # 0.5x of full's time; same warnings on vtest
