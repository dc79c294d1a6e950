#!/usr/bin/env python3
"""LinuxCNC's sampled time per line against the executor's model of its planner, and the tip speed
the machine reached on every extruding line.

    compare_lines.py LINES.csv SUMMARY.json SAMPLED.csv --k K --band MIN MAX --target V [--skip N] [--json OUT]

LINES.csv: maam-gcode-lines on the program that ran (the model's time per line); SUMMARY.json:
analyze_samples.py on the run; SAMPLED.csv: maam-gcode-lines --samples on it (the tip path the
machine covered while it reported each line: a line's tip speed is that over its reported time). The run's times are K times the machine's
(machine_config.py --k K). The first N move lines (the positioning G0 and the ramp after it) and
the program's last two lines (it ends at rest) are left out of the per-line figures.
"""

import argparse
import csv
import json
import sys


def quantile(values, p):
    s = sorted(values)
    return s[int(p * (len(s) - 1))] if s else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("lines_csv")
    ap.add_argument("summary_json")
    ap.add_argument("sampled_csv")
    ap.add_argument("--k", type=float, default=1.0)
    ap.add_argument("--band", type=float, nargs=2, required=True)
    ap.add_argument("--target", type=float, required=True)
    ap.add_argument("--skip", type=int, default=3)
    ap.add_argument("--json")
    a = ap.parse_args()
    moves = [r for r in csv.DictReader(open(a.lines_csv))]
    sim = {int(l): s * a.k for l, _, s in json.load(open(a.summary_json))["per_line"]}
    tip = {int(r["line"]): float(r["tip_mm"]) for r in csv.DictReader(open(a.sampled_csv))}
    missing = [int(r["line"]) for r in moves if int(r["line"]) not in sim]
    inner = moves[a.skip:len(moves) - 2]
    errors, speeds, heavy, out_of_band = [], [], [], []
    machine = model = planned = 0.0
    for r in inner:
        line = int(r["line"])
        t_sim = sim.get(line, 0.0)
        machine += t_sim
        model += float(r["linuxcnc_s"])
        planned += float(r["time_s"])
        if r["extruding"] != "1" or t_sim <= 0.0:
            continue
        errors.append(abs(float(r["linuxcnc_s"]) - t_sim) / t_sim)
        v = tip.get(line, 0.0) / t_sim
        speeds.append(v)
        if float(r["rotary_deg"]) >= 1.5:
            heavy.append(v)
        if not a.band[0] * (1 - 1e-6) <= v <= a.band[1] * (1 + 1e-6):
            out_of_band.append({"line": line, "tip_speed_mm_s": round(v, 3)})
    result = {
        "lines": len(inner), "extruding_lines": len(speeds), "missing_lines": missing,
        "machine_s": round(machine, 3), "model_s": round(model, 3), "planned_s": round(planned, 3),
        "machine_over_planned": round(machine / planned, 4) if planned else None,
        "model_total_error": round(abs(model - machine) / machine, 5) if machine else None,
        "model_line_error_p50": round(quantile(errors, 0.5), 5), "model_line_error_p95": round(quantile(errors, 0.95), 5),
        "tip_speed_p5_p50_p95": [round(quantile(speeds, q), 3) for q in (0.05, 0.5, 0.95)],
        "p5_over_target": round(quantile(speeds, 0.05) / a.target, 4) if speeds else None,
        "rotary_heavy_lines": len(heavy), "rotary_heavy_median_mm_s": round(quantile(heavy, 0.5), 3) if heavy else None,
        "out_of_band": out_of_band,
    }
    text = json.dumps(result, indent=1)
    if a.json:
        open(a.json, "w").write(text + "\n")
    print(text)


if __name__ == "__main__":
    sys.exit(main())
