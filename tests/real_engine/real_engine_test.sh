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
trap '[ -n "${MAAM_KEEP_WORK:-}" ] || rm -rf "$work"' EXIT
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

layers() { grep '^;LAYER:' "$1" | tr '\n' ' '; }
body() {  # the file without the settings block the frontend appends (it must have one)
  grep -q '^;SETTING_3 ' "$1" || fail "$1 has no ;SETTING_3 block"
  sed '/^;SETTING_3 /,$d' "$1"
}
within() {  # A B REL: |A - B| <= REL * |A|
  python3 -c "import sys; a, b, r = map(float, sys.argv[1:]); sys.exit(0 if abs(a - b) <= r * abs(a) else 1)" "$@"
}

# The three slices of a model and the checks every model gets: NAME MODEL.stl MIN_LINES
check_model() {
  local name="$1" model="$2" min_lines="$3" lines chunks count want got first
  slice absent "$model" absent || fail "the engine failed without a plugin"
  slice off "$model" off || fail "maam off: the engine or the plugin failed: $(tail -3 off.err)"
  [ "$(json off.json "d['plugin_alive_after_slice']")" = True ] || fail "maam off: the plugin did not survive the slice"
  cmp off.gcode absent.gcode || fail "maam off: not byte-identical to the slice with no plugin registered"
  slice on "$model" on || fail "maam on: the engine or the plugin failed: $(tail -3 on.err)"
  [ "$(json on.json "d['finished'] and d['engine_status'] == 0")" = True ] \
    || fail "maam on: the engine did not finish normally"
  # The frontend slices again when a chunk did not reach it. That is only the transport's
  # (python3-arcus) when the attempt's chunks were the final ones with whole chunks left out.
  [ "$(json on.json "all(r['only_whole_chunks_lost'] for r in d['retries'])")" = True ] \
    || fail "maam on: an attempt came back with other chunks than the final one: $(json on.json "d['retries']")"
  [ "$(json on.json "len(d['retries'])")" = 0 ] \
    || echo "maam on: sliced again after whole chunks were lost on the way to the frontend: $(json on.json "d['retries']")"
  cmp -s on.gcode absent.gcode && fail "maam on: the output equals the engine's own G-code"
  lines="$(json absent.gcode.stats.json "d['lines']")"
  chunks="$(json absent.json "d['gcode_chunks']")"
  count="$(sed -n 's/^;LAYER_COUNT://p' absent.gcode)"
  [ "$lines" -gt "$min_lines" ] || fail "the engine's $name has only $lines lines (the case needs more than $min_lines)"
  # The engine flushes its G-code at least once a layer.
  [ "$chunks" -ge "$count" ] || fail "$chunks G-code chunks for $count layers"
  [ "$(json on.json "d['gcode_chunks']")" = "$chunks" ] \
    || fail "maam on: $(json on.json "d['gcode_chunks']") chunks, without a plugin $chunks"
  want="$(json absent.gcode.stats.json "d['extruding_moves']")"
  got="$(json on.gcode.stats.json "d['extruding_moves']")"
  [ "$want" -gt 1000 ] || fail "the engine's $name has only $want extruding moves"
  [ "$got" = "$want" ] || fail "maam on: $got extruding moves, the engine wrote $want"
  within "$(json absent.gcode.stats.json "d['total_e']")" "$(json on.gcode.stats.json "d['total_e']")" 1e-5 \
    || fail "maam on: total E $(json on.gcode.stats.json "d['total_e']"), the engine's $(json absent.gcode.stats.json "d['total_e']")"
  [ "$(layers absent.gcode)" = "$(seq 0 $((count - 1)) | sed 's/^/;LAYER:/' | tr '\n' ' ')" ] \
    || fail "the engine's own layers are not 0..$((count - 1)) in order"
  [ "$(layers on.gcode)" = "$(layers absent.gcode)" ] || fail "maam on: the layers do not come back once each and in order"
  first="$(json on.gcode.stats.json "d['first_maam_comment'] or ''")"
  [[ "$first" == *"profile reference_platform_bc"*"collision checking on"* ]] \
    || fail "maam on: the first '; maam' comment does not name the profile and collision checking: '$first'"
  # Re-read by the project's executor under the profile. No command re-reads a given file, but
  # maam-plan re-reads what it writes (its report's "executed"): planned from the engine's own
  # G-code it must write exactly what came back through the engine, so its counts are that text's.
  # The frontend's settings block (;SETTING_3, the user's values) is no G-code: left out of both.
  # The engine's settings the plugin read (its bed, filament, line width, layer height) go to
  # maam-plan and maam-host too. The plugin alone notes in the engine's header, which the engine
  # sends after its last layer, the time planned so far: that line is left out of the comparison.
  body absent.gcode > engine_body.gcode
  body on.gcode > on_body.gcode
  python3 -c "import json,sys; json.dump(json.load(open(sys.argv[1]))['host_settings'], open(sys.argv[2], 'w'))" \
    on.json host_settings.json
  grep -q '"machine_width"' host_settings.json || fail "the frontend's summary does not list the engine's bed settings"
  "$build/maam-plan" --input engine_body.gcode --machine "$src/machine_profiles/reference_platform_bc.json" \
    --host-settings host_settings.json --output plan.gcode --report plan.json 2> plan.err \
    || fail "maam-plan on the engine's G-code: $(tail -2 plan.err)"
  header_note="$(grep '^; maam [^:]*): planned print time' on_body.gcode)" || fail "maam on: no planned time in the header"
  [[ "$header_note" == *" s for the $count layers (the end code follows"* ]] \
    || fail "maam on: the header's planned time is not of all $count layers: $header_note"
  [ "$(grep -A1 '^;TIME:' on_body.gcode | tail -1)" = "$header_note" ] || fail "maam on: the planned time is not after ;TIME:"
  grep -v '^; maam [^:]*): planned print time' on_body.gcode | cmp plan.gcode - \
    || fail "maam on through the engine differs from maam-plan on the engine's own G-code"
  total="$(json plan.json "round(d['planned_print_time_s'])")"
  estimate="$(json plan.json "round(d['host_estimate_s'])")"
  [ "$(grep -A1 '^;End of Gcode' on_body.gcode | tail -1)" = "; maam: planned print time $total s (the host's estimate for its own motion: $estimate s)" ] \
    || fail "maam on: no planned print time of $total s after ';End of Gcode'"
  # Cura's bed coordinates: the bed's centre over the part origin, its surface the platform top.
  python3 - absent.gcode.stats.json plan.json host_settings.json <<'PY' || fail "the engine's coordinates were not placed on the machine"
import json, sys
engine = json.load(open(sys.argv[1]))["extruded_extent"]
plan = json.load(open(sys.argv[2]))
host = json.load(open(sys.argv[3]))
offset = plan["input"]["host"]["part_offset_mm"]
want = [-float(host["machine_width"]) / 2, -float(host["machine_depth"]) / 2]
assert all(abs(o - w) < 1e-9 for o, w in zip(offset, want)), f"offset {offset}, bed centre {want}"
ours = plan["executed"]["extruded_extent_mm"]
for k in ("min", "max"):
    for i in range(3):
        assert abs(ours[k][i] - (engine[k][i] + offset[i])) < 2e-3, f"{k}[{i}]: {ours[k][i]} vs {engine[k][i]} + {offset[i]}"
lowest = plan["executed"]["lowest_above_platform_mm"]
assert abs(lowest - engine["min"][2]) < 2e-3, f"first layer {lowest} mm above the platform, the engine's {engine['min'][2]}"
print(f"placed: the engine's extent {engine} lands at {ours} in the part frame; first layer {lowest:.3f} mm above the platform")
PY
  [ "$(json plan.json "'error' not in d['executed'] and d['executed']['extruding_segments']")" = "$want" ] \
    || fail "the executor re-read $(json plan.json "d['executed']") extruding segments, the engine wrote $want"
  [ "$(json plan.json "d['executed']['below_band'] + d['executed']['above_band']")" = 0 ] \
    || fail "re-read under the profile: segments outside the band: $(json plan.json "d['executed']")"
  # maam-host fed the engine's own G-code (the text the engine sends the plugin) with the setting
  # the frontend changed and the engine's settings the plugin reads: the same bytes as through the
  # real engine, though it cuts the text into other calls than the engine's flushes.
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); d['maam_enable'] = True; json.dump(d, open(sys.argv[2], 'w'))" \
    host_settings.json host_on.json
  "$build/maam-host" --plugin "$build/maam-plugin" --plugin-arg=--profiles --plugin-arg="$src/machine_profiles" \
    --input engine_body.gcode --settings host_on.json --style per-layer --output host.gcode \
    --summary host.json 2> host.err || fail "maam-host: $(tail -2 host.err)"
  cmp host.gcode on_body.gcode || fail "maam-host's answer differs from the real engine's maam-on output"
  echo "$name: $lines lines, $chunks G-code chunks, $count layers, $want extruding moves" \
       "(total E $(json absent.gcode.stats.json "d['total_e']"))"
  echo "maam on: $(json on.gcode.stats.json "d['lines']") lines, $got extruding moves" \
       "(total E $(json on.gcode.stats.json "d['total_e']")); first comment: $first"
  echo "re-read under the profile: $(json plan.json "d['executed']['extruding_segments']") extruding segments, 0 outside the band," \
       "print time $(json plan.json "round(d['executed']['print_time_s'])") s"
  echo "maam-host: the same bytes in $(json host.json "d['slices']['first']['calls']") calls" \
       "(the engine: $chunks chunks and the prefix)"
  echo "engine seconds: absent $(seconds absent), off $(seconds off), on $(seconds on)"
  echo "planned print time $total s, the engine's estimate $estimate s; header: ${header_note#*): }"
}

