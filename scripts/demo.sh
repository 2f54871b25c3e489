#!/usr/bin/env bash
# The main job on built-in examples, as the README's first command runs it:
#   1. simulate a greenhouse drive (seed 000's mono camera, 0.61 m over the tape-marked lab
#      floor) and a field pass (seed 001's downward stereo pair on the lathe, 200 mm over
#      sugar beet with weeds and up to ~96 mm of relief), with ground truth;
#   2. run both odometers on them, agrivo's default preset and the seed papers' method, and
#      print their accuracy against the ground truth (`agrivo odometry`, `agrivo eval`);
#   3. summarise what was written (`agrivo info`).
# Output goes to build/example/.
set -euo pipefail
cd "$(dirname "$0")/.."
AGRIVO=build/bin/agrivo
OUT=build/example
mkdir -p "$OUT"
echo "== simulate: greenhouse drive, 0.61 m over the tape floor (seed 000 mono rig)"
"$AGRIVO" simulate mono-straight-tape-0.61m -o "$OUT/greenhouse"
echo "== simulate: field pass, 20 lathe steps of 10 mm over uneven sugar beet with weeds (seed 001 stereo rig)"
"$AGRIVO" simulate lathe-sugar-beet-weeds-uneven --frames 21 -o "$OUT/field"
for preset in default seed; do
  echo "== odometry, $preset preset: greenhouse drive (mono-ground pipeline)"
  "$AGRIVO" odometry "$OUT/greenhouse" --preset "$preset" -o "$OUT/greenhouse.$preset.tum" \
    --log "$OUT/greenhouse.$preset.csv" -q
  echo "== odometry, $preset preset: field pass (stereo-down pipeline)"
  "$AGRIVO" odometry "$OUT/field" --preset "$preset" -o "$OUT/field.$preset.tum" \
    --log "$OUT/field.$preset.csv" -q
done
echo "== eval: the default preset's greenhouse estimate in full (ATE, RPE)"
"$AGRIVO" eval "$OUT/greenhouse/groundtruth.tum" "$OUT/greenhouse.default.tum"
echo "== info"
"$AGRIVO" info "$OUT/field"
echo "demo: sequences in $OUT/greenhouse and $OUT/field (ASL layout, ground truth in groundtruth.tum);"
echo "      estimates $OUT/*.tum, per-frame results $OUT/*.csv"
