#!/usr/bin/env python3
"""Cost against size: maam-plan's whole process (collision on, the defaults otherwise) on the
generated large prints (maam-fixtures large) and the shared reference models, each in its own
process so its peak resident memory is its own. Writes the runs as JSON, a Markdown table and an
SVG of waypoints against seconds and against peak memory, log-log.

  bench/cost_curve.py --build build [--sizes 10000,40000,...] [--prone 0,0.5,0.9] [--merge JSON...]
                      [--models DIR] [--work DIR] [--repeat N] [--json F] [--svg F] [--table F]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
SHARED = [("simple_curve", "z"), ("model_1", "z"), ("model_2", "z"), ("freeform", "z"), ("bunnyHead", "y")]


def run_measured(cmd):
    """Wall seconds and peak resident memory (MiB) of one process."""
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.monotonic() - t0
    err = proc.stderr.read().decode("utf-8", "replace")
    proc.stderr.close()
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        raise SystemExit(f"cost_curve: {' '.join(cmd)} exited with {code}: {err.strip()[-400:]}")
    return wall, usage.ru_maxrss / 1024.0  # ru_maxrss is in KiB on Linux


def plan(build, machine, folder, up, work, name, repeat):
    out = os.path.join(work, name)
    cmd = [os.path.join(build, "maam-plan"), "--input", folder, "--machine", machine, "--up-axis", up,
           "--output", out + ".gcode", "--report", out + ".json", "--quiet"]
    walls, peaks = [], []
    for _ in range(repeat):
        wall, peak = run_measured(cmd)
        walls.append(wall)
        peaks.append(peak)
    report = json.load(open(out + ".json"))
    os.remove(out + ".gcode")
    c = report["collision"]
    waypoints = report["waypoints"]["read"]
    checks = max(1, c.get("pose_checks", 0))
    return {
        "name": name, "waypoints": waypoints, "wall_s": sorted(walls)[len(walls) // 2], "walls_s": walls,
        "peak_mib": max(peaks), "timings_s": report["timings_s"], "memory_mib": report.get("memory_mib", {}),
        "breaks": report["breaks"]["count"], "breaks_per_1000": report["breaks"]["per_1000_waypoints"],
        "breaks_for_collision": c.get("breaks_for_collision", 0),
        "colliding_edges_printed": c.get("colliding_edges_printed", 0),
        "pose_checks": c.get("pose_checks", 0), "poses_passed_to_fcl": c.get("poses_passed_to_fcl", 0),
        "poses_decided_early_share": c.get("poses_decided_early_share", 0.0),
        "colliding_share": (c.get("poses_colliding_early", 0) + c.get("poses_colliding_by_platform_test", 0)
                            + c.get("poses_confirmed_colliding_by_fcl", 0)) / checks,
        "waypoints_needing_variants": c.get("waypoints_needing_variants", 0), "unavoidable": c.get("unavoidable", 0),
        "outside_band_share": report.get("before_after", {}).get("planned", {}).get("out_of_band_share"),
    }


def svg(runs, path):
    """Two log-log panels: waypoints against wall seconds and against peak MiB."""
    series = {}
    for r in runs:
        series.setdefault(r["series"], []).append(r)
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]
    width, height, pad = 460, 340, 56
    xs = [r["waypoints"] for r in runs]
    panels = [("wall_s", "whole process [s]"), ("peak_mib", "peak resident memory [MiB]")]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * width}" height="{height + 40}" '
           f'font-family="sans-serif" font-size="11">']
    for p, (key, label) in enumerate(panels):
        ys = [r[key] for r in runs]
        x0, x1 = math.floor(math.log10(min(xs))), math.ceil(math.log10(max(xs)))
        y0, y1 = math.floor(math.log10(min(ys))), math.ceil(math.log10(max(ys)))
        if y1 == y0:
            y1 += 1
        left = p * width + pad

        def px(x):
            return left + (math.log10(x) - x0) / (x1 - x0) * (width - 1.5 * pad)

        def py(y):
            return height - pad + 20 - (math.log10(y) - y0) / (y1 - y0) * (height - 1.5 * pad)

        out.append(f'<rect x="{left}" y="{py(10 ** y1)}" width="{px(10 ** x1) - left}" '
                   f'height="{py(10 ** y0) - py(10 ** y1)}" fill="none" stroke="#444"/>')
        for e in range(x0, x1 + 1):
            out.append(f'<line x1="{px(10 ** e)}" x2="{px(10 ** e)}" y1="{py(10 ** y0)}" y2="{py(10 ** y1)}" stroke="#ddd"/>')
            out.append(f'<text x="{px(10 ** e)}" y="{py(10 ** y0) + 14}" text-anchor="middle">1e{e}</text>')
        for e in range(y0, y1 + 1):
            out.append(f'<line x1="{left}" x2="{px(10 ** x1)}" y1="{py(10 ** e)}" y2="{py(10 ** e)}" stroke="#ddd"/>')
            out.append(f'<text x="{left - 4}" y="{py(10 ** e) + 4}" text-anchor="end">{10 ** e:g}</text>')
        out.append(f'<text x="{left + (width - 1.5 * pad) / 2}" y="{height + 30}" text-anchor="middle">waypoints</text>')
        out.append(f'<text x="{left}" y="{py(10 ** y1) - 8}">{label}</text>')
        for i, (name, rs) in enumerate(sorted(series.items())):
            colour = colours[i % len(colours)]
            rs = sorted(rs, key=lambda r: r["waypoints"])
            if len(rs) > 1 and not name.startswith("shared"):
                pts = " ".join(f"{px(r['waypoints']):.1f},{py(r[key]):.1f}" for r in rs)
                out.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" stroke-width="1.5"/>')
            for r in rs:
                out.append(f'<circle cx="{px(r["waypoints"]):.1f}" cy="{py(r[key]):.1f}" r="3" fill="{colour}">'
                           f'<title>{r["name"]}: {r["waypoints"]} waypoints, {r[key]:.3g}</title></circle>')
            if p == 0:
                out.append(f'<text x="{left + 8}" y="{py(10 ** y1) + 16 + 14 * i}" fill="{colour}">{name}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def table(runs):
    rows = ["| input | waypoints | whole process [s] | plan [s] | peak [MiB] | waypoints/s | breaks /1000 "
            "(for collision) | colliding edges printed | poses colliding | needing variants | Embree decided | outside band |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        rows.append(f"| {r['name']} | {r['waypoints']:,} | {r['wall_s']:.2f} | {r['timings_s']['plan']:.2f} | "
                    f"{r['peak_mib']:.0f} | {r['waypoints'] / r['wall_s']:,.0f} | {r['breaks_per_1000']:.2f} "
                    f"({r['breaks_for_collision']}) | {r['colliding_edges_printed']} | {100 * r['colliding_share']:.1f} % | "
                    f"{r['waypoints_needing_variants']:,} | {100 * r['poses_decided_early_share']:.0f} % | "
                    f"{100 * (r['outside_band_share'] or 0):.3f} % |")
    return "\n".join(rows) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(SOURCE, "build"))
    ap.add_argument("--machine", default=os.path.join(SOURCE, "machine_profiles", "reference_platform_bc.json"))
    ap.add_argument("--sizes", default="10000,40000,160000,650000,2000000")
    ap.add_argument("--prone", default="0,0.5,0.9")
    ap.add_argument("--models", default=os.path.join(SOURCE, "..", "shared", "datasets", "maam-reference", "models"))
    ap.add_argument("--work", default=os.path.join(SOURCE, "build", "cost_curve"))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--json")
    ap.add_argument("--svg")
    ap.add_argument("--table")
    ap.add_argument("--merge", nargs="+", metavar="JSON", help="draw and tabulate earlier runs' JSON files, run nothing")
    args = ap.parse_args()
    if args.merge:
        runs = [r for f in args.merge for r in json.load(open(f))]
        finish(args, runs)
        return
    os.makedirs(args.work, exist_ok=True)
    runs = []
    for prone in [float(p) for p in args.prone.split(",") if p]:
        for size in [int(s) for s in args.sizes.split(",") if s]:
            name = f"large {size // 1000}k prone {prone:g}"
            folder = os.path.join(args.work, f"large_{size}_{prone:g}")
            if not os.path.isdir(os.path.join(folder, "waypoint")):
                subprocess.run([os.path.join(args.build, "maam-fixtures"), "large", folder, "--waypoints", str(size),
                                "--prone", str(prone)], check=True, stdout=subprocess.DEVNULL)
            r = plan(args.build, args.machine, os.path.join(folder, "waypoint"), "z", args.work, f"large_{size}_{prone:g}",
                     args.repeat)
            r.update(name=name, series=f"large, prone {prone:g}")
            runs.append(r)
            print(f"cost_curve: {name}: {r['wall_s']:.2f} s, {r['peak_mib']:.0f} MiB", file=sys.stderr)
    if os.path.isdir(args.models):
        for model, up in SHARED:
            folder = os.path.join(args.models, model, "waypoint")
            if not os.path.isdir(folder):
                print(f"cost_curve: {folder} absent: {model} skipped", file=sys.stderr)
                continue
            r = plan(args.build, args.machine, folder, up, args.work, model, args.repeat)
            r.update(series="shared models")
            runs.append(r)
            print(f"cost_curve: {model}: {r['wall_s']:.2f} s, {r['peak_mib']:.0f} MiB", file=sys.stderr)
    else:
        print(f"cost_curve: {args.models} absent: the shared models are skipped", file=sys.stderr)
    finish(args, runs)


def finish(args, runs):
    if args.json:
        json.dump(runs, open(args.json, "w"), indent=1)
    if args.svg and runs:
        svg(runs, args.svg)
    text = table(runs)
    if args.table:
        open(args.table, "w").write(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
