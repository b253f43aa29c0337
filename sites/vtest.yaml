# Demo site: Debian opencv-doc's vtest.avi (768x576, 10 fps), a camera on a building looking
# down at a campus road with people walking on it. docs/SITE.md documents every key.
#
# The road, crosswalk, lane and ground plane below are drawn for the demo: vtest has no marked
# crosswalk and no survey. The crosswalk is put where people in the video walk across the grey
# area (right of the lamp post), and the homography comes from a pinhole model fitted to the
# people's heights in the video (a camera 6.5 m above the ground, horizon 15 px above the image,
# f = 700 px: a 1.7 m person at image row v is 0.153 (v + 15) * 1.7 px tall) - plausible, not
# surveyed. `p2cws run --site sites/vtest.yaml` (./run.sh does).
name: vtest-demo
image_size_px: [768, 576]
# Illustrative WGS84 position of the ground plane's origin (the camera's foot point), for V2X.
reference_position: {lat_deg: 52.3812, lon_deg: -1.5617}

# Pixel <-> metre pairs (x to the image right, y away from the camera). Reprojection error is
# printed by `p2cws site check --site sites/vtest.yaml`.
ground_plane:
  points:
    - {px: [60, 480], m: [-4.25, 9.19]}
    - {px: [720, 480], m: [4.41, 9.19]}
    - {px: [700, 160], m: [11.74, 26.0]}
    - {px: [100, 160], m: [-10.55, 26.0]}
    - {px: [400, 300], m: [0.33, 14.44]}
    - {px: [250, 230], m: [-3.56, 18.57]}

crosswalks:
  - id: cw1
    # Near kerb (the grass edge) first, then the far kerb; points in click order.
    entrance_px: [[[650, 452], [752, 480]], [[640, 170], [735, 158]]]
    polygon_px: [[640, 170], [735, 158], [752, 480], [650, 452]]

# Location semantics (ADE20K class indices: road 6, grass 9, sidewalk 11; pixels outside every
# region are default_ade20k).
default_ade20k: 11
regions:
  - label: road
    ade20k: 6
    polygon_px: &road_px [[0, 195], [120, 198], [260, 205], [330, 210], [420, 200], [520, 190],
                          [600, 160], [650, 130], [700, 105], [768, 100], [768, 495], [700, 470],
                          [600, 430], [500, 385], [420, 345], [350, 305], [300, 285], [200, 268],
                          [100, 260], [0, 255]]
  - label: lawn
    ade20k: 9
    polygon_px: [[0, 255], [100, 260], [200, 268], [300, 285], [350, 305], [420, 345], [500, 385],
                 [600, 430], [700, 470], [768, 495], [768, 576], [0, 576]]
  - label: lawn-north
    ade20k: 9
    polygon_px: [[0, 100], [300, 85], [600, 110], [450, 130], [330, 150], [0, 150]]

roads:
  - {id: campus-road, polygon_px: *road_px}

lanes:
  - id: eastbound
    centerline_px: [[0, 228], [250, 236], [450, 262], [600, 292], [768, 325]]
    width_m: 3.5

detector:
  kind: centernet            # centernet | yolo-darknet | yolo-onnx
  input_size: 512            # network input, pixels (CenterNet's native size); 384 / 320 are
                             # 0.5x / 0.35x the time, lose people < 40 px (docs/PERFORMANCE.md)
  score_threshold: 0.2       # class confidence, [0,1]; 0.2-0.35 only feed the tracker's low-score pass
  nms_iou_threshold: 0.5     # per-class NMS, IoU
  max_detections: 100        # per frame

pose:
  variant: full              # BlazePose GHUM 3D: lite | full | heavy
  roi_scale: 1.25            # crop side / longer box side (MediaPipe's ROI margin)
  min_pose_score: 0.5        # BlazePose pose flag, [0,1]

schedule:
  detect_every_n_frames: 1   # frames; the tracker predicts in between
  # detect_every_n_frames_max: 3  # live sources: grow the interval up to this under load
  pose: true
  pose_min_box_height_px: 24 # smaller people are too few pixels for a pose
  max_poses_per_frame: 32    # largest (nearest) first when there are more
  pose_rate_hz: 15           # per tracked pedestrian (the paper's 15 Hz); 0 = every frame
  # pose_far_rate_hz: 5      # for pedestrians farther than pose_near_crosswalk_m (5 m) from
                             # every crosswalk; default: pose_rate_hz

# Tracker (src/track/tracker.h documents every key). Score gates are set for CenterNet, whose
# person scores are lower than the MOT15 detections the tracker's own defaults were tuned on.
tracker:
  algorithm: default         # sort | default
  high_score: 0.35           # first association pass
  new_track_score: 0.4       # ... and a track needs one such detection to be confirmed
  tentative_start_score: 0.35 # a tentative track starts here: people walking in score 0.35-0.4
                             # for 1-3 frames first (docs/WARNINGS.md, "Tentative pedestrians")
  low_score: 0.2             # second pass (occluded / partial people) down to here

features:
  # mode: pcnc               # pcnc | metric; default: the intention model's mode
  orientation_tau_s: 0.2     # track smoothing of head/body orientation, s (docs/ORIENTATION.md)

intent:
  enabled: true
  # model: out/my.p2int      # default: models/cache/intent-best-nostate.p2int (setup trains it)
  smoothing_tau_s: 0.3       # EMA of P(crossing), seconds
  on_threshold: 0.6          # crossing decision hysteresis
  off_threshold: 0.4

# Collision warnings (docs/WARNINGS.md lists every key with its source). The engine works in the
# ground plane's metres; vehicles come from the camera's tracks and from OBU reports
# (`p2cws run --vehicle-reports sites/vtest-obu.jsonl`, a scripted car for this demo).
warnings:
  horizon_s: 8               # look-ahead
  p_enter: 0.5               # a standing pedestrian with P(crossing) >= this starts to cross
  fuse_radius_m: 3.0         # an OBU vehicle replaces a camera vehicle track this close
