#!/usr/bin/env python3
"""A window of a machine G-code file as a program of its own, for a short controller run.

    gcode_window.py IN.gcode OUT.ngc --first LINE --count N [--scale K]

OUT holds IN's lines before its first move (units, modes, the extruder axis's G92, the
kinematics switch), a G0 to where the machine stands before line LINE (every axis word the file
has used), N lines from LINE on, and M2. With --scale K every F word is multiplied by K (the
simulation then runs K times faster: machine_config.py --k K). Lines map back to IN's by
out_line - header_lines + LINE - 1; the mapping is written to OUT.map.json.
"""

import argparse
import json
import re
import sys

WORD = re.compile(r"([A-Za-z])\s*([-+]?(?:\d+\.?\d*|\.\d+))")
AXES = "XYZABCUVW"


def code_of(line):
    return line.split(";", 1)[0].split("(", 1)[0]


def scale_f(line, k):
    if k == 1.0:
        return line
    code, sep, comment = line.partition(";")
    code = re.sub(r"([Ff])\s*([-+]?(?:\d+\.?\d*|\.\d+))", lambda m: "F%.6f" % (float(m.group(2)) * k), code)
    return code + sep + comment


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--first", type=int, required=True, help="1-based line of IN the window starts at")
    ap.add_argument("--count", type=int, required=True)
    ap.add_argument("--scale", type=float, default=1.0)
    a = ap.parse_args()
    lines = open(a.input, encoding="utf-8").read().splitlines()
    if not 1 <= a.first <= len(lines):
        sys.exit(f"{a.input}: --first {a.first} is not a line of the file ({len(lines)} lines)")
    header, pos, first_move = [], {}, None
    for i, raw in enumerate(lines[: a.first - 1]):
        words = WORD.findall(code_of(raw))
        g = [float(v) for k, v in words if k.upper() == "G"]
        moves = any(x in (0, 1) for x in g) or (not g and any(k.upper() in AXES for k, _ in words))
        if first_move is None and moves and any(k.upper() in AXES for k, _ in words):
            first_move = i
        if first_move is None:
            header.append(raw)
        for k, v in words:
            if k.upper() in AXES and not any(x in (92, 92.1) for x in g):
                pos[k.upper()] = float(v)
    if first_move is None:
        sys.exit(f"{a.input}: no move before line {a.first}")
    window = lines[a.first - 1: a.first - 1 + a.count]
    start = "G0 " + " ".join(f"{k}{pos[k]:.6f}" for k in AXES if k in pos)
    out = [scale_f(l, a.scale) for l in header] + [start] + [scale_f(l, a.scale) for l in window] + ["M2"]
    with open(a.output, "w", encoding="utf-8") as f:
        f.write("\n".join(out) + "\n")
    with open(a.output + ".map.json", "w") as f:
        json.dump({"input": a.input, "first": a.first, "count": len(window), "header_lines": len(header) + 1,
                   "scale": a.scale}, f)


if __name__ == "__main__":
    main()
