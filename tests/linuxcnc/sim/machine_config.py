#!/usr/bin/python3
"""A headless LinuxCNC 2.9 simulation configuration (INI + HAL) for a maam machine profile.

The machine's axes come from the profile: its linear and rotary axes with their ranges, speeds and
accelerations, and the extruder axis (gcode.extruder_axis) with limits that never bind (the
executor's controller model assumes the same). Kinematics trivkins, one joint per axis in the
order the coordinates are listed; simulated servo loop (position loopback), homing that completes
at once, the `sampler` component recording every servo period, and our own headless display.

    machine_config.py OUTDIR --profile PROFILE.json [--k K] [--display PATH] [--depth N]

Scale factor K: velocities times K and accelerations times K^2, so the same program with its F
words times K (scale_feed.py) runs K times faster.

A profile whose gcode.dialect is "tcp" (X Y Z words are part-frame tip positions, the controller
does the kinematics) gets LinuxCNC's switchable table-rotary-tilting kinematics instead of trivkins:
xyzac-trt-kins (A about X carrying C about Z) or xyzbc-trt-kins (B about Y carrying C), loaded with
sparm=identityfirst (switchkins type 0 = identity, 1 = TCP) and coordinates= the INI's axis letters
in joint order (the extruder becomes a plain sixth joint), motion.analog-out-03 netted to
motion.switchkins-type (the profile's start lines switch with M66 E0 L0 / M68 E3 Q1). The pivots go
to the module's pins (x/y/z-rot-point = the C pivot, y-offset/z-offset or x-offset/z-offset = tilt
pivot minus C pivot). LinuxCNC 2.9's TCP inverse is J = R_tilt(t) [R_z(c) (w - r) - d] + d + r for a
world (table-frame) point w, the same right-handed rotations as the profile's chain, and it is the
identity at t = c = 0, so no pin can add the part origin: it is the G54 offset instead
(#5221-#5223 in the parameter file), w = program XYZ + part_origin_mm. The joints are then the
profile's machine axes exactly: machine = R_tilt(t) R_z(c) (p + part_origin) for pivots at 0.
"""

import argparse
import json
import math
import os
import sys

LINEAR = "XYZUVW"
# The extruder axis: far beyond any extrusion, so that it never limits a move.
EXTRUDER_LIMITS = {"min": -1e9, "max": 1e9, "vel": 1000.0, "acc": 100000.0}
CONTINUOUS_RANGE = 1e6  # deg: a rotary axis without turn limit


def profile_axes(path):
    """The profile's axes in coordinate order: letter -> min, max, vel, acc (mm or deg)."""
    with open(path) as f:
        p = json.load(f)
    kin = p["kinematics"]
    axes = {}
    for a in kin["linear_axes"]:
        lo, hi = a["range_mm"]
        axes[a["letter"].upper()] = {"min": lo, "max": hi, "vel": a["max_speed_mm_s"], "acc": a["max_accel_mm_s2"]}
    for a in kin["rotary_axes"]:
        lo, hi = a.get("range_deg", [-CONTINUOUS_RANGE, CONTINUOUS_RANGE])
        if a.get("continuous"):
            lo, hi = -CONTINUOUS_RANGE, CONTINUOUS_RANGE
        axes[a["letter"].upper()] = {"min": lo, "max": hi, "vel": a["max_speed_deg_s"], "acc": a["max_accel_deg_s2"]}
    gcode = p.get("gcode", {})
    if gcode.get("controller") != "linuxcnc":
        sys.exit(f"{path}: gcode.controller is not linuxcnc")
    axes[gcode["extruder_axis"].upper()] = dict(EXTRUDER_LIMITS)
    return axes, p.get("name", os.path.basename(path)), p


