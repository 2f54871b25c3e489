#!/usr/bin/env bash
# The odometers' acceptance evaluation (issues 4 and 5), by the command line a user would run:
# simulate each named scenario, run the odometer with the default and the seed preset, and
# compare with the simulator's ground truth (agrivo eval). Prints one table row per scenario
# and preset; the figures are what the closing notes and docs/odometry.md report.
#
#   scripts/eval-odometry.sh mono      # seed 000 scenarios (mono-ground pipeline)
#   scripts/eval-odometry.sh stereo    # seed 001 scenarios (stereo-down pipeline)
#   scripts/eval-odometry.sh all
#   EVAL_DIR=/tmp/ev scripts/eval-odometry.sh mono   # where sequences go (default build/eval)
#
# Sequences are rendered once and kept in EVAL_DIR (delete it to re-render). The stereo
# scenarios render height fields (~0.2 s per image): all of them take ~10 min on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
AGRIVO=${AGRIVO:-build/bin/agrivo}
DIR=${EVAL_DIR:-build/eval}
WHAT=${1:-all}
mkdir -p "$DIR"

MONO=(mono-straight-tape-3.05m mono-straight-concrete-1.52m mono-straight-sand-1.52m
      mono-straight-gravel-1.52m mono-aisle-3m mono-spin-180 mono-square-1.5m)
STEREO=(lathe-soil-flat lathe-sugar-beet-flat lathe-sugar-beet-uneven lathe-sugar-beet-grass-flat
        lathe-sugar-beet-grass-uneven lathe-weeds-uneven lathe-sugar-beet-weeds-flat
        lathe-sugar-beet-weeds-uneven stereo-dynamic-5hz stereo-field-5m)
case "$WHAT" in
  mono) SCENARIOS=("${MONO[@]}") ;;
  stereo) SCENARIOS=("${STEREO[@]}") ;;
  all) SCENARIOS=("${MONO[@]}" "${STEREO[@]}") ;;
  *) echo "usage: $0 mono|stereo|all" >&2; exit 2 ;;
esac

# end: the end-point error in the plane (what the odometers estimate: x, y, heading), as a
# percentage of the path and in mm; end3d: with the height (the stereo odometer's 3D pose).
printf '%-32s %-8s %6s %6s %10s %10s %11s %9s %11s\n' scenario preset frames losses "end[%]" \
  "end[mm]" "end3d[mm]" "head[deg]" "odo[fps]"
for s in "${SCENARIOS[@]}"; do
  seq="$DIR/$s"
  if [ ! -f "$seq/groundtruth.tum" ]; then
    "$AGRIVO" simulate "$s" -o "$seq" > "$DIR/$s.simulate.log" 2>&1
  fi
  for preset in default seed; do
    est="$DIR/$s.$preset.tum"
    log="$DIR/$s.$preset.log"
    "$AGRIVO" odometry "$seq" --preset "$preset" -o "$est" --log "$DIR/$s.$preset.csv" -q \
      --no-eval 2> "$log"
    frames=$(sed -n 's/^frames \([0-9]*\).*/\1/p' "$log")
    losses=$(sed -n 's/.*tracking losses \([0-9]*\).*/\1/p' "$log")
    fps=$(sed -n 's/^odometer \([0-9.]*\) frames.*/\1/p' "$log")
    "$AGRIVO" eval "$seq/groundtruth.tum" "$est" --json > "$DIR/$s.$preset.eval.json"
    python3 - "$DIR/$s.$preset.eval.json" "$s" "$preset" "$frames" "$losses" "$fps" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
e = j["endpoint"]
print(f"{sys.argv[2]:<32} {sys.argv[3]:<8} {sys.argv[4]:>6} {sys.argv[5]:>6} "
      f"{e['planar_error_percent']:>10.3f} {1000 * e['planar_error_m']:>10.2f} "
      f"{1000 * e['position_error_m']:>11.2f} "
      f"{e['heading_error_deg']:>9.3f} {float(sys.argv[6]):>11.0f}")
EOF
  done
done
echo "sequences, estimates (.tum), per-frame results (.csv) and evaluations (.json) in $DIR"
