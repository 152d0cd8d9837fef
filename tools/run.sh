#!/usr/bin/env bash
# The main job (`make run`): the controller, exactly as it runs on the board,
# flies the 20-segment table-tennis motion against the simulated robot; then
# the paper's controller comparison and model comparison.
set -euo pipefail
build_dir=${1:-build/host}
out="$build_dir/run"
mkdir -p "$out"
bin="$build_dir/bin/robotenis"

echo "== Table-tennis motion, default controller (robotenis sim) =="
"$bin" sim --log "$out/log.csv" --json "$out/summary.json" --plots "$out"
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
