#!/bin/bash
# run_sim.sh GCODE OUTDIR -- run one headless LinuxCNC simulation of GCODE.
#
# Writes into OUTDIR:
#   config/      generated sim.ini, sim.hal, tool.tbl, machine.json (+ sim.var)
#   program.ngc  copy of GCODE (readable by the sim user), its feeds times K (scale_feed.py)
#   samples.txt  halsampler output: "sample# <joints in machine.json sampler_columns order> program-line motion-type"
#   result.json  written by sim_display.py (status, errors, wall times, ...)
#   linuxcnc.log stdout+stderr of the linuxcnc launcher and all its children
#   summary.json analyze_samples.py output (per-line times, totals)
#   run_info.json  launcher exit code and wall time of the whole LinuxCNC run
#
# Environment (all optional):
#   MAAM_SIM_K          time scale factor (default 1): limits and feeds K times faster, times in
#                       summary.json the machine's (within about 2% at K=8, per line best at K<=2)
#   MAAM_SIM_PROFILE    the maam machine profile the configuration is made from (required)
#   MAAM_SIM_TIMEOUT    program run time limit in s (default 600)
#   MAAM_SIM_USER       unprivileged user to run LinuxCNC as (default maamsim)
#
# Must be started as root (rtapi_app refuses to run as root, so LinuxCNC is
# run as MAAM_SIM_USER via runuser) or directly as that user.
# Only one LinuxCNC can run per machine (fixed NML/HAL shm keys and
# /tmp/linuxcnc.lock): runs are serialised with flock.
set -u

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY=/usr/bin/python3                 # Debian's python: has the linuxcnc module
SIMUSER="${MAAM_SIM_USER:-maamsim}"
K="${MAAM_SIM_K:-1}"
RUN_TIMEOUT="${MAAM_SIM_TIMEOUT:-600}"
# LinuxCNC keeps its lock file and its launcher's logs in the system's temporary folder whatever
# TMPDIR says; runs are serialised there too, since only one LinuxCNC can run per machine.
LCNC_TMP=/tmp
LOCK="$LCNC_TMP/maam_lcnc_sim.lock"