def tcp_kinematics(p, letters):
    """For a tcp-dialect profile: the switchkins module, its pin values and the G54 offset.

    Returns None for other dialects. Only table-table machines with the tilt axis (A about X or
    B about Y) first and C about Z second in the chain are LinuxCNC's trt kinematics."""
    if p.get("gcode", {}).get("dialect") != "tcp":
        return None
    kin = p["kinematics"]
    rot = kin["rotary_axes"]
    if len(rot) != 2 or any(a.get("side") != "table" for a in rot):
        sys.exit("tcp profile: LinuxCNC's trt kinematics need two table rotary axes")
    tilt, turn = rot
    unit = lambda v: [x / norm(v) for x in v]
    if unit(turn["direction"]) != [0.0, 0.0, 1.0] or turn["letter"].upper() != "C":
        sys.exit("tcp profile: the second rotary axis must be C about +Z")
    t_dir = unit(tilt["direction"])
    if t_dir == [1.0, 0.0, 0.0] and tilt["letter"].upper() == "A":
        module, offsets = "xyzac-trt-kins", ("y", "z")      # x-offset unused by xyzac
    elif t_dir == [0.0, 1.0, 0.0] and tilt["letter"].upper() == "B":
        module, offsets = "xyzbc-trt-kins", ("x", "z")      # y-offset unused by xyzbc
    else:
        sys.exit("tcp profile: the first rotary axis must be A about +X or B about +Y")
    for tool in p.get("tools", []):
        if any(abs(v) > 0 for v in tool.get("offset_mm", [0, 0, 0])):
            sys.exit("tcp profile: tool offsets are not configured here (tool-offset pin stays 0)")
    pc = [float(v) for v in turn.get("pivot_mm", [0, 0, 0])]
    pt = [float(v) for v in tilt.get("pivot_mm", [0, 0, 0])]
    pins = {"x-rot-point": pc[0], "y-rot-point": pc[1], "z-rot-point": pc[2],
            "x-offset": 0.0, "y-offset": 0.0, "z-offset": 0.0, "tool-offset": 0.0}
    for c in offsets:
        i = "xyz".index(c)
        pins[c + "-offset"] = pt[i] - pc[i]
    # the tilt axis line through pt: its component along the tilt direction is free
    origin = [float(v) for v in kin.get("part_origin_mm", [0, 0, 0])]
    return {"module": module, "coordinates": letters, "pins": pins, "g54": origin,
            "switch_aout": SWITCHKINS_AOUT}


SERVO_PERIOD_NS = 1000000      # 1 ms servo thread
SWITCHKINS_AOUT = 3            # motion.analog-out-03 -> motion.switchkins-type (M68 E3 Q1 = TCP)
DEFAULT_DEPTH = 300000         # sampler FIFO depth = 300 s buffered at 1 kHz


def fmt(v):
    """Compact float formatting for the INI file."""
    return repr(float(v)) if abs(v) < 1e15 else "%g" % v


def build_axes(axes, k):
    """Apply K (vel*K, acc*K^2) and the home position (0, or the nearest limit)."""
    out = {}
    for a, d in axes.items():
        d = {key: float(v) for key, v in d.items()}
        if not d["min"] < d["max"] or d["vel"] <= 0 or d["acc"] <= 0:
            sys.exit(f"axis {a}: needs min < max and positive speed and acceleration")
        d["vel"] *= k
        d["acc"] *= k * k
        d["home"] = min(max(0.0, d["min"]), d["max"])
        out[a] = d
    return out


def norm(values):
    return math.sqrt(sum(v * v for v in values))


