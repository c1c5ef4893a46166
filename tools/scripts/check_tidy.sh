#!/usr/bin/env bash
# clang-tidy over the project's own sources (not tests), with the release preset's compile
# database. Slow (minutes); a developer check, not part of the CI test command.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ -f build/release/compile_commands.json ] || cmake --preset release >/dev/null
mapfile -t files < <(git ls-files 'planner/*.cpp' 'rt/*.cpp' 'firmware/*.cpp' 'tools/*.cpp')
clang-tidy -p build/release --quiet "${files[@]}"
echo "tidy: ${#files[@]} files clean"