if [ $# -ne 2 ]; then
    echo "usage: $0 GCODE OUTDIR" >&2
    exit 2
fi
GCODE="$(realpath "$1")" || exit 2
OUTDIR="$(realpath -m "$2")"
[ -f "$GCODE" ] || { echo "no such G-code file: $GCODE" >&2; exit 2; }

# ---- run-as-user helper ----------------------------------------------------
# Clean environment: no DISPLAY (nothing may try to use X), no pyenv PATH.
as_user() {
    local envv=(env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME="$SIMHOME"
                USER="$SIMUSER" LOGNAME="$SIMUSER" LANG=C.UTF-8 "$@")
    if [ "$(id -u)" = 0 ]; then
        runuser -u "$SIMUSER" -- "${envv[@]}"
    else
        "${envv[@]}"
    fi
}

if [ "$(id -u)" = 0 ]; then
    if ! id "$SIMUSER" >/dev/null 2>&1; then
        useradd --system --create-home --shell /usr/sbin/nologin "$SIMUSER" || exit 1
    fi
else
    SIMUSER="$(id -un)"
fi
SIMHOME="$(getent passwd "$SIMUSER" | cut -d: -f6)"

# ---- cleanup of stray LinuxCNC processes (also on failure) --------------------
LCNC_PROCS="linuxcnc milltask io iov2 linuxcncsvr halsampler rtapi_app sim_display.py halcmd"
# PIDs of LinuxCNC processes started as the sim user.  rtapi_app is setuid
# root: its real+effective uid is root and only its saved/fs uid is the sim
# user, hence the suser/fuser columns.  Zombies are skipped (in a container
# PID 1 may reap orphans late; a zombie cannot be killed and is harmless).
stray_pids() {
    ps -e -o pid=,ruser:32=,suser:32=,fuser:32=,stat=,comm= 2>/dev/null |
        awk -v u="$SIMUSER" -v names=" $LCNC_PROCS " \
            '($2 == u || $3 == u || $4 == u) && $5 !~ /^Z/ && index(names, " " $6 " ") {print $1}'
}
cleanup() {
    # the launcher's own shutdown may still be finishing (rtapi_app exit is
    # asynchronous): give processes 5 s to go away by themselves
    local i pid
    for i in $(seq 50); do
        [ -z "$(stray_pids)" ] && break
        sleep 0.1
    done
    if [ -n "$(stray_pids)" ]; then
        echo "run_sim: cleaning up stray LinuxCNC processes:" \
            $(ps -o pid=,comm= -p "$(stray_pids | paste -sd,)") >&2
        # orderly first: unload HAL, stop rtapi_app (same as 'halrun -U')
        as_user timeout 20 halrun -U >>"$OUTDIR/linuxcnc.log" 2>&1
        sleep 0.5
        for pid in $(stray_pids); do kill -TERM "$pid" 2>/dev/null; done
        sleep 1
        for pid in $(stray_pids); do kill -KILL "$pid" 2>/dev/null; done
        sleep 0.2
        rm -f "$LCNC_TMP/linuxcnc.lock"
        # the launcher's mktemp log files leak when it is killed
        find "$LCNC_TMP" -maxdepth 1 -user "$SIMUSER" -name 'linuxcnc.*.??????' -delete 2>/dev/null
    fi
    # Shared memory left by a hard kill (NML buffers, HAL, RTAPI, the sampler
    # FIFO): a stale segment with another size makes the next start fail.
    # Remove unattached segments owned by the sim user (rtapi_app creates them
    # with the sim user as owner).
    if [ -z "$(stray_pids)" ]; then
        ipcs -m | awk -v u="$SIMUSER" '$3 == u && $6 == 0 {print $2}' |
            while read -r id; do ipcrm -m "$id" 2>/dev/null; done
    fi
}

# ---- serialise runs -----------------------------------------------------------
exec 9>>"$LOCK" || exit 3
[ "$(id -u)" = 0 ] && chmod 666 "$LOCK"
if ! flock -w 900 9; then
    echo "run_sim: another simulation holds $LOCK" >&2
    exit 3
fi
trap cleanup EXIT
trap 'exit 130' INT TERM

# a previous run killed hard? clean it up before starting
cleanup

# ---- prepare output folder --------------------------------------------------
mkdir -p "$OUTDIR/config" || exit 1
rm -f "$OUTDIR"/{samples.txt,result.json,summary.json,linuxcnc.log,run_info.json}
# K times faster limits need K times faster feeds (and K times shorter dwells) to run K times faster.
if [ "$K" = 1 ]; then
    cp "$GCODE" "$OUTDIR/program.ngc"
else
    "$PY" "$HERE/scale_feed.py" "$GCODE" "$OUTDIR/program.ngc" --k "$K" || exit 1
fi
[ -f "${MAAM_SIM_PROFILE:-}" ] || { echo "run_sim: MAAM_SIM_PROFILE names no profile file" >&2; exit 2; }
# The display runs as the sim user, who may not be able to read the source tree (a clone under
# /root): it runs from a copy in the output folder.
mkdir -p "$OUTDIR/config" && cp "$HERE/sim_display.py" "$OUTDIR/config/sim_display.py" || exit 1
"$PY" "$HERE/machine_config.py" "$OUTDIR/config" --profile "$MAAM_SIM_PROFILE" --k "$K" \
    --display "$OUTDIR/config/sim_display.py" >/dev/null || exit 1
[ "$(id -u)" = 0 ] && chown -R "$SIMUSER:" "$OUTDIR"

# ---- run ------------------------------------------------------------------------
# linuxcnc -r: keep stdout/stderr (no redirection to temp files when no tty).
# Hard limit = program timeout + generous setup/shutdown margin.
T_START=$(date +%s.%N)
as_user MAAM_SIM_GCODE="$OUTDIR/program.ngc" \
        MAAM_SIM_RESULT="$OUTDIR/result.json" \
        MAAM_SIM_SAMPLES="$OUTDIR/samples.txt" \
        MAAM_SIM_TIMEOUT="$RUN_TIMEOUT" MAAM_SIM_DEBUG="${MAAM_SIM_DEBUG:-}" \
        timeout -k 10 $((RUN_TIMEOUT + 120)) \
        linuxcnc -r "$OUTDIR/config/sim.ini" </dev/null >"$OUTDIR/linuxcnc.log" 2>&1
RC=$?
T_END=$(date +%s.%N)
WALL=$(awk -v a="$T_START" -v b="$T_END" 'BEGIN{printf "%.3f", b-a}')
echo "run_sim: linuxcnc exit code $RC, wall $WALL s" >&2
printf '{"linuxcnc_rc": %d, "linuxcnc_wall_s": %s, "k": %s}\n' "$RC" "$WALL" "$K" >"$OUTDIR/run_info.json"
# make sure nothing is left (and that sim_display.py has written its result
# if the launcher died under it) before looking at the results
cleanup

if [ ! -f "$OUTDIR/result.json" ]; then
    echo "run_sim: no result.json (see $OUTDIR/linuxcnc.log)" >&2
    exit 1
fi
if [ -f "$OUTDIR/samples.txt" ]; then
    # Each servo period of the K times faster run stands for K periods of the machine's.
    "$PY" "$HERE/analyze_samples.py" "$OUTDIR/samples.txt" --period "$(awk -v k="$K" 'BEGIN{printf "%.9g", 0.001 * k}')" \
        --json "$OUTDIR/summary.json" >&2
fi
STATUS=$("$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]))["status"])' "$OUTDIR/result.json")
echo "run_sim: status $STATUS" >&2
[ "$STATUS" = ok ]