def make_ini(axes, display, k, name, tcp=None):
    letters = "".join(axes)
    lin = [d for a, d in axes.items() if a in "XYZ"]
    ang = [d for a, d in axes.items() if a not in LINEAR]
    # TRAJ limits: the vector limit is set to the norm of the per-axis limits,
    # so it never constrains a move more than the axis limits already do.
    max_lin_vel = norm([d["vel"] for d in lin])
    max_lin_acc = norm([d["acc"] for d in lin])
    max_ang_vel = norm([d["vel"] for d in ang])
    max_ang_acc = norm([d["acc"] for d in ang])
    default_lin_vel = min(d["vel"] for d in lin)
    default_ang_vel = min(d["vel"] for d in ang)

    out = []
    w = out.append
    w("# Generated by machine_config.py (K=%s): headless %s simulation of %s" % (fmt(k), letters, name))
    w("")
    w("[EMC]")
    w("VERSION = 1.1")          # must be 1.1 or the launcher wants to run update_ini (needs X)
    w("MACHINE = maam-sim-%s" % name)
    w("DEBUG = 0")
    w("")
    w("[DISPLAY]")
    w("# started by the linuxcnc script as: DISPLAY -ini INIFILE (absolute path, executable)")
    w("DISPLAY = %s" % display)
    w("CYCLE_TIME = 0.010")
    w("POSITION_OFFSET = MACHINE")
    w("POSITION_FEEDBACK = COMMANDED")
    w("")
    w("[TASK]")
    w("TASK = milltask")
    w("CYCLE_TIME = 0.001")
    w("")
    w("[RS274NGC]")
    w("# written by milltask on exit: the config dir must be writable by the sim user")
    w("PARAMETER_FILE = sim.var")
    w("")
    w("[EMCMOT]")
    w("EMCMOT = motmod")
    w("COMM_TIMEOUT = 1.0")
    w("SERVO_PERIOD = %d" % SERVO_PERIOD_NS)
    w("")
    w("[EMCIO]")
    w("EMCIO = io")
    w("CYCLE_TIME = 0.100")
    w("TOOL_TABLE = tool.tbl")
    w("")
    w("[HAL]")
    w("HALFILE = sim.hal")
    w("# no HALUI, no POSTGUI_HALFILE: nothing here needs an X display")
    w("")
    w("[KINS]")
    if tcp:
        # switchkins: type 0 = identity (sparm=identityfirst), 1 = the trt TCP kinematics
        w("KINEMATICS = %s coordinates=%s sparm=identityfirst" % (tcp["module"], letters))
    else:
        w("KINEMATICS = trivkins coordinates=%s" % letters)
    w("JOINTS = %d" % len(letters))
    w("")
    w("[TRAJ]")
    w("COORDINATES = %s" % letters)
    w("LINEAR_UNITS = mm")
    w("ANGULAR_UNITS = degree")
    w("DEFAULT_LINEAR_VELOCITY = %s" % fmt(default_lin_vel))
    w("MAX_LINEAR_VELOCITY = %s" % fmt(max_lin_vel))
    w("DEFAULT_LINEAR_ACCELERATION = %s" % fmt(max_lin_acc))
    w("MAX_LINEAR_ACCELERATION = %s" % fmt(max_lin_acc))
    w("DEFAULT_ANGULAR_VELOCITY = %s" % fmt(default_ang_vel))
    w("MAX_ANGULAR_VELOCITY = %s" % fmt(max_ang_vel))
    w("DEFAULT_ANGULAR_ACCELERATION = %s" % fmt(max_ang_acc))
    w("MAX_ANGULAR_ACCELERATION = %s" % fmt(max_ang_acc))
    w("# no POSITION_FILE: every start begins at all-zero joint positions")
    w("# blending / naive-cam tolerance (G64 without P, ARC_BLEND_*) left at defaults")
    w("")
    for i, (a, d) in enumerate(axes.items()):
        w("[AXIS_%s]" % a)
        w("MIN_LIMIT = %s" % fmt(d["min"]))
        w("MAX_LIMIT = %s" % fmt(d["max"]))
        w("MAX_VELOCITY = %s" % fmt(d["vel"]))
        w("MAX_ACCELERATION = %s" % fmt(d["acc"]))
        w("")
        w("[JOINT_%d]" % i)
        w("TYPE = %s" % ("LINEAR" if a in LINEAR else "ANGULAR"))
        # joint limits == axis limits (check_config.tcl requires the joint
        # range to contain the axis range for trivkins)
        w("MIN_LIMIT = %s" % fmt(d["min"]))
        w("MAX_LIMIT = %s" % fmt(d["max"]))
        w("MAX_VELOCITY = %s" % fmt(d["vel"]))
        w("MAX_ACCELERATION = %s" % fmt(d["acc"]))
        w("BACKLASH = 0.0")
        # loopback => following error is always 0, keep generous values anyway
        w("FERROR = 10.0")
        w("MIN_FERROR = 10.0")
        # Immediate homing: HOME_SEARCH_VEL = 0 and HOME_LATCH_VEL = 0 make
        # motion just set the joint position to HOME (no switches needed).
        # A HOME_SEQUENCE on every joint is what makes "home all" (home(-1)) work.
        w("HOME = %s" % fmt(d["home"]))
        w("HOME_OFFSET = %s" % fmt(d["home"]))
        w("HOME_SEARCH_VEL = 0.0")
        w("HOME_LATCH_VEL = 0.0")
        w("HOME_USE_INDEX = NO")
        w("HOME_IGNORE_LIMITS = NO")
        w("HOME_SEQUENCE = 0")
        w("")
    return "\n".join(out)


