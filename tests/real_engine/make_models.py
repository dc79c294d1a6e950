#!/usr/bin/env python3
"""Test models for the real-engine tests, written as STL by the project's own code.

    make_models.py cube --size 20 --output cube.stl [--ascii]
    make_models.py cylinder --size 30 --output cylinder.stl
    make_models.py overhangs --size 30 --output overhangs.stl

Every triangle is wound counter-clockwise seen from outside (outward normals), the model's lower
corner at the origin; the frontend places it on the plate as Cura would.

- cube: edge SIZE, 12 triangles.
- cylinder: diameter SIZE, height SIZE, 96 sides.
- overhangs: a part SIZE long with steep overhangs and islands: a base plate, two pillars (two
  islands per layer over their height), a flat bridge between them and, above it, a cap whose
  sides lean out 58 degrees from the vertical. Separate closed solids that touch face to face;
  Cura unites them (meshfix_union_all, on by default).
"""

import argparse
import math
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


def prism(bottom, top):
    """A closed solid between two rings of the same length, each counter-clockwise seen from
    above: bottom and top are lists of (x, y, z)."""
    n = len(bottom)
    assert n == len(top) and n >= 3
    tris = []
    for i in range(1, n - 1):
        tris.append((bottom[0], bottom[i + 1], bottom[i]))  # seen from below: clockwise from above
        tris.append((top[0], top[i], top[i + 1]))
    for i in range(n):
        j = (i + 1) % n
        tris.append((bottom[i], bottom[j], top[j]))
        tris.append((bottom[i], top[j], top[i]))
    return tris


def rect(x0, y0, x1, y1, z):
    return [(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)]


def box(x0, y0, z0, x1, y1, z1):
    return prism(rect(x0, y0, x1, y1, z0), rect(x0, y0, x1, y1, z1))


def cylinder(size, sides=96):
    r = float(size) / 2.0
    ring = lambda z: [(r + r * math.cos(2 * math.pi * i / sides), r + r * math.sin(2 * math.pi * i / sides), z)  # noqa: E731
                      for i in range(sides)]
    return prism(ring(0.0), ring(float(size)))


def overhangs(size):
    k = float(size) / 30.0  # the part is drawn for 30 mm and scaled
    lean = 8.0 / 5.0  # the cap's sides: 8 mm out over 5 mm up, 58 degrees from the vertical
    tris = box(0, 0, 0, 30 * k, 14 * k, 2 * k)                      # base plate
    tris += box(3 * k, 4 * k, 2 * k, 9 * k, 10 * k, 14 * k)         # pillar (island 1)
    tris += box(21 * k, 4 * k, 2 * k, 27 * k, 10 * k, 14 * k)       # pillar (island 2)
    tris += box(3 * k, 4 * k, 14 * k, 27 * k, 10 * k, 16 * k)       # bridge, flat underside
    out = 5 * k * lean
    tris += prism(rect(3 * k, 4 * k, 27 * k, 10 * k, 16 * k),       # cap leaning out on all sides
                  rect(3 * k - out, 4 * k - out, 27 * k + out, 10 * k + out, 21 * k))
    return tris


MODELS = {"cube": cube, "cylinder": cylinder, "overhangs": overhangs}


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
    ap.add_argument("model", choices=sorted(MODELS))
    ap.add_argument("--size", type=float, default=20.0, help="the model's size in mm (see above)")
    ap.add_argument("--output", required=True)
    ap.add_argument("--ascii", action="store_true", help="ASCII instead of binary STL")
    args = ap.parse_args(argv)
    if args.size <= 0:
        ap.error(f"--size {args.size}: must be positive")
    tris = MODELS[args.model](args.size)
    (write_ascii if args.ascii else write_binary)(args.output, f"maam {args.model}", tris)
    print(f"{args.output}: {args.model}, {len(tris)} triangles", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
