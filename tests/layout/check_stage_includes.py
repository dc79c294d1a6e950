#!/usr/bin/env python3
"""Checks the planner's stage rules (planner/src/<stage>/README.md) on its includes.

Usage: check_stage_includes.py PLANNER_DIR. Prints every include a stage may not make and exits 1
when there is one.
"""
import pathlib
import re
import sys

# The shared values at the top that every stage may use.
SHARED = {"maam/error.hpp", "maam/geometry.hpp", "maam/waypoint.hpp", "maam/trajectory.hpp", "maam/version.hpp"}
# What each stage may include besides itself and the shared values: stages, or single headers.
ALLOWED = {
    "io": set(),
    "machine": {"maam/io/mesh.hpp"},
    "plan": {"machine", "maam/collision/collision.hpp"},
    "collision": {"io", "machine"},
    "gcode": {"io", "machine"},
    "report": {"io", "machine", "plan", "collision", "gcode"},
    "fixtures": {"io"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def stage_of(header: str):
    """The stage a project include belongs to: maam/<stage>/x.hpp or <stage>/x.hpp (private)."""
    parts = header.split("/")
    if parts[0] == "maam" and len(parts) == 3 and parts[1] in ALLOWED:
        return parts[1]
    if len(parts) == 2 and parts[0] in ALLOWED:
        return parts[0]
    return None


def main() -> int:
    planner = pathlib.Path(sys.argv[1])
    problems = []
    checked = 0
    for stage in ALLOWED:
        files = list((planner / "src" / stage).glob("*")) + list((planner / "include" / "maam" / stage).glob("*"))
        if not files:
            problems.append(f"{stage}: no files found under {planner}/src/{stage} or include/maam/{stage}")
        for path in files:
            if path.suffix not in (".hpp", ".cpp", ".in"):
                continue
            for header in INCLUDE.findall(path.read_text()):
                checked += 1
                other = stage_of(header)
                if header.startswith(("cura/", "maam/plugins/")) or header.endswith(".pb.h"):
                    problems.append(f"{path}: includes {header}: the planner never sees the wire")
                elif other == stage or header in SHARED or header in ALLOWED[stage] or other in ALLOWED[stage]:
                    continue
                elif header.startswith("maam/") or other:
                    problems.append(f"{path}: stage {stage} may not include {header}")
    # The pipelines at the top may include every stage, but not the wire either.
    for path in list((planner / "src").glob("*.cpp")) + list((planner / "include" / "maam").glob("*.hpp")):
        for header in INCLUDE.findall(path.read_text()):
            checked += 1
            if header.startswith(("cura/", "maam/plugins/")) or header.endswith(".pb.h"):
                problems.append(f"{path}: includes {header}: the planner never sees the wire")
    for p in problems:
        print(p)
    print(f"{checked} includes of {len(ALLOWED)} stages and the top checked, {len(problems)} not allowed")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