case "$case_name" in
  cube)
    # A 20 mm cube as Cura slices it by default (0.1 mm layers, brim, 20 % infill).
    mkdir -p bin asc
    python3 "$src/tests/real_engine/make_models.py" cube --size 20 --output bin/cube.stl 2>/dev/null
    python3 "$src/tests/real_engine/make_models.py" cube --size 20 --output asc/cube.stl --ascii 2>/dev/null
    slice first bin/cube.stl absent || fail "the engine failed without a plugin"
    slice second bin/cube.stl absent || fail "the engine failed without a plugin (second run)"
    # The engine writes nothing time-dependent: two slices of the same model are identical.
    cmp first.gcode second.gcode || fail "two slices without a plugin differ: the engine's output is not reproducible"
    slice ascii asc/cube.stl absent || fail "the engine failed on the ASCII STL"
    cmp first.gcode ascii.gcode || fail "the ASCII and the binary STL of the same cube slice differently"
    check_model cube bin/cube.stl 1000
    # Relative extrusion, M83 given in the start code before the first move (so before maam's
    # preamble and its G90, which makes E absolute again on Marlin) and two equal extruding moves
    # before the engine states M83 itself (read as absolute, the second would not extrude): every
    # extruding move and the total E still the engine's. The two moves lay a purge line at the
    # first layer's height, as start codes do: one hanging 15 mm up beside the part would be
    # material the carriage must keep clear of.
    start=$'M83 ;relative extrusion from the start\nG28 ;Home\nG1 Z0.3 F6000\nG1 X10 Y10 E2 F600\nG1 X20 Y10 E2'
    rel=(--setting relative_extrusion=True --setting "machine_start_gcode=$start")
    slice rel_absent bin/cube.stl absent "${rel[@]}" || fail "relative extrusion: the engine failed without a plugin"
    slice rel_on bin/cube.stl on "${rel[@]}" || fail "relative extrusion, maam on: $(tail -3 rel_on.err)"
    grep -q '^M83 ;relative extrusion from the start' rel_on.gcode || fail "relative extrusion: the start code is not in the output"
    want="$(json rel_absent.gcode.stats.json "d['extruding_moves']")"
    got="$(json rel_on.gcode.stats.json "d['extruding_moves']")"
    [ "$got" = "$want" ] || fail "relative extrusion, maam on: $got extruding moves, the engine wrote $want"
    within "$(json rel_absent.gcode.stats.json "d['total_e']")" "$(json rel_on.gcode.stats.json "d['total_e']")" 1e-5 \
      || fail "relative extrusion, maam on: total E $(json rel_on.gcode.stats.json "d['total_e']"), the engine's $(json rel_absent.gcode.stats.json "d['total_e']")"
    echo "relative extrusion: $got extruding moves, total E $(json rel_on.gcode.stats.json "d['total_e']") as the engine's"
    # A plugin whose planning budget is spent at once (as a plan that would outlast the engine's
    # 5-minute deadline): every chunk comes back unchanged with the reason, the engine finishes.
    slice budget bin/cube.stl on --plugin-arg=--call-budget --plugin-arg=0 || fail "budget 0: $(tail -3 budget.err)"
    [ "$(json budget.json "d['finished'] and d['engine_status'] == 0")" = True ] || fail "budget 0: the engine did not finish"
    unchanged="$(grep -c "^; maam: this chunk is returned unchanged (part frame): planning it would outlast the engine's 5-minute call deadline" budget.gcode || true)"
    [ "$unchanged" -ge "$(sed -n 's/^;LAYER_COUNT://p' first.gcode)" ] || fail "budget 0: only $unchanged chunks say why they are unchanged"
    body first.gcode > first_body.gcode
    body budget.gcode | grep -v '^; maam: ' | cmp - first_body.gcode || fail "budget 0: the chunks are not the engine's own"
    echo "budget 0: the engine finished; $unchanged chunks came back unchanged, each saying why"
    # The report folder setting: the slice's plan page, named in the G-code's last maam line; a
    # folder that cannot be made is a warning comment and the slice goes on.
    slice page bin/cube.stl on --setting "maam_report_folder=$work/reports" || fail "report folder: $(tail -3 page.err)"
    note="$(grep '^; maam: plan report written to ' page.gcode)" || fail "report folder: no line says where the page went"
    html="${note#; maam: plan report written to }"
    [[ "$html" == "$work/reports/"*-maam.html ]] || fail "report folder: the page went to $html"
    [ "$(ls "$work/reports")" = "$(basename "$html")" ] || fail "report folder: $(ls "$work/reports") instead of one page"
    head -c 15 "$html" | grep -q '<!DOCTYPE html>' || fail "report folder: $html is no HTML page"
    grep -q 'id="fig-tip-speed"' "$html" && grep -q 'maam-plugin' "$html" || fail "report folder: the page lacks its figures"
    body page.gcode | grep -v '^; maam: plan report written to ' | cmp - on_body.gcode \
      || fail "report folder: the G-code differs from the slice without a page by more than the page's line"
    : > blocked
    slice nopage bin/cube.stl on --setting "maam_report_folder=$work/blocked/reports" || fail "unwritable report folder: $(tail -3 nopage.err)"
    [ "$(json nopage.json "d['finished'] and d['engine_status'] == 0")" = True ] || fail "unwritable report folder: the engine did not finish"
    grep -q "^; maam: warning: the plan report could not be written to $work/blocked/reports/" nopage.gcode \
      || fail "unwritable report folder: no warning comment"
    echo "report folder: $(basename "$html") ($(wc -c < "$html") bytes); an unwritable folder gave a warning comment"
    ;;
  cylinder)
    # 30 mm across and high, 300 layers: more than 50,000 lines in some 300 chunks.
    python3 "$src/tests/real_engine/make_models.py" cylinder --size 30 --output cylinder.stl 2>/dev/null
    check_model cylinder cylinder.stl 50000
    ;;
  overhangs)
    # Two pillars (two islands a layer), a flat bridge and a cap leaning out 58 degrees.
    python3 "$src/tests/real_engine/make_models.py" overhangs --size 30 --output overhangs.stl 2>/dev/null
    check_model overhangs overhangs.stl 1000
    # Between the islands the engine retracts: its G-code has many primes (unretracts).
    [ "$(json absent.gcode.stats.json "d['primes']")" -gt 50 ] || fail "the islands gave the engine's G-code few retractions"
    ;;
  *) fail "unknown case $case_name" ;;
esac
