#!/usr/bin/python3
"""Writes a program that runs K times faster on a configuration made with machine_config.py --k K.

Usage: scale_feed.py IN.ngc OUT.ngc --k K

Every F word is multiplied by K (mm/min, or inverse time under G93: both mean K times faster), and
every G4 dwell's P divided by K. Comments, G64 P (a tolerance, not a time) and the rest stay.
"""
import argparse
import re
import sys

WORD = re.compile(r"([A-Za-z])\s*([-+]?(?:\d+\.?\d*|\.\d+))")


def scale_line(line, k):
    code, sep, comment = line.partition(";")
    parts, pos = [], 0
    for m in re.finditer(r"\([^)]*\)", code):  # parenthesised comments stay as they are
        parts.append((code[pos:m.start()], True))
        parts.append((m.group(0), False))
        pos = m.end()
    parts.append((code[pos:], True))
    dwell = re.search(r"\bG0*4(?![\d.])", "".join(t for t, words in parts if words), re.IGNORECASE) is not None

    def scale(m):
        letter, value = m.group(1), float(m.group(2))
        if letter in "Ff":
            return f"{letter}{value * k:.6f}"
        if letter in "Pp" and dwell:
            return f"{letter}{value / k:.6f}"
        return m.group(0)

    return "".join(WORD.sub(scale, t) if words else t for t, words in parts) + sep + comment


def main():
    p = argparse.ArgumentParser()
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("--k", type=float, required=True)
    a = p.parse_args()
    if a.k <= 0:
        sys.exit("--k must be > 0")
    with open(a.input) as f, open(a.output, "w") as out:
        for line in f:
            out.write(scale_line(line.rstrip("\n"), a.k) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
