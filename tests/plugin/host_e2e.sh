#!/usr/bin/env bash
# End-to-end cases through maam-host and maam-plugin, one per ctest entry:
#   host_e2e.sh CASE BUILD_DIR SOURCE_DIR [SHARED_DIR]
set -euo pipefail
case_name="$1"; build="$(cd "$2" && pwd)"; src="$(cd "$3" && pwd)"; shared="${4:-}"
work="$(mktemp -d "${TMPDIR:-/tmp}/maam_host_e2e_${case_name}.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cd "$work"
host=("$build/maam-host" --plugin "$build/maam-plugin" --plugin-arg=--profiles --plugin-arg="$src/machine_profiles")
fail() { echo "FAIL: $*" >&2; exit 1; }
size() { stat -c %s "$1"; }
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {'d': d}))" "$1" "$2"; }

"$build/maam-to-dialect" --input "$build/samples/dome/waypoint" --output dome.gcode 2>/dev/null
# on.json: collision checking by default; on_nc.json: without, for the cases about other things.
echo '{"maam_enable": true, "maam_machine": "reference_platform_bc"}' > on.json
echo '{"maam_enable": true, "maam_machine": "reference_platform_bc", "maam_collision": false}' > on_nc.json
echo '{"maam_enable": false, "maam_machine": "reference_platform_bc"}' > off.json

make_profile() {  # NAME DIALECT DECIMALS OUT: a copy of the reference machine in another dialect
  python3 - "$src/machine_profiles/reference_platform_bc.json" "$@" <<'PY'
import json, sys
src, name, dialect, decimals, out = sys.argv[1:]
p = json.load(open(src))
p["name"] = name
p["gcode"]["dialect"] = dialect
p["gcode"]["precision"] = {"linear": int(decimals), "rotary": int(decimals), "extrusion": 5}
for k in ("platform", "head"):
    p[k]["mesh"] = src.rsplit("/", 1)[0] + "/" + p[k]["mesh"]
json.dump(p, open(out, "w"), indent=1)
PY
}
plan() { "$build/maam-plan" --input "$1" --machine "${3:-$src/machine_profiles/reference_platform_bc.json}" --no-collision --output "$2" --report "$2.json" 2>/dev/null; }
plan_checked() { "$build/maam-plan" --input "$1" --machine "$src/machine_profiles/reference_platform_bc.json" --output "$2" --report "$2.json" 2>/dev/null; }
run_styles() {  # input settings prefix: every style must keep the plugin
  for style in per-layer header-first whole; do
    "${host[@]}" --input "$1" --settings "$2" --output "$3_$style.gcode" --style "$style" --summary "$3_$style.json" \
      2>>host.log || fail "style $style: the engine would not keep the plugin: $(tail -2 host.log)"
  done
}
# The one line that depends on the call order: what had been planned when the engine's header came.
unnote() { grep -v '^; maam [^:]*): planned print time' "$1"; }
same() { cmp <(unnote "$1") <(unnote "$2"); }
same_styles() {
  same "$1_per-layer.gcode" "$1_whole.gcode" || fail "per-layer and whole differ"
  same "$1_header-first.gcode" "$1_whole.gcode" || fail "header-first and whole differ"
}

