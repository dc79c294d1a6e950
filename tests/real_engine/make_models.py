#!/usr/bin/env python3
"""Test models for the real-engine tests, written as STL by the project's own code.

    make_models.py cube --size 20 --output cube.stl [--ascii]

A cube is 12 triangles with outward normals (counter-clockwise seen from outside), its lower
corner at the origin; the frontend places it on the plate as Cura would.
"""

import argparse
import struct
import sys


def cube(size):
    s = float(size)
    v = [(x * s, y * s, z * s) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    idx = lambda x, y, z: x * 4 + y * 2 + z  # noqa: E731
    # Each face as two triangles, wound counter-clockwise when seen from outside.
    quads = [
        (idx(0, 0, 0), idx(0, 1, 0), idx(1, 1, 0), idx(1, 0, 0)),  # bottom, -z
        (idx(0, 0, 1), idx(1, 0, 1), idx(1, 1, 1), idx(0, 1, 1)),  # top, +z
        (idx(0, 0, 0), idx(1, 0, 0), idx(1, 0, 1), idx(0, 0, 1)),  # front, -y
        (idx(0, 1, 0), idx(0, 1, 1), idx(1, 1, 1), idx(1, 1, 0)),  # back, +y
        (idx(0, 0, 0), idx(0, 0, 1), idx(0, 1, 1), idx(0, 1, 0)),  # left, -x
        (idx(1, 0, 0), idx(1, 1, 0), idx(1, 1, 1), idx(1, 0, 1)),  # right, +x
    ]
    tris = []
    for a, b, c, d in quads:
        tris.append((v[a], v[b], v[c]))
        tris.append((v[a], v[c], v[d]))
    return tris


def normal(t):
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    ux, uy, uz = bx - ax, by - ay, bz - az
    wx, wy, wz = cx - ax, cy - ay, cz - az
    n = (uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx)
    length = sum(c * c for c in n) ** 0.5
    return tuple(c / length for c in n) if length > 0 else (0.0, 0.0, 0.0)


def write_binary(path, name, tris):
    with open(path, "wb") as f:
        f.write(name.encode("ascii")[:80].ljust(80, b"\0"))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", *normal(t)))
            for p in t:
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def write_ascii(path, name, tris):
    with open(path, "w", encoding="ascii") as f:
        f.write(f"solid {name}\n")
        for t in tris:
            f.write("  facet normal %.6e %.6e %.6e\n    outer loop\n" % normal(t))
            for p in t:
                f.write("      vertex %.6e %.6e %.6e\n" % p)
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", choices=("cube",))
    ap.add_argument("--size", type=float, default=20.0, help="edge length in mm")
    ap.add_argument("--output", required=True)
    ap.add_argument("--ascii", action="store_true", help="ASCII instead of binary STL")
    args = ap.parse_args(argv)
    if args.size <= 0:
        ap.error(f"--size {args.size}: must be positive")
    tris = cube(args.size)
    (write_ascii if args.ascii else write_binary)(args.output, f"maam {args.model}", tris)
    print(f"{args.output}: {args.model}, {len(tris)} triangles", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
