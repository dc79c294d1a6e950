#!/usr/bin/env bash
# One short slice under LinuxCNC's own trajectory planner, sampled every servo period: the dome
# for trunnion_ac_linuxcnc and linuxcnc_tcp_trunnion_ac, lines 6000-6499 (passes near the pole of
# an upper layer, where C turns most), at K=1. Checks: the controller ran every line in order
# without an error; the executor's model of its planner predicts each line's time (p95 within
# 10%) and the slice's (within 5%); no extruding line left the profile's tip speed band; the
# lines' tip speed p5 is at least 0.6 x the target (the dome's hardest lines; the whole dome's
# 0.75 x is measured in bench/RESULTS.md). The speed figures are printed for bench/RESULTS.md.
#   sim_check.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$(cd "$1" && pwd)"; src="$(cd "$2" && pwd)"
fail() { echo "FAIL: $*" >&2; exit 1; }
if ! command -v linuxcnc >/dev/null || ! /usr/bin/python3 -c 'import linuxcnc' 2>/dev/null; then
  echo "SKIP: LinuxCNC (linuxcnc-uspace with its Python module) is not installed"; exit 0
fi
work="$(mktemp -d "${TMPDIR:-/tmp}/maam_linuxcnc_sim.XXXXXX")"
chmod 755 "$work"  # the simulation runs as an unprivileged user
trap '[ -n "${MAAM_KEEP_WORK:-}" ] || rm -rf "$work"' EXIT
cd "$work"
sim="$src/tests/linuxcnc/sim"
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {'d': d}))" "$1" "$2"; }

# One profile's slice, in a folder of its own: NAME (a shipped LinuxCNC profile).
check_profile() {
  local name="$1" profile="$src/machine_profiles/$1.json"
  mkdir "$name" && cd "$name"
  "$build/maam-plan" --input "$build/samples/dome/waypoint" --machine "$profile" --output dome.gcode \
    --no-collision --no-compare --quiet 2> plan.err || fail "$name: maam-plan: $(tail -2 plan.err)"
  python3 "$sim/gcode_window.py" dome.gcode window.ngc --first 6000 --count 500
  MAAM_SIM_PROFILE="$profile" MAAM_SIM_TIMEOUT=300 "$sim/run_sim.sh" window.ngc run 2> sim.err \
    || fail "$name: the simulation did not finish cleanly: $(tail -5 sim.err)"
  [ "$(json run/summary.json "d['summary']['lines_non_decreasing'] and d['summary']['overrun_lines'] == 0")" = True ] \
    || fail "$name: the controller's lines went backwards or samples were lost: $(json run/summary.json "d['summary']")"
  "$build/maam-gcode-lines" --input window.ngc --machine "$profile" --output lines.csv --samples run/samples.txt \
    --sample-axes "$(json run/config/machine.json "''.join(d['sampler_columns'][:-2])")" --samples-output sampled.csv \
    2> lines.err || fail "$name: maam-gcode-lines: $(tail -2 lines.err)"
  python3 "$sim/compare_lines.py" lines.csv run/summary.json sampled.csv --band 1 25 --target 20 --json cmp.json > /dev/null
  [ "$(json cmp.json "d['missing_lines']")" = "[]" ] || fail "$name: lines the controller never reported: $(json cmp.json "d['missing_lines']")"
  [ "$(json cmp.json "d['extruding_lines'] > 400")" = True ] || fail "$name: only $(json cmp.json "d['extruding_lines']") extruding lines"
  [ "$(json cmp.json "d['model_line_error_p95'] <= 0.10")" = True ] \
    || fail "$name: the model's time per line is off by $(json cmp.json "d['model_line_error_p95']") at p95"
  [ "$(json cmp.json "d['model_total_error'] <= 0.05")" = True ] \
    || fail "$name: the model's time for the slice is off by $(json cmp.json "d['model_total_error']")"
  [ "$(json cmp.json "d['out_of_band']")" = "[]" ] || fail "$name: lines outside the band: $(json cmp.json "d['out_of_band'][:10]")"
  [ "$(json cmp.json "d['p5_over_target'] >= 0.6")" = True ] \
    || fail "$name: the lines' tip speed p5 is only $(json cmp.json "d['p5_over_target']") x the target"
  echo "$name: LinuxCNC ran $(json cmp.json "d['lines']") lines in $(json cmp.json "d['machine_s']") s (planned $(json cmp.json "d['planned_s']") s," \
       "x$(json cmp.json "d['machine_over_planned']")); the model: $(json cmp.json "d['model_s']") s," \
       "per line p50/p95 error $(json cmp.json "d['model_line_error_p50']")/$(json cmp.json "d['model_line_error_p95']")"
  echo "$name: tip speed p5/p50/p95 $(json cmp.json "d['tip_speed_p5_p50_p95']") mm/s (p5 $(json cmp.json "d['p5_over_target']") x target);" \
       "$(json cmp.json "d['rotary_heavy_lines']") rotary-heavy lines at a median $(json cmp.json "d['rotary_heavy_median_mm_s']") mm/s; 0 outside the band"
  cd ..
}

check_profile trunnion_ac_linuxcnc
check_profile linuxcnc_tcp_trunnion_ac
echo "simulated 2 profiles"
