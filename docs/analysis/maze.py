#!/usr/bin/env python3
"""Prints a maze scenario: an N x N grid of squares 15 x 15 (1.5 R) with walls 1 thick
between them, opened along a random spanning tree (every square can be reached) and at
LOOPS more places, on a domain of 16 N - 1. Every setting but the domain and the walls
is copied from a base scenario (default scenarios/maze.toml, from its [coverage] on).

    python3 docs/analysis/maze.py --squares 8 --seed 1 --loops 5 > maze_8x8.toml

Walls are boxes: one per closed side between two squares, one per corner post.
"""

import argparse
import random
import sys

PITCH, WIDTH = 16, 15


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--squares", type=int, default=6, help="squares per side (>= 2)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the spanning tree")
    ap.add_argument("--loops", type=int, default=3, help="sides opened beyond the tree")
    ap.add_argument("--base", default="scenarios/maze.toml", help="scenario to copy settings from")
    a = ap.parse_args()
    if a.squares < 2 or a.loops < 0:
        sys.exit("maze.py: --squares must be at least 2 and --loops at least 0")
    try:
        base = open(a.base).read()
    except OSError as e:
        sys.exit(f"maze.py: --base {a.base}: {e.strerror}")
    if "\n[coverage]" not in base:
        sys.exit(f"maze.py: --base {a.base}: no [coverage] section to copy from")
    rest = base[base.index("\n[coverage]") + 1 :]

    n = a.squares
    rng = random.Random(a.seed)
    sides = [("v", x, y) for x in range(n - 1) for y in range(n)]
    sides += [("h", x, y) for x in range(n) for y in range(n - 1)]
    rng.shuffle(sides)
    parent = {}

    def root(c):
        while parent.setdefault(c, c) != c:
            c = parent[c]
        return c

    opened = set()
    for s in sides:
        k, x, y = s
        a_, b_ = root((x, y)), root((x + 1, y) if k == "v" else (x, y + 1))
        if a_ != b_:
            parent[a_] = b_
            opened.add(s)
    opened.update([s for s in sides if s not in opened][: a.loops])

    boxes = []
    for k, x, y in sides:
        if (k, x, y) in opened:
            continue
        if k == "v":
            boxes.append(((PITCH * x + WIDTH, PITCH * y), (PITCH * x + PITCH, PITCH * y + WIDTH)))
        else:
            boxes.append(((PITCH * x, PITCH * y + WIDTH), (PITCH * x + WIDTH, PITCH * y + PITCH)))
    for i in range(n - 1):
        for j in range(n - 1):
            boxes.append(((PITCH * i + WIDTH, PITCH * j + WIDTH), (PITCH * (i + 1), PITCH * (j + 1))))
    boxes.sort()

    size = PITCH * n - 1
    print(f"# A maze from docs/analysis/maze.py --squares {n} --seed {a.seed} --loops {a.loops}:")
    print(f"# {n} x {n} squares 15 x 15 with walls 1 thick, a spanning tree plus {a.loops} loops.")
    print()
    print("[domain]")
    print(f"size = [{size}.0, {size}.0]")
    print("resolution = 1.0")
    for lo, hi in boxes:
        print()
        print("[[walls]]")
        print(f"min = [{lo[0]:.1f}, {lo[1]:.1f}]")
        print(f"max = [{hi[0]:.1f}, {hi[1]:.1f}]")
    print()
    print(rest, end="")


if __name__ == "__main__":
    main()