def make_hal(axes, depth, tcp=None):
    letters = "".join(axes)
    n = len(letters)
    cfg = "f" * n + "ss"    # joint positions, program-line (s32), motion-type (s32)
    out = []
    w = out.append
    w("# Generated by machine_config.py: simulated %d-joint machine and sampler" % n)
    w("")
    w("# kinematics and motion controller (tpmod/homemod are loaded by the linuxcnc script)")
    w("loadrt [KINS]KINEMATICS")
    w("loadrt [EMCMOT]EMCMOT servo_period_nsec=[EMCMOT]SERVO_PERIOD num_joints=[KINS]JOINTS")
    w("")
    w("# realtime sampler: one FIFO, columns = %s" % cfg)
    w("#   0..%d joint.N.pos-cmd (%s), %d motion.program-line, %d motion.motion-type" % (n - 1, letters, n, n + 1))
    w("loadrt sampler depth=%d cfg=%s" % (depth, cfg))
    w("")
    if tcp:
        w("# switchable kinematics: M68 E%d Q1 = TCP (%s), Q0 = identity" % (tcp["switch_aout"], tcp["module"]))
        w("net kinstype-select motion.analog-out-%02d => motion.switchkins-type" % tcp["switch_aout"])
        w("# pivots: x/y/z-rot-point = C axis pivot, offsets = tilt pivot - C pivot (part origin: G54)")
        for pin, v in tcp["pins"].items():
            w("setp %s.%s %s" % (tcp["module"], pin, fmt(v)))
        w("")
    w("addf motion-command-handler servo-thread")
    w("addf motion-controller servo-thread")
    w("# sampler runs after motion-controller: it sees this period's new commands")
    w("addf sampler.0 servo-thread")
    w("")
    w("# sampling is switched on by sim_display.py right before the program runs")
    w("setp sampler.0.enable 0")
    w("")
    w("# position loopback: commanded motor position is the feedback (perfect servo)")
    for i, a in enumerate(letters):
        w("net %s-motor-pos joint.%d.motor-pos-cmd => joint.%d.motor-pos-fb" % (a.lower(), i, i))
    w("")
    w("# sample joint.N.pos-cmd (joint = machine axis coordinates; for tcp the tip follows")
    w("# from the joints with the profile's forward kinematics);")
    w("# motor-pos-cmd would be shifted by the motor offset set at homing")
    w("# whenever HOME/HOME_OFFSET are not 0")
    for i, a in enumerate(letters):
        w("net %s-pos-cmd joint.%d.pos-cmd => sampler.0.pin.%d" % (a.lower(), i, i))
    w("")
    w("net program-line motion.program-line => sampler.0.pin.%d" % n)
    w("net motion-type  motion.motion-type  => sampler.0.pin.%d" % (n + 1))
    w("")
    w("# estop loopback: the machine can be switched on without external chain")
    w("net estop-loop iocontrol.0.user-enable-out => iocontrol.0.emc-enable-in")
    w("")
    w("# tool change loopbacks: M6 completes immediately")
    w("net tool-prep-loop   iocontrol.0.tool-prepare => iocontrol.0.tool-prepared")
    w("net tool-change-loop iocontrol.0.tool-change  => iocontrol.0.tool-changed")
    w("")
    return "\n".join(out)


def main(argv=None):
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("outdir", help="folder to write sim.ini, sim.hal, tool.tbl into")
    p.add_argument("--profile", required=True, help="the maam machine profile (JSON)")
    p.add_argument("--k", type=float, default=1.0, help="time scale factor: vel*K, acc*K^2 (default 1)")
    p.add_argument("--display", default=os.path.join(here, "sim_display.py"),
                   help="display program (absolute path, must be executable)")
    p.add_argument("--depth", type=int, default=DEFAULT_DEPTH,
                   help="sampler FIFO depth in samples (default %d)" % DEFAULT_DEPTH)
    args = p.parse_args(argv)
    if args.k <= 0:
        sys.exit("--k must be > 0")
    profile_limits, name, profile = profile_axes(args.profile)
    axes = build_axes(profile_limits, args.k)
    tcp = tcp_kinematics(profile, "".join(axes))
    os.makedirs(args.outdir, exist_ok=True)
    with open(os.path.join(args.outdir, "sim.ini"), "w") as f:
        f.write(make_ini(axes, os.path.abspath(args.display), args.k, name, tcp) + "\n")
    with open(os.path.join(args.outdir, "sim.hal"), "w") as f:
        f.write(make_hal(axes, args.depth, tcp) + "\n")
    with open(os.path.join(args.outdir, "tool.tbl"), "w") as f:
        f.write("T1 P1 D0.0 Z0.0 ;dummy tool\n")
    # A fresh parameter file each time: milltask saves offsets into it on exit, which would leak
    # into the next run.
    # For tcp the part origin is the G54 offset (#5220 = 1: G54 active, #5221-#5223 its X Y Z).
    with open(os.path.join(args.outdir, "sim.var"), "w") as f:
        if tcp:
            f.write("5220\t1.000000\n")
            for i, v in enumerate(tcp["g54"]):
                f.write("%d\t%.6f\n" % (5221 + i, v))
    with open(os.path.join(args.outdir, "machine.json"), "w") as f:
        json.dump({"k": args.k, "servo_period_ns": SERVO_PERIOD_NS,
                   "sampler_columns": list(axes) + ["program_line", "motion_type"], "axes": axes,
                   "tcp": tcp}, f, indent=1)
    print(os.path.join(os.path.abspath(args.outdir), "sim.ini"))


if __name__ == "__main__":
    main()
