#!/usr/bin/env bash
# Builds the libFuzzer targets with clang, address and undefined-behaviour sanitizers, and runs each
# for a while (not part of the default test run).
#   installer/fuzz.sh [seconds per target, default 60]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
seconds="${1:-60}"
"$here/installer/setup.sh" build
missing=()
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DMAAM_FUZZ=ON -DMAAM_SANITIZE=ON -DMAAM_BUILD_TESTS=OFF -DMAAM_BUILD_BENCH=OFF -DMAAM_WERROR=OFF
cmake --build build-fuzz --target gcode_executor_fuzz machine_profile_fuzz waypoint_reader_fuzz
# Seeds: the shipped profiles, a piece of the bundled sample and of its G-code.
seeds=build-fuzz/corpus
mkdir -p "$seeds"/{gcode_executor_fuzz,machine_profile_fuzz,waypoint_reader_fuzz}
cp machine_profiles/*.json "$seeds/machine_profile_fuzz/"
head -c 3000 build/samples/dome/waypoint/3.txt > "$seeds/waypoint_reader_fuzz/dome_3.txt"
build/maam-plan --input build/samples/dome/waypoint --output build-fuzz/dome.gcode --no-collision --no-compare
head -c 3500 build-fuzz/dome.gcode > "$seeds/gcode_executor_fuzz/dome_head.gcode"
for target in gcode_executor_fuzz machine_profile_fuzz waypoint_reader_fuzz; do
  echo "fuzz: $target for $seconds s"
  "build-fuzz/$target" -max_total_time="$seconds" -max_len=8192 "$seeds/$target"
done
