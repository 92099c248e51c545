#!/usr/bin/env python3
"""The SITL tests' small structure: a 6 m x 3 m x 4 m block (binary STL), off the voxel grid.
Usage: block_stl.py OUT.stl [RAISE_M]  (raised by RAISE_M metres; default 0)."""
import struct
import sys

dz = float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
x0, y0, z0, x1, y1, z1 = 0.3, 0.4, 0.2 + dz, 6.3, 3.4, 4.2 + dz
v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0), (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
f = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]
with open(sys.argv[1], "wb") as out:
    out.write(b"\0" * 80 + struct.pack("<I", len(f)))
    for a, b, c in f:
        out.write(struct.pack("<3f", 0, 0, 0))
        for p in (v[a], v[b], v[c]):
            out.write(struct.pack("<3f", *p))
        out.write(b"\0\0")
