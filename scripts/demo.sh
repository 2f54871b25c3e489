#!/usr/bin/env bash
# The main job on built-in examples, as the README's first command runs it:
#   1. simulate a greenhouse drive (seed 000's mono camera over the tape-marked lab floor) and
#      a field pass (seed 001's downward stereo pair on the lathe over soil), with ground truth;
#   2. summarise what was written (`agrivo info`);
#   3. evaluate a bundled odometer estimate against its ground truth (`agrivo eval`).
# Output goes to build/example/. The odometers (issues 4 and 5) will slot in between 2 and 3.
set -euo pipefail
cd "$(dirname "$0")/.."
AGRIVO=build/bin/agrivo
OUT=build/example
mkdir -p "$OUT"
echo "== simulate: greenhouse drive, 0.61 m over the tape floor (seed 000 rig)"
"$AGRIVO" simulate mono-straight-tape-0.61m -o "$OUT/greenhouse"
echo "== simulate: field pass, 10 lathe steps of 10 mm over soil (seed 001 stereo rig)"
"$AGRIVO" simulate lathe-soil-flat --frames 11 -o "$OUT/field"
echo "== info"
"$AGRIVO" info "$OUT/greenhouse"
"$AGRIVO" info "$OUT/field"
echo "== eval: bundled estimate of a greenhouse aisle drive against its ground truth"
"$AGRIVO" eval examples/data/aisle_gt.tum examples/data/aisle_est.tum
echo "demo: sequences in $OUT/greenhouse and $OUT/field (ASL layout, ground truth in groundtruth.tum)"
