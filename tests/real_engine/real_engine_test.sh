#!/usr/bin/env bash
# Real slices through the released CuraEngine and maam-plugin, one case per ctest entry:
#   real_engine_test.sh CASE BUILD_DIR SOURCE_DIR
# Skips (prints "SKIP: ...") where ../shared/third_party is absent.
set -euo pipefail
case_name="$1"; build="$(cd "$2" && pwd)"; src="$(cd "$3" && pwd)"
tp="${MAAM_THIRD_PARTY:-$src/../shared/third_party}"
if [ ! -d "$tp" ]; then echo "SKIP: $tp absent: no real engine to slice with"; exit 0; fi
export MAAM_BUILD_DIR="$build"
engine="$("$src/installer/real-engine.sh" path)" || { echo "FAIL: the real engine is not built (installer/real-engine.sh build)" >&2; exit 1; }
work="$(mktemp -d "${TMPDIR:-/tmp}/maam_real_engine_${case_name}.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {'d': d}))" "$1" "$2"; }
stats() { python3 "$src/tests/real_engine/gcode_stats.py" "$1" > "$1.stats.json"; }
slice() {  # NAME MODEL MAAM [ARGS...]: one real slice; its exit status is the test's business
  local name="$1" model="$2" maam="$3"; shift 3
  "$src/installer/real-engine.sh" slice --stl "$model" --output "$name.gcode" --maam "$maam" \
    --summary "$name.json" "$@" 2> "$name.err" || { cat "$name.err" >&2; return 1; }
  stats "$name.gcode"
}
seconds() { json "$1.json" "d['engine_seconds']"; }

case "$case_name" in
  cube)
    # A 20 mm cube as Cura slices it by default (0.1 mm layers, brim, 20 % infill).
    mkdir -p bin asc
    python3 "$src/tests/real_engine/make_models.py" cube --size 20 --output bin/cube.stl 2>/dev/null
    python3 "$src/tests/real_engine/make_models.py" cube --size 20 --output asc/cube.stl --ascii 2>/dev/null
    slice absent bin/cube.stl absent || fail "the engine failed without a plugin"
    slice absent2 bin/cube.stl absent || fail "the engine failed without a plugin (second run)"
    # The engine writes nothing time-dependent: two slices of the same model are identical.
    cmp absent.gcode absent2.gcode || fail "two slices without a plugin differ: the engine's output is not reproducible"
    slice ascii asc/cube.stl absent || fail "the engine failed on the ASCII STL"
    cmp absent.gcode ascii.gcode || fail "the ASCII and the binary STL of the same cube slice differently"
    slice off bin/cube.stl off || fail "maam off: the engine or the plugin failed: $(tail -3 off.err)"
    [ "$(json off.json "d['plugin_alive_after_slice']")" = True ] || fail "maam off: the plugin did not survive the slice"
    cmp off.gcode absent.gcode || fail "maam off: not byte-identical to the slice with no plugin registered"
    slice on bin/cube.stl on || fail "maam on: the engine or the plugin failed: $(tail -3 on.err)"
    [ "$(json on.json "d['finished'] and d['engine_status'] == 0")" = True ] || fail "maam on: the engine did not finish normally"
    cmp -s on.gcode absent.gcode && fail "maam on: the output equals the engine's own G-code"
    want="$(json absent.gcode.stats.json "d['extruding_moves']")"
    got="$(json on.gcode.stats.json "d['extruding_moves']")"
    [ "$want" -gt 1000 ] || fail "the engine's cube has only $want extruding moves"
    [ "$got" = "$want" ] || fail "maam on: $got extruding moves, the engine wrote $want"
    python3 - absent.gcode.stats.json on.gcode.stats.json <<'PY' || fail "maam on: total E differs from the engine's"
import json, sys
a, b = (json.load(open(p))["total_e"] for p in sys.argv[1:])
sys.exit(0 if abs(a - b) <= 1e-5 * abs(a) else 1)
PY
    layers() { grep '^;LAYER:' "$1" | tr '\n' ' '; }
    count="$(sed -n 's/^;LAYER_COUNT://p' absent.gcode)"
    [ "$(layers absent.gcode)" = "$(seq 0 $((count - 1)) | sed 's/^/;LAYER:/' | tr '\n' ' ')" ] \
      || fail "the engine's own layers are not 0..$((count - 1)) in order"
    [ "$(layers on.gcode)" = "$(layers absent.gcode)" ] || fail "maam on: the layers do not come back once each and in order"
    first="$(json on.gcode.stats.json "d['first_maam_comment'] or ''")"
    [[ "$first" == *"profile reference_platform_bc"*"collision checking on"* ]] \
      || fail "maam on: the first '; maam' comment does not name the profile and collision checking: '$first'"
    echo "cube: $(json absent.gcode.stats.json "d['lines']") lines, $(json absent.json "d['gcode_chunks']") chunks," \
         "$want extruding moves (total E $(json absent.gcode.stats.json "d['total_e']"))"
    echo "maam on: $(json on.gcode.stats.json "d['lines']") lines, $got extruding moves" \
         "(total E $(json on.gcode.stats.json "d['total_e']")); first comment: $first"
    echo "engine seconds: absent $(seconds absent), off $(seconds off), on $(seconds on)"
    ;;
  *) fail "unknown case $case_name" ;;
esac
