#!/usr/bin/python3
"""Analyse a halsampler file written by the simulation.

Line format (halsampler -t, sampler cfg "f" per joint and "ss"):
    sample_num <joint positions> program_line motion_type
one line per servo period (1 ms).  halsampler writes a line "overrun" if the
FIFO overflowed (samples lost).

Reports:
  * sample count, gaps in sample numbers, overruns
  * motion span: first to last servo period in which any joint moved
    (= machine time of the program, excluding the few ms between enabling
    the sampler and the first motion)
  * per program-line time = number of samples carrying that line number
    (within the motion span), and whether line numbers are non-decreasing
Usage: analyze_samples.py SAMPLES [--period 0.001] [--json OUT] [--lines N]
"""

import argparse
import json
import sys
from collections import OrderedDict


def load(path):
    nums, pos, lines, mtypes = [], [], [], []
    overruns = 0
    with open(path) as f:
        for raw in f:
            parts = raw.split()
            if not parts:
                continue
            if parts[0] == "overrun":
                overruns += 1
                continue
            nums.append(int(parts[0]))
            pos.append(tuple(float(v) for v in parts[1:-2]))
            lines.append(int(parts[-2]))
            mtypes.append(int(parts[-1]))
    return nums, pos, lines, mtypes, overruns


def analyse(path, period=0.001, eps=1e-9):
    nums, pos, lines, mtypes, overruns = load(path)
    n = len(nums)
    res = OrderedDict(samples=n, overrun_lines=overruns, period_s=period)
    gaps = sum(1 for a, b in zip(nums, nums[1:]) if b != a + 1)
    res["sample_num_gaps"] = gaps
    res["sample_num_first_last"] = [nums[0], nums[-1]] if n else None
    res["enabled_time_s"] = round(n * period, 6)
    # sample i "moves" if its position differs from sample i-1
    moving = [False] + [any(abs(a - b) > eps for a, b in zip(pos[i], pos[i - 1]))
                        for i in range(1, n)]
    idx = [i for i, m in enumerate(moving) if m]
    if not idx:
        res["motion_time_s"] = 0.0
        return res, []
    first, last = idx[0], idx[-1]
    res["first_motion_sample"] = first
    res["last_motion_sample"] = last
    res["motion_time_s"] = round((last - first + 1) * period, 6)
    res["idle_periods_inside_motion"] = (last - first + 1) - len(idx)
    per_line = OrderedDict()
    for i in range(first, last + 1):
        per_line[lines[i]] = per_line.get(lines[i], 0) + 1
    # sequence of distinct consecutive line numbers; motion.program-line is 0
    # when no program motion is active (e.g. the last 1-2 periods of the
    # final deceleration), so 0 is left out of the monotonicity check
    seq = [ln for i, ln in enumerate(lines[first:last + 1])
           if ln != 0 and (i == 0 or ln != lines[first + i - 1])]
    res["distinct_lines"] = len(per_line)
    res["line_changes"] = len(seq) - 1
    res["lines_non_decreasing"] = all(b >= a for a, b in zip(seq, seq[1:]))
    res["line_first_last"] = [seq[0], seq[-1]]
    res["motion_type_counts"] = {str(t): mtypes[first:last + 1].count(t)
                                 for t in sorted(set(mtypes[first:last + 1]))}
    res["final_position"] = list(pos[-1])
    table = [(ln, cnt, round(cnt * period, 6)) for ln, cnt in per_line.items()]
    return res, table


def main():
    p = argparse.ArgumentParser()
    p.add_argument("samples")
    p.add_argument("--period", type=float, default=0.001)
    p.add_argument("--json", help="write summary + per-line table as JSON")
    p.add_argument("--lines", type=int, default=8, help="per-line rows to print")
    a = p.parse_args()
    res, table = analyse(a.samples, a.period)
    for k, v in res.items():
        print("%-28s %s" % (k, v))
    if table and a.lines:
        print("line  samples  seconds   (first %d lines)" % a.lines)
        for row in table[:a.lines]:
            print("%5d %8d %9.3f" % row)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"summary": res, "per_line": table}, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
