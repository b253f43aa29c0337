#!/usr/bin/env bash
# Set up everything (scripts/setup.sh), then run the main job on the bundled demo video
# (Debian opencv-doc's vtest.avi) or on the arguments given: ./run.sh [p2cws run options]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
P2CWS_BUILD_TARGETS=p2cws bash "$ROOT/scripts/setup.sh" -DP2CWS_BUILD_BENCH=OFF
OUT=${P2CWS_OUT:-$ROOT/out/demo}
demo=0
if [ $# -eq 0 ]; then
  demo=1
  # The demo: vtest.avi with its site (crosswalk, regions, ground plane) and a scripted OBU car
  # that drives through the crosswalk while people cross (sites/vtest-obu.jsonl).
  set -- --input /usr/share/doc/opencv-doc/examples/data/vtest.avi --site "$ROOT/sites/vtest.yaml" \
    --vehicle-reports "$ROOT/sites/vtest-obu.jsonl" --out "$OUT"
fi
"$ROOT/build/p2cws" run "$@"
if [ "$demo" = 1 ]; then
  # What a traffic engineer looks at afterwards (docs/ANALYTICS.md): the conflict record's report.
  "$ROOT/build/p2cws" report --db "$OUT/conflicts.sqlite" --out "$OUT"
  echo "open $OUT/report.html in a browser (e.g. xdg-open $OUT/report.html)"
fi
