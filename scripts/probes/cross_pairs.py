#!/usr/bin/env python3
"""Share of near pairs whose particles lie in different halves of a state's rows.

With 2 threads the engine's pair rows and particle blocks split roughly into
the first and the second half of the rows, so such a pair makes one core read
data the other wrote. Pairs: centre distance below r_i + r_j + skin (the
native list's criterion without the bridge range), found with a cell grid;
periodic images are ignored.

    python3 scripts/probes/cross_pairs.py STATE.csv [STATE.csv ...] [--skin M]
"""
import collections
import math
import sys


def load(path):
    rows = [l for l in open(path) if not l.startswith('#')]
    hdr = rows[0].strip().split(',')
    ix, ir = hdr.index('x_m'), hdr.index('radius_m')
    pts = []
    for line in rows[1:]:
        f = line.strip().split(',')
        pts.append((float(f[ix]), float(f[ix + 1]), float(f[ix + 2]), float(f[ir])))
    return pts


def main(args):
    skin = 2.2e-4
    if '--skin' in args:
        k = args.index('--skin')
        skin = float(args[k + 1])
        del args[k:k + 2]
    for path in args:
        pts = load(path)
        n = len(pts)
        h = 2 * max(p[3] for p in pts) + skin
        grid = collections.defaultdict(list)
        for k, (x, y, z, _) in enumerate(pts):
            grid[(math.floor(x / h), math.floor(y / h), math.floor(z / h))].append(k)
        pairs = cross = 0
        for (cx, cy, cz), ks in grid.items():
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    for dz in (-1, 0, 1):
                        for j in grid.get((cx + dx, cy + dy, cz + dz), ()):
                            xj, yj, zj, rj = pts[j]
                            for i in ks:
                                if i >= j:
                                    continue
                                xi, yi, zi, ri = pts[i]
                                d2 = (xi - xj) ** 2 + (yi - yj) ** 2 + (zi - zj) ** 2
                                if d2 < (ri + rj + skin) ** 2:
                                    pairs += 1
                                    cross += (i < n // 2) != (j < n // 2)
        print(f"{path}: {n} particles, {pairs} pairs within r_i + r_j + {skin} m, "
              f"{cross} ({100 * cross / max(pairs, 1):.1f} %) between the two halves of the rows")


if __name__ == '__main__':
    main(sys.argv[1:])
