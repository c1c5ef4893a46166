#!/usr/bin/env bash
# The house plan's one-way doors (ARCHITECTURE.md): config includes nothing of ours; planner
# only config; rt nothing robot-specific; firmware planner, rt and config; nothing includes
# tools/ except tests; the tools' settings (config/tools/) only tools and tests; inside
# firmware/, the pure rooms (link, supervisor, motion, control, phase, setup) never include the
# composition (app). Fails on any include that goes the wrong way.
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
# Inside the firmware: the pure rooms never reach the composition (app) nor each other upwards.
check firmware/link config rt firmware/link
check firmware/supervisor config firmware/link firmware/supervisor
check firmware/motion config planner firmware/motion
check firmware/control config planner firmware/control
check firmware/phase config planner firmware/control firmware/motion firmware/phase
check firmware/setup config rt firmware/setup
# The product's settings and code never include the tools' settings.
while IFS= read -r hit; do
  echo "layering: $hit"
  fail=1
done < <(git grep -n -E '#include "config/tools/' -- 'config/*.hpp' planner rt firmware \
           ':!config/tools/' || true)
[ "$fail" -eq 0 ] && echo "layering: one-way includes hold"
exit "$fail"
