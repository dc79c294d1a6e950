#!/usr/bin/python3
"""Headless [DISPLAY] program for the simulation config (see machine_config.py).

LinuxCNC's `linuxcnc` script starts it as:  sim_display.py -ini INIFILE
and shuts LinuxCNC down as soon as it exits.  It must be run by Debian's
/usr/bin/python3 (the only interpreter that can import the `linuxcnc` module),
hence the explicit shebang.

Sequence: wait for task -> estop reset -> machine on -> home all -> auto mode
-> open program -> start halsampler + enable sampler -> run -> wait until the
interpreter is idle -> stop sampling, drain FIFO -> write result JSON -> exit.

Environment:
  MAAM_SIM_GCODE     G-code file to run (required)
  MAAM_SIM_RESULT    result JSON path (default: ./sim_result.json)
  MAAM_SIM_SAMPLES   halsampler output file (default: next to the result)
  MAAM_SIM_TIMEOUT   overall time limit in s for the program run (default 600)

Result JSON: status ("ok" | "error" | "timeout" | "exception"), errors (error
channel messages of error kind + our own failures), messages (text/display
kinds), wall times, sampler statistics.
"""

import json
import os
import subprocess
import sys
import time
import traceback

import linuxcnc

POLL = 0.01                      # s between status polls
STEP_TIMEOUT = 30.0              # s for each setup step (estop, on, home, ...)
DEBUG = bool(os.environ.get("MAAM_SIM_DEBUG"))   # log status transitions

ERROR_KINDS = (linuxcnc.NML_ERROR, linuxcnc.OPERATOR_ERROR)
KIND_NAMES = {
    linuxcnc.NML_ERROR: "NML_ERROR", linuxcnc.OPERATOR_ERROR: "OPERATOR_ERROR",
    linuxcnc.NML_TEXT: "NML_TEXT", linuxcnc.OPERATOR_TEXT: "OPERATOR_TEXT",
    linuxcnc.NML_DISPLAY: "NML_DISPLAY", linuxcnc.OPERATOR_DISPLAY: "OPERATOR_DISPLAY",
}


class SimFailure(Exception):
    """A step did not complete; status names the failure class."""

    def __init__(self, status, text):
        super().__init__(text)
        self.status = status


def log(msg):
    # stdout of the display ends up in the linuxcnc log written by run_sim.sh
    print("[sim_display %8.3f] %s" % (time.monotonic() - T0, msg), flush=True)


def halcmd(*args):
    """Run a halcmd command (same user as rtapi_app), return stdout."""
    r = subprocess.run(["halcmd"] + list(args), capture_output=True, text=True, timeout=10)
    if r.returncode != 0:
        raise SimFailure("error", "halcmd %s failed: %s" % (" ".join(args), r.stderr.strip()))
    return r.stdout.strip()


def process_running(name):
    """True if a (non-zombie) process with this command name exists."""
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % pid) as f:
                st = f.read()
        except OSError:
            continue
        comm = st[st.index("(") + 1:st.rindex(")")]
        if comm == name and st[st.rindex(")") + 2] != "Z":
            return True
    return False


