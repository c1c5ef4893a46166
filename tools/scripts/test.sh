#!/usr/bin/env bash
# Installs, builds and runs the whole test suite (release), then the sanitizer builds given as
# arguments (asan: every test; tsan: the threaded tests, label "threads"), then the format and
# layering checks.
set -euo pipefail
cd "$(dirname "$0")/../.."
tools/scripts/install_deps.sh
for preset in release "$@"; do
  echo "== $preset"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset"
  ctest --preset "$preset"
done
tools/scripts/check_format.sh
tools/scripts/check_layering.sh
