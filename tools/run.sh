#!/usr/bin/env bash
# The main job (`make run`): the controller, exactly as it runs on the board,
# flies the paper's motion (21 waypoints, through its via-points without
# stopping: tools/data/motion-paper.csv --pass-through) against the simulated
# robot; then the paper's controller comparison and model comparison.
#   make run                     the paper's motion
#   make run MOTION=tabletennis  the 20-segment rest-to-rest table-tennis motion instead
set -euo pipefail
build_dir=${1:-build/host}
out="$build_dir/run"
mkdir -p "$out"
bin="$build_dir/bin/robotenis"

case "${MOTION:-paper}" in
  paper)
    echo "== The paper's motion through its via-points (robotenis sim --motion tools/data/motion-paper.csv --pass-through) =="
    "$bin" sim --motion "$(dirname "$0")/data/motion-paper.csv" --pass-through --log "$out/log.csv" \
      --json "$out/summary.json" --plots "$out"
    ;;
  tabletennis)
    echo "== Table-tennis motion, rest to rest, default controller (robotenis sim) =="
    "$bin" sim --log "$out/log.csv" --json "$out/summary.json" --plots "$out"
    ;;
  *)
    echo "run: MOTION=${MOTION} is not one of paper, tabletennis" >&2
    exit 2
    ;;
esac
echo
echo "== Controller comparison (robotenis sim --compare) =="
"$bin" sim --compare --json "$out/compare.json" --plots "$out"
echo
echo "== Model comparison on the seed's test motion (robotenis models) =="
"$bin" models
echo
echo "Report:      $out/summary.json, $out/compare.json"
echo "Log:         $out/log.csv (every 1 ms tick)"
echo "Plots:       $out/position.png position_error.png speed.png torques.png comparison.png"
