#!/usr/bin/env bash
# Builds the libFuzzer targets with clang, address and undefined-behaviour sanitizers (into
# build-fuzz, nothing else), and runs each for a while, two at a time (not part of the default test
# run). Per target: libFuzzer's output in build-fuzz/logs/<target>.log, the corpus (seeded from the
# project's own files) in build-fuzz/corpus/<target>, crashing inputs in build-fuzz/findings/<target>/.
# Ends with a Markdown table of the runs (also in build-fuzz/logs/summary.md).
#   installer/fuzz.sh [seconds per target, default 300] [target...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
seconds="${1:-300}"
[ $# -gt 0 ] && shift
all_targets=(gcode_executor_fuzz machine_profile_fuzz waypoint_reader_fuzz toolpath_gcode_converter_fuzz obj_mesh_fuzz
             plugin_wire_fuzz)
targets=("${all_targets[@]}")
[ $# -gt 0 ] && targets=("$@")
"$here/installer/setup.sh" deps
missing=()
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
b=build-fuzz
cmake -S . -B "$b" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DMAAM_FUZZ=ON -DMAAM_SANITIZE=ON -DMAAM_BUILD_TESTS=OFF -DMAAM_BUILD_BENCH=OFF -DMAAM_WERROR=OFF
# `sample`: the bundled dome, written by maam-fixtures.
nice -n 10 cmake --build "$b" --parallel "$(nproc)" --target "${all_targets[@]}" maam-plan maam-to-dialect sample

# Seeds, from the project's own files: the shipped profiles and meshes, the first layers of the
# bundled sample, its machine G-code (maam-plan) and its tool-vector G-code (maam-to-dialect).
seeds="$b/corpus"
work="$b/seed_work"
rm -rf "$work"
mkdir -p "$work/dome/waypoint" "$work/dome/layer" "$b/logs"
for t in "${all_targets[@]}"; do mkdir -p "$seeds/$t" "$b/findings/$t"; done
for n in 0 1 2; do
  cp "$b/samples/dome/waypoint/$n.txt" "$work/dome/waypoint/"
  if [ -f "$b/samples/dome/layer/$n.obj" ]; then cp "$b/samples/dome/layer/$n.obj" "$work/dome/layer/"; fi
done
cp machine_profiles/*.json "$seeds/machine_profile_fuzz/"
head -c 3000 "$b/samples/dome/waypoint/3.txt" > "$seeds/waypoint_reader_fuzz/dome_3.txt"
"$b/maam-plan" --input "$work/dome/waypoint" --output "$work/dome.gcode" --no-collision --no-compare
head -c 3500 "$work/dome.gcode" > "$seeds/gcode_executor_fuzz/dome_head.gcode"
"$b/maam-to-dialect" --input "$work/dome/waypoint" --output "$work/dome_dialect.gcode"
# Whole lines only, about 4 KB: the start and the change to the next layer.
head -c 4000 "$work/dome_dialect.gcode" | sed '$d' > "$work/dialect_head.gcode"
layer1=$(grep -n '^;LAYER:1' "$work/dome_dialect.gcode" | head -1 | cut -d: -f1)
sed -n "$((layer1 - 40)),$((layer1 + 40))p" "$work/dome_dialect.gcode" > "$work/dialect_layer_change.gcode"
# The converter's first 4 bytes: the chunk count (2 + byte % 3) and the cuts (byte / 256 of the text).
for f in dialect_head dialect_layer_change dome; do
  { printf '\001\100\200\300'; head -c 4000 "$work/$f.gcode"; } > "$seeds/toolpath_gcode_converter_fuzz/$f.gcode"
done
for f in machine_profiles/meshes/*.obj; do
  if [ "$(stat -c %s "$f")" -le 8192 ]; then cp "$f" "$seeds/obj_mesh_fuzz/"; fi
done
head -c 8000 machine_profiles/meshes/reference_head.obj | sed '$d' > "$seeds/obj_mesh_fuzz/reference_head_part.obj"
if [ -f "$work/dome/layer/0.obj" ]; then
  head -c 8000 "$work/dome/layer/0.obj" | sed '$d' > "$seeds/obj_mesh_fuzz/dome_layer_0_part.obj"
fi
# The wire fuzzer writes its own seeds: a broadcast per shipped profile, then the text in chunks.
MAAM_FUZZ_WRITE_SEEDS="$seeds/plugin_wire_fuzz" "$b/plugin_wire_fuzz" "$work/dialect_head.gcode" \
  "$work/dialect_layer_change.gcode"

# UBSan stops at its first report, so that libFuzzer records it as a finding.
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
run() {
  local t=$1 start rc=0
  start=$(date +%s)
  touch "$b/logs/$t.start"
  nice -n 10 "$b/$t" -max_total_time="$seconds" -max_len=8192 -timeout=60 -print_final_stats=1 \
    -artifact_prefix="$b/findings/$t/" "$seeds/$t" > "$b/logs/$t.log" 2>&1 || rc=$?
  echo "$rc $(( $(date +%s) - start ))" > "$b/logs/$t.rc"
}
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge 2 ]; then
    wait -n
    running=$((running - 1))
  fi
  echo "fuzz: $t for $seconds s (log $b/logs/$t.log)"
  run "$t" &
  running=$((running + 1))
done
wait

stat_of() { grep -m1 "^stat::$1:" "$2" | awk '{print $2}' || true; }
{
  echo "| target | seconds | executions | exec/s | coverage (cov/ft) | corpus entries | findings |"
  echo "|---|---|---|---|---|---|---|"
  for t in "${targets[@]}"; do
    log="$b/logs/$t.log"
    read -r rc wall < "$b/logs/$t.rc"
    status=$(grep -E '^#[0-9]+' "$log" | grep 'cov:' | tail -1 || true)
    runs=$(stat_of number_of_executed_units "$log")
    [ -n "$runs" ] || runs=$(sed -E 's/^#([0-9]+).*/\1/' <<<"$status")
    speed=$(stat_of average_exec_per_sec "$log")
    [ -n "$speed" ] || speed=$(sed -nE 's/.*exec\/s: ([0-9]+).*/\1/p' <<<"$status")
    cov=$(sed -nE 's/.*cov: ([0-9]+).*/\1/p' <<<"$status")
    ft=$(sed -nE 's/.*ft: ([0-9]+).*/\1/p' <<<"$status")
    corp=$(sed -nE 's/.*corp: ([0-9]+).*/\1/p' <<<"$status")
    found=$(find "$b/findings/$t" -type f -newer "$b/logs/$t.start" | wc -l)
    if [ "$rc" -ne 0 ] && [ "$found" -eq 0 ]; then found="exit $rc"; fi
    echo "| $t | $wall | ${runs:-?} | ${speed:-?} | ${cov:-?}/${ft:-?} | ${corp:-?} | $found |"
  done
} | tee "$b/logs/summary.md"
