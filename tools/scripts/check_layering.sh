#!/usr/bin/env bash
# The house plan's one-way doors (ARCHITECTURE.md): config includes nothing of ours; planner
# only config; rt nothing robot-specific; firmware planner, rt and config; nothing includes
# tools/ except tests. Fails on any include that goes the wrong way.
set -euo pipefail
cd "$(dirname "$0")/../.."
fail=0
check() {  # check <folder> <allowed include roots...>
  local dir=$1
  shift
  local allowed
  allowed=$(printf '%s|' "$@")
  allowed=${allowed%|}
  while IFS= read -r hit; do
    echo "layering: $hit"
    fail=1
  done < <(git grep -n -E '#include "' -- "$dir" |
           grep -v -E "#include \"(${allowed})/" || true)
}
check config config
check planner config planner
check rt rt
check firmware config planner rt firmware
[ "$fail" -eq 0 ] && echo "layering: one-way includes hold"
exit "$fail"
