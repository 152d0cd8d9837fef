#!/usr/bin/env bash
# The main job (`make run`): the paper's model comparison for the seed's test motion.
set -euo pipefail
build_dir=${1:-build/host}
"$build_dir/bin/robotenis" models
