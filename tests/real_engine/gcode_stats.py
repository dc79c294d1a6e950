#!/usr/bin/env python3
"""Counts in a G-code file, for comparing the engine's own output with maam's.

    gcode_stats.py FILE.gcode   -> JSON on stdout

An extruding move is a G0-G3 line that advances E (absolute mode: above the last E; relative
mode: a positive E) and names some axis besides E and F; an E-only advance (unretract) is a prime.
The E mode follows M82/M83, G90/G91 (Marlin: G90/G91 set E too) and G92 E resets. The extruded
extent is the box around the start and end points of the extruding moves, where X Y Z are all
known (absolute positioning, the host's coordinates).
"""

import json
import re
import sys

WORD = re.compile(r"([A-Za-z])\s*([-+]?(?:\d+\.?\d*|\.\d+))")


def stats(path):
    lines = extruding = primes = layers = 0
    total_e = 0.0
    e_pos = 0.0
    relative = False
    first_maam = None
    pos = [None, None, None]
    relative_xyz = False
    lo = [float("inf")] * 3
    hi = [float("-inf")] * 3
    with open(path, encoding="utf-8", errors="replace") as f:
        for raw in f:
            lines += 1
            line = raw.split(";", 1)[0].strip()
            if raw.startswith(";LAYER:"):
                layers += 1
            if first_maam is None and raw.startswith("; maam"):
                first_maam = raw.strip()
            if not line:
                continue
            words = WORD.findall(line)
            if not words:
                continue
            code = (words[0][0].upper(), words[0][1])
            rest = {k.upper(): float(v) for k, v in words[1:]}
            if code == ("G", "90"):
                relative_xyz = False
            elif code == ("G", "91"):
                relative_xyz = True
            if code == ("M", "82") or code == ("G", "90"):
                relative = False
            elif code == ("M", "83") or code == ("G", "91"):
                relative = True
            elif code == ("G", "92") and "E" in rest:
                e_pos = rest["E"]
            elif code[0] == "G" and code[1] in ("0", "1", "2", "3", "00", "01", "02", "03"):
                before = list(pos)
                for i, k in enumerate("XYZ"):
                    if k in rest:
                        pos[i] = None if relative_xyz else rest[k]
                if "E" not in rest:
                    continue
                e = rest["E"]
                advance = e if relative else e - e_pos
                if not relative:
                    e_pos = e
                if advance > 0:
                    if any(k not in ("E", "F") for k in rest):
                        extruding += 1
                        total_e += advance
                        for p in (before, pos):
                            if None not in p:
                                lo = [min(a, b) for a, b in zip(lo, p)]
                                hi = [max(a, b) for a, b in zip(hi, p)]
                    else:
                        primes += 1
    extent = {"min": lo, "max": hi} if extruding and lo[0] <= hi[0] else None
    return {"lines": lines, "extruding_moves": extruding, "total_e": round(total_e, 6), "primes": primes,
            "layer_comments": layers, "first_maam_comment": first_maam, "extruded_extent": extent}


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: gcode_stats.py FILE.gcode", file=sys.stderr)
        sys.exit(2)
    try:
        print(json.dumps(stats(sys.argv[1]), sort_keys=True))
    except OSError as e:
        print(f"gcode_stats.py: {e}", file=sys.stderr)
        sys.exit(2)
