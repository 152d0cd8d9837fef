#!/usr/bin/env bash
# The layers of the project, each including only from the layers below it:
#
#   firmware  <-  drivers  <-  host_sim, platform, config  <-  tools
#
# (host_sim, platform and config are peers: none includes another). This check
# fails the test suite on any #include that runs upward or sideways, and on a
# JSON, TOML or command-line library included below tools/ (config/ reads TOML).
# Quoted includes are resolved the way the build resolves them: a path from the
# source root ("drivers/can/can_bus.hpp"), a firmware path ("core/status.hpp"),
# a path from the MCU build's root platform/mcu ("common/board.hpp"), or a
# file beside the including one.
set -u
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root" || exit 1

rank() {  # rank LAYER: its height
  case $1 in
    firmware) echo 0 ;;
    drivers) echo 1 ;;
    host_sim | platform | config) echo 2 ;;
    tools) echo 3 ;;
    *) echo -1 ;;
  esac
}

layer_of_include() {  # layer_of_include INCLUDING_FILE INCLUDED_PATH
  local dir first
  dir=$(dirname "$1")
  first=${2%%/*}
  if [ -f "$dir/$2" ]; then
    echo "${1%%/*}"
  elif [ "$(rank "$first")" -ge 0 ] && [ -e "$first/${2#*/}" ]; then
    echo "$first"
  elif [ -f "firmware/$2" ]; then
    echo firmware
  elif [ -f "platform/mcu/$2" ]; then
    echo platform  # the MCU build's include root
  else
    echo unknown
  fi
}

failures=0
checked=0
while IFS= read -r file; do
  layer=${file%%/*}
  own=$(rank "$layer")
  checked=$((checked + 1))
  while IFS= read -r hit; do
    line=${hit%%:*}
    text=${hit#*:}
    if [[ "$text" =~ \#include[[:space:]]*\"([^\"]+)\" ]]; then
      inc=${BASH_REMATCH[1]}
      to=$(layer_of_include "$file" "$inc")
      if [ "$to" = unknown ]; then
        echo "$file:$line: includes \"$inc\", which is in no layer"
        failures=$((failures + 1))
      elif [ "$to" != "$layer" ] && [ "$(rank "$to")" -ge "$own" ]; then
        echo "$file:$line: $layer includes \"$inc\" from $to (a layer at or above its own)"
        failures=$((failures + 1))
      fi
    elif [[ "$text" =~ \#include[[:space:]]*\<(nlohmann/|CLI/|toml\+\+/) ]]; then
      lib=${BASH_REMATCH[1]}
      if [ "$layer" != tools ] && { [ "$layer" != config ] || [ "$lib" != "toml++/" ]; }; then
        echo "$file:$line: $layer includes <${lib}...>, a library of the programs (tools/) only"
        failures=$((failures + 1))
      fi
    fi
  done < <(grep -n '^[[:space:]]*#[[:space:]]*include' "$file")
done < <(find firmware drivers host_sim platform config tools \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' -o -name '*.in' \) | sort)

if [ "$failures" -gt 0 ]; then
  echo "layers: $failures include(s) against the layering firmware <- drivers <- host_sim|platform|config <- tools"
  echo "1 failed, 0 passed"
  exit 1
fi
echo "layers: $checked files checked, no include runs upward"