case "$case_name" in
  orders)
    # With collision checking (the default on both sides): the earlier layers travel in line order.
    run_styles dome.gcode on.json on
    same_styles on
    plan_checked dome.gcode plan.gcode
    same on_whole.gcode plan.gcode || fail "the plugin's output differs from maam-plan --input"
    grep -q '^; maam .*collision checking on' on_whole.gcode || fail "the output does not say collision checking was on"
    [ "$(json plan.gcode.json "d['collision']['enabled'] and d['collision']['pose_checks'] > 0")" = True ] \
      || fail "the report carries no collision counters"
    cmp -s on_whole.gcode dome.gcode && fail "checkbox on but the output equals the input"
    grep -q '^G1 .*B' on_whole.gcode || fail "no rotary words in the output"
    [ "$(json plan.gcode.json "d['segments']['not_printed']")" = 0 ] || fail "segments not printed"
    [ "$(json plan.gcode.json "d['executed']['extruding_segments'] == d['segments']['printed'] == d['waypoints'] - d['toolpaths']")" = True ] \
      || fail "re-read segments do not match the waypoints"
    share="$(json plan.gcode.json "d['executed']['out_of_band_share']")"
    python3 -c "import sys; sys.exit(0 if float('$share') <= 0.005 else 1)" || fail "out-of-band share $share > 0.5%"
    # The planned print time: the total after the engine's last line, the same in every order and
    # maam-plan's; in the header, what was planned when the header came (engines 5.5-5.13 send it
    # after their last layer, the main branch before any).
    total="$(json plan.gcode.json "round(d['planned_print_time_s'])")"
    [ "$total" -gt 0 ] || fail "maam-plan reports no planned print time"
    for style in per-layer header-first whole; do
      [ "$(grep -A1 '^;End of Gcode' "on_$style.gcode" | tail -1)" = "; maam: planned print time $total s (the host's estimate for its own motion: 0 s)" ] \
        || fail "$style: no planned print time of $total s after ';End of Gcode'"
    done
    so_far="$(sed -n 's/^; maam [^:]*): planned print time \([0-9]*\) s for the 8 layers (the end code follows.*/\1/p' on_per-layer.gcode)"
    [ -n "$so_far" ] && [ "$so_far" -gt 0 ] && [ "$so_far" -le "$total" ] || fail "per-layer: no planned time of the 8 layers in the header"
    [ "$(sed -n '3p' on_per-layer.gcode)" = "$(grep '^; maam [^:]*): planned print time' on_per-layer.gcode)" ] \
      || fail "per-layer: the planned time is not right after the header's ;TIME: line"
    grep -q '^; maam [^:]*collision checking on): planned print time at the end of the file' on_header-first.gcode \
      || fail "header-first: the header says nothing"
    grep -q '^; maam [^:]*): planned print time' on_whole.gcode && fail "whole: a header line, though no header came alone"
    echo "three orders identical and equal to maam-plan; out-of-band share $share; planned $total s, header: $so_far s for the layers"
    ;;
  passthrough)
    run_styles dome.gcode off.json off
    for style in per-layer header-first whole; do cmp "off_$style.gcode" dome.gcode || fail "checkbox off, $style: not byte-identical"; done
    echo '{}' > none.json
    "${host[@]}" --input dome.gcode --settings none.json --output none.gcode 2>>host.log || fail "no settings"
    cmp none.gcode dome.gcode || fail "without our settings the output must be the input"
    echo '{"maam_enable": "Maybe"}' > odd.json
    "${host[@]}" --input dome.gcode --settings odd.json --output odd.gcode 2>>host.log || fail "odd setting value"
    cmp odd.gcode dome.gcode || fail "an unusable checkbox value must leave the G-code unchanged"
    echo "pass-through byte-identical in every order"
    ;;
  renamed_keys)
    # A package of another version renames the keys with another prefix: still matched.
    "${host[@]}" --input dome.gcode --settings on_nc.json --package-version 9.8.7 --output v9.gcode 2>>host.log || fail "host"
    plan dome.gcode plan.gcode
    same v9.gcode plan.gcode || fail "keys of another package version were not matched"
    ;;
  big_body)
    # More than 4 MiB in one call: verbose numbers the compact output does not repeat.
    body="$(sed -n '/^;LAYER:0$/,/^;TIME_ELAPSED:8$/p' dome.gcode | sed -E 's/([XYZIJKE]-?[0-9]+\.[0-9]+)/\100000000/g')"
    { sed -n '1,/^;LAYER_COUNT/p' dome.gcode; for r in 1 2 3; do printf '%s\n' "$body"; done; echo ';End of Gcode'; echo 'M84'; } > big.gcode
    [ "$(size big.gcode)" -gt 4194304 ] || fail "test input is only $(size big.gcode) bytes"
    "${host[@]}" --input big.gcode --settings on_nc.json --style whole --output big_out.gcode --summary big.json 2>>host.log \
      || fail "a body over 4 MiB killed the slice: $(tail -2 host.log)"
    plan big.gcode plan.gcode
    same big_out.gcode plan.gcode || fail "the big body's answer differs from maam-plan"
    grep -q 'would exceed' big_out.gcode && fail "the big body fell back although its answer fits"
    echo "in $(size big.gcode) bytes, out $(size big_out.gcode) bytes"
    ;;
  answer_too_big)
    # A compact input whose machine-axis answer grows past 4 MiB: that chunk comes back unchanged.
    # An inverse-time machine with fine words writes F on every move: its answer grows.
    make_profile test_bc_fine inverse_time 6 fine.json
    printf '{"maam_enable": true, "maam_profile_file": "%s", "maam_collision": false}\n' "$work/fine.json" > on_fine.json
    body="$(sed -n '/^;LAYER:0$/,/^;TIME_ELAPSED:8$/p' dome.gcode)"
    { sed -n '1,/^;LAYER_COUNT/p' dome.gcode; for r in 1 2 3 4; do printf '%s\n' "$body"; done; echo 'M84'; } > grow.gcode
    [ "$(size grow.gcode)" -lt 4194304 ] || fail "test input too large: $(size grow.gcode)"
    plan grow.gcode plan.gcode "$work/fine.json"
    [ "$(size plan.gcode)" -gt 4194304 ] || fail "the planned answer is only $(size plan.gcode) bytes: no fallback exercised"
    "${host[@]}" --input grow.gcode --settings on_fine.json --style whole --output grow_out.gcode --summary grow.json 2>>host.log \
      || fail "the slice died: $(tail -2 host.log)"
    head -1 grow_out.gcode | grep -q 'would exceed' || fail "no comment saying why the chunk is unchanged"
    tail -n +2 grow_out.gcode | cmp - grow.gcode || fail "the fallback is not the chunk unchanged"
    [ "$(json grow.json "d['slices']['first']['largest_answer'] <= 4194304")" = True ] || fail "answer over 4 MiB"
    # Per layer, every answer fits: the same input is planned normally.
    "${host[@]}" --input grow.gcode --settings on_fine.json --style per-layer --output grow_layers.gcode 2>>host.log || fail "per-layer"
    same grow_layers.gcode plan.gcode || fail "per-layer answers differ from maam-plan"
    ;;
  interleaved)
    # Two slices on one server, calls alternating, different machines: they must not mix.
    make_profile test_bc_inverse_time inverse_time 4 g93.json
    printf '{"maam_enable": true, "maam_machine": "reference_platform_bc", "maam_profile_file": "%s", "maam_collision": false}\n' "$work/g93.json" > on_g93.json
    "$build/maam-to-dialect" --input "$build/samples/dome/waypoint" --output dome2.gcode --feed 900 2>/dev/null
    "${host[@]}" --input dome.gcode --settings on_nc.json --output a.gcode --second-input dome2.gcode \
      --second-settings on_g93.json --second-output b.gcode --summary ab.json 2>>host.log || fail "interleaved: $(tail -2 host.log)"
    plan dome.gcode plan_a.gcode
    plan dome2.gcode plan_b.gcode "$work/g93.json"
    same a.gcode plan_a.gcode || fail "slice A mixed with slice B"
    same b.gcode plan_b.gcode || fail "slice B mixed with slice A"
    grep -q '^G93' b.gcode || fail "slice B is not in its profile's dialect"
    grep -q '^G93' a.gcode && fail "slice A got slice B's dialect"
    echo "two interleaved slices stayed apart"
    ;;
  robust)
    # Malformed lines, an unknown profile, empty chunks and an empty body: never a non-OK status.
    awk '/^;LAYER:3$/ {print; print "G1 Xabc Y1 E0.1"; print "G1 X1 Y2 I0 J0 K0"; print "G2 X1 Y1 I1 J0"; print "G1 X1..2"; print "G92 X0"; next} {print}' dome.gcode > bad.gcode
    run_styles bad.gcode on_nc.json bad
    same_styles bad
    [ "$(grep -c '^; maam: layer 3: ' bad_whole.gcode)" -ge 5 ] || fail "malformed lines not commented"
    echo '{"maam_enable": true, "maam_machine": "no_such_machine"}' > unknown.json
    run_styles dome.gcode unknown.json unknown
    head -1 unknown_whole.gcode | grep -q 'planning off' || fail "unknown profile: no comment"
    tail -n +2 unknown_whole.gcode | cmp - dome.gcode || fail "unknown profile: G-code not unchanged"
    : > empty.gcode
    run_styles empty.gcode on.json empty
    [ "$(size empty_whole.gcode)" = 0 ] || fail "an empty body must give an empty answer"
    printf 'G1 X1 Y1 Z1 E1\n;LAYER:0\n' > tiny.gcode
    run_styles tiny.gcode on.json tiny
    echo "no non-OK status"
    ;;
  listen)
    # The plugin starts, listens and answers; how fast it listens is bench/plugin_start.sh's
    # business (a test does not fail because the machine was slow), the time is printed here.
    "${host[@]}" --input dome.gcode --settings off.json --output l.gcode --summary l.json 2>>host.log \
      || fail "the plugin did not start and answer: $(tail -1 host.log)"
    cmp -s l.gcode dome.gcode || fail "the plugin, unticked, did not pass the G-code through"
    echo "listened after $(json l.json "d['listen_ms']") ms"
    # Loopback only, unless asked: the protocol has no authentication.
    for address in 0.0.0.0 192.0.2.1 ::; do
      if "$build/maam-plugin" --address "$address" --port 1 2> refused.err; then fail "listened on $address"; fi
      grep -q "not a loopback address" refused.err || fail "$address refused without saying why: $(cat refused.err)"
    done
    for address in 127.0.0.1 127.0.1.1 ::1 localhost; do  # accepted (whether it can bind there is the system's)
      timeout 1 "$build/maam-plugin" --address "$address" --port 1 2> accepted.err || true
      grep -q "not a loopback address" accepted.err && fail "the loopback address $address was refused"
    done
    timeout 1 "$build/maam-plugin" --address 0.0.0.0 --port 1 --allow-remote 2> remote.err || true
    grep -q "not a loopback address" remote.err && fail "--allow-remote did not allow 0.0.0.0"
    echo "non-loopback addresses refused (0.0.0.0, 192.0.2.1, ::), each saying why; loopback ones and --allow-remote accepted"
    ;;
  simple_curve)
    model="$shared/datasets/maam-reference/models/simple_curve"
    if [ ! -d "$model/waypoint" ]; then echo "SKIP: $model absent"; exit 0; fi
    "$build/maam-to-dialect" --input "$model/waypoint" --output sc.gcode 2>/dev/null
    # With collision checking, as a user gets it by default.
    start=$(date +%s.%N)
    "${host[@]}" --input sc.gcode --settings on.json --style per-layer --output sc_out.gcode 2>>host.log || fail "host"
    host_s=$(python3 -c "import time; print(round(time.time() - $start, 1))")
    plan_checked sc.gcode plan.gcode
    same sc_out.gcode plan.gcode || fail "plugin output differs from maam-plan"
    [ "$(json plan.gcode.json "d['executed']['extruding_segments'] == d['segments']['printed'] == d['waypoints'] - d['toolpaths']")" = True ] \
      || fail "waypoints lost: $(json plan.gcode.json "d['segments'], d['executed']")"
    share="$(json plan.gcode.json "d['executed']['out_of_band_share']")"
    python3 -c "import sys; sys.exit(0 if float('$share') <= 0.005 else 1)" || fail "out-of-band share $share > 0.5%"
    [ "$(json plan.gcode.json "d['collision']['enabled']")" = True ] || fail "collision checking was not on"
    echo "simple_curve: $(json plan.gcode.json "d['waypoints']") waypoints, out-of-band share $share, breaks $(json plan.gcode.json "d['breaks']"), through the plugin in $host_s s"
    echo "collision: $(json plan.gcode.json "{k: v for k, v in d['collision'].items() if k not in ('method', 'unavoidable_list', 'note')}")"
    ;;
  soak)
    # 1,000 slices in a row, each a new engine (a new uuid), with collision checking: every answer
    # equals the first slice's and the plugin's memory stays what it was after 10 slices.
    { head -n 400 dome.gcode; echo ';End of Gcode'; } > small.gcode
    start=$(date +%s.%N)
    "${host[@]}" --input small.gcode --settings on.json --style per-layer --output soak.gcode --repeat 1000 \
      --summary soak.json 2>>host.log || fail "soak: $(tail -2 host.log)"
    soak_s=$(python3 -c "import time; print(round(time.time() - $start, 1))")
    grep -q '^; maam: planned print time' soak.gcode || fail "soak: the slice never reached its end code"
    [ "$(json soak.json "d['repeat']['differing_from_the_first']")" = 0 ] || fail "soak: answers differ between slices"
    read -r after10 after1000 < <(json soak.json "' '.join(str(d['repeat']['resident_kb_after_slice'][k]) for k in ('10', '1000'))")
    if [ -n "${MAAM_SANITIZED:-}" ]; then
      # AddressSanitizer keeps freed memory in quarantine: leaks are its leak checker's to find.
      echo "soak: 1000 slices, each equal to the first; resident memory ($after10 kB after 10, $after1000 kB after 1000) not compared under the sanitizers"
      exit 0
    fi
    python3 -c "import sys; a, b = map(int, sys.argv[1:]); sys.exit(0 if 0 < a and b <= 1.10 * a else 1)" "$after10" "$after1000" \
      || fail "soak: resident memory $after10 kB after 10 slices, $after1000 kB after 1000"
    echo "soak: 1000 slices in $soak_s s, each equal to the first; plugin resident memory $after10 kB after 10, $after1000 kB after 1000"
    ;;
  *) fail "unknown case $case_name" ;;
esac