class Sim:
    def __init__(self):
        self.errors = []         # error-kind messages (any of them => status error)
        self.messages = []       # informational messages
        self.stat = self.cmd = self.err = None
        self.ppid = os.getppid()  # the linuxcnc launcher script
        self.next_alive_check = 0.0
        self.task_seen = False    # milltask answered (it starts in the background)

    # ---- NML channels -------------------------------------------------
    def connect(self, timeout):
        """The NML buffers belong to linuxcncsvr, which is up before the
        display starts, but retry anyway."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                self.stat = linuxcnc.stat()
                self.cmd = linuxcnc.command()
                self.err = linuxcnc.error_channel()
                self.stat.poll()
                return
            except linuxcnc.error as e:
                if time.monotonic() > deadline:
                    raise SimFailure("error", "cannot connect to LinuxCNC NML: %s" % e)
                time.sleep(0.2)

    def check_alive(self):
        """The status buffer lives in linuxcncsvr's shared memory and simply
        goes stale if milltask dies or the launcher is killed, so without this
        check we would wait until the (long) run timeout."""
        now = time.monotonic()
        if now < self.next_alive_check:
            return
        self.next_alive_check = now + 1.0
        if os.getppid() != self.ppid:
            raise SimFailure("error", "linuxcnc launcher died")
        # milltask may legitimately not exist yet before it first answered
        for name in ("milltask", "rtapi_app") if self.task_seen else ("rtapi_app",):
            if not process_running(name):
                raise SimFailure("error", "%s is not running" % name)

    def poll(self):
        """Poll status and drain the error channel (call in every loop)."""
        self.check_alive()
        self.stat.poll()
        while True:
            m = self.err.poll()
            if not m:
                break
            kind, text = m
            entry = {"t": round(time.monotonic() - T0, 3),
                     "kind": KIND_NAMES.get(kind, str(kind)), "text": text}
            (self.errors if kind in ERROR_KINDS else self.messages).append(entry)
            log("%s: %s" % (entry["kind"], text))
        return self.stat

    def wait_for(self, cond, timeout, what, resend=None, resend_every=1.0):
        """Poll until cond(stat) is true. Optionally re-send a command every
        resend_every seconds (needed while milltask is still starting)."""
        deadline = time.monotonic() + timeout
        next_send = 0.0
        while True:
            now = time.monotonic()
            if resend and now >= next_send:
                resend()
                next_send = now + resend_every
            s = self.poll()
            if cond(s):
                return
            if now > deadline:
                raise SimFailure("timeout", "timeout (%.0fs) waiting for %s" % (timeout, what))
            time.sleep(POLL)

    # ---- steps ----------------------------------------------------------
    def machine_on(self):
        # milltask is started in the background by the linuxcnc script and can
        # still be initialising when we get here: keep re-sending ESTOP_RESET
        # until the status shows it.
        self.wait_for(lambda s: s.task_state in (linuxcnc.STATE_ESTOP_RESET, linuxcnc.STATE_ON),
                      STEP_TIMEOUT, "estop reset",
                      resend=lambda: self.cmd.state(linuxcnc.STATE_ESTOP_RESET))
        self.task_seen = True
        log("estop reset")
        self.wait_for(lambda s: s.task_state == linuxcnc.STATE_ON, STEP_TIMEOUT, "machine on",
                      resend=lambda: self.cmd.state(linuxcnc.STATE_ON))
        log("machine on")

    def home_all(self):
        njoints = self.stat.joints
        self.wait_for(lambda s: s.task_mode == linuxcnc.MODE_MANUAL, STEP_TIMEOUT, "manual mode",
                      resend=lambda: self.cmd.mode(linuxcnc.MODE_MANUAL))
        # homing needs joint (free) mode, not teleop
        self.cmd.teleop_enable(0)
        self.cmd.wait_complete(5.0)
        self.cmd.home(-1)               # -1 = all joints, in HOME_SEQUENCE order
        self.cmd.wait_complete(5.0)
        self.wait_for(lambda s: all(s.homed[:njoints]), STEP_TIMEOUT, "all joints homed")
        log("homed %d joints, position %s" % (njoints, self.stat.joint_position[:njoints]))

    def open_program(self, path):
        self.wait_for(lambda s: s.task_mode == linuxcnc.MODE_AUTO, STEP_TIMEOUT, "auto mode",
                      resend=lambda: self.cmd.mode(linuxcnc.MODE_AUTO))
        self.cmd.program_open(path)
        self.cmd.wait_complete(STEP_TIMEOUT)
        self.wait_for(lambda s: s.file == path, STEP_TIMEOUT, "program open")
        log("opened %s" % path)

    def run_program(self, timeout):
        """Start the program, wait until it has finished.

        NOTE: do not call wait_complete() after AUTO_RUN: the task reports the
        AUTO_RUN command as RCS_EXEC until the whole program is done, so
        wait_complete() blocks for the program duration (or times out).
        Instead we compare the status echo serial with our command's serial:
        finished = task has seen our command (echo_serial_number >= serial),
        command no longer executing (state != RCS_EXEC), interpreter idle.
        """
        self.cmd.auto(linuxcnc.AUTO_RUN, 0)     # 0 = start at line 0
        serial = self.cmd.serial
        deadline = time.monotonic() + timeout
        last = None
        while True:
            s = self.poll()
            if DEBUG:
                cur = (s.interp_state, s.exec_state, s.state, s.echo_serial_number,
                       s.motion_line, s.current_line, s.queue, s.inpos)
                if cur[:4] != (last or (None,) * 4)[:4]:
                    log("interp=%d exec=%d rcs=%d echo=%d motion_line=%d current_line=%d "
                        "queue=%d inpos=%d" % cur)
                last = cur
            if s.task_state != linuxcnc.STATE_ON:
                raise SimFailure("error", "machine left ON state during the run")
            seen = s.echo_serial_number >= serial
            if seen and s.state == linuxcnc.RCS_ERROR:
                raise SimFailure("error", "program run failed (RCS_ERROR)")
            if seen and s.state == linuxcnc.RCS_DONE and s.interp_state == linuxcnc.INTERP_IDLE:
                break
            if time.monotonic() > deadline:
                self.cmd.abort()
                raise SimFailure("timeout", "program did not finish within %.0fs" % timeout)
            time.sleep(POLL)
        # let late error messages arrive
        time.sleep(0.1)
        self.poll()


class Sampler:
    """halsampler (user space) copying the realtime sampler FIFO to a file."""

    def __init__(self, path):
        self.path = path
        self.proc = None

    def start(self):
        # -t: first column = sample number (lets us detect lost samples)
        self.proc = subprocess.Popen(["halsampler", "-t", self.path],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        time.sleep(0.2)
        if self.proc.poll() is not None:
            raise SimFailure("error", "halsampler exited: %s" % self.proc.stderr.read().decode())
        halcmd("setp", "sampler.0.sample-num", "0")
        halcmd("setp", "sampler.0.enable", "1")

    def stop(self):
        """Disable sampling, wait until halsampler drained the FIFO, stop it."""
        info = {}
        try:
            halcmd("setp", "sampler.0.enable", "0")
            deadline = time.monotonic() + 30
            while int(halcmd("getp", "sampler.0.curr-depth")) > 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(0.2)   # last lines written by halsampler
            info["fifo_left"] = int(halcmd("getp", "sampler.0.curr-depth"))
            info["overruns"] = int(halcmd("getp", "sampler.0.overruns"))
        finally:
            if self.proc and self.proc.poll() is None:
                self.proc.terminate()           # halsampler flushes its file on SIGTERM
                try:
                    self.proc.wait(5)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
        return info


def main():
    gcode = os.environ.get("MAAM_SIM_GCODE")
    result_path = os.environ.get("MAAM_SIM_RESULT", os.path.abspath("sim_result.json"))
    samples_path = os.environ.get("MAAM_SIM_SAMPLES",
                                  os.path.join(os.path.dirname(result_path), "samples.txt"))
    run_timeout = float(os.environ.get("MAAM_SIM_TIMEOUT", "600"))

    result = {"status": "exception", "gcode": gcode, "samples_file": samples_path,
              "errors": [], "messages": []}
    sim = Sim()
    sampler = Sampler(samples_path)
    wall_start = time.time()
    try:
        if not gcode or not os.path.isfile(gcode):
            raise SimFailure("error", "MAAM_SIM_GCODE not set or not a file: %r" % gcode)
        gcode = os.path.abspath(gcode)
        sim.connect(STEP_TIMEOUT)
        sim.machine_on()
        sim.home_all()
        sim.open_program(gcode)
        result["t_setup_s"] = round(time.monotonic() - T0, 3)
        sampler.start()
        t_run = time.monotonic()
        sim.run_program(run_timeout)
        result["t_program_wall_s"] = round(time.monotonic() - t_run, 3)
        s = sim.stat
        result["final_position"] = list(s.position[:6])
        result["final_joint_position"] = list(s.joint_position[:6])
        result["status"] = "error" if sim.errors else "ok"
    except SimFailure as e:
        result["status"] = e.status
        sim.errors.append({"t": round(time.monotonic() - T0, 3), "kind": "SIM", "text": str(e)})
        log("FAILED: %s" % e)
    except Exception as e:   # noqa: BLE001 - must always write a result
        result["status"] = "exception"
        sim.errors.append({"kind": "EXCEPTION", "text": traceback.format_exc()})
        log("EXCEPTION: %s" % e)
    finally:
        try:
            if sampler.proc:
                result["sampler"] = sampler.stop()
                if result["sampler"].get("overruns"):
                    sim.errors.append({"kind": "SIM", "text": "sampler FIFO overrun"})
                    result["status"] = "error"
        except Exception as e:   # noqa: BLE001
            sim.errors.append({"kind": "SIM", "text": "sampler stop failed: %s" % e})
        try:
            if sim.err:
                sim.poll()
        except Exception:        # noqa: BLE001
            pass
        result["errors"] = sim.errors
        result["messages"] = sim.messages
        result["wall_time_s"] = round(time.time() - wall_start, 3)
        tmp = result_path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(result, f, indent=1)
        os.replace(tmp, result_path)
        log("result: %s (%s)" % (result["status"], result_path))
    # Exiting makes the linuxcnc script shut everything down.
    return 0 if result["status"] == "ok" else 1


T0 = time.monotonic()

if __name__ == "__main__":
    sys.exit(main())
