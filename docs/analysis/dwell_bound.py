#!/usr/bin/env python3
"""A lower bound on the coverage time of a scenario, for any motion of its robots.

Whatever the robots do, every free point x must receive its required coverage Lambda*:
sum_i int_0^T alpha(|x - p_i(t)|) dt >= Lambda*, with alpha = 0 through walls when the
actuator has line of sight. Let w(p) be the time the team spends at position p, summed
over its robots: sum_p w(p) alpha(x, p) >= Lambda* for every x, and sum_p w(p) = N T.
The least sum_p w(p) under those constraints (a linear programme) divided by N is then a
lower bound on T, however the robots move, as fast as they like, with no travel between
places. The open square's T_LB of the run summaries (the required coverage over the
team's full-disc rate) is the same bound without walls, edges or line of sight.

Positions are the points of a grid of step --position-step whose robot disc lies in the
free space; targets are the free grid cells' centres, as in the simulator. A finer
position grid lowers the value a little (the bound tightens towards continuous motion).

Needs numpy and scipy (pip install numpy scipy). Usage:
    swarm scenario > square.toml; python3 docs/analysis/dwell_bound.py square.toml
    python3 docs/analysis/dwell_bound.py scenarios/maze.toml
"""

import argparse
import sys
import time
import tomllib

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csr_matrix


def fail(message):
    sys.exit(f"dwell_bound: {message}")


def polynomial_action(actuator):
    """alpha(r) of eq. (25)."""
    if actuator.get("model", "polynomial") != "polynomial":
        fail(f"actuator.model = {actuator['model']!r}: only \"polynomial\" is supported")
    alpha_m = float(actuator["max_action"])
    r_m = float(actuator["full_action_fraction"])
    reach = float(actuator["range"])

    def action(r):
        s = np.clip((r / reach - r_m) / (1.0 - r_m), 0.0, 1.0)
        return np.where(r <= reach, alpha_m * (1.0 + 2.0 * s**3 - 3.0 * s**2), 0.0)

    return action, reach


def crosses(walls, p, q):
    """Whether the segment p -> q (arrays of points) passes through a wall's interior."""
    hit = np.zeros(len(p), bool)
    for lo, hi in walls:
        t0 = np.zeros(len(p))
        t1 = np.ones(len(p))
        for axis in (0, 1):
            d = q[:, axis] - p[:, axis]
            with np.errstate(divide="ignore", invalid="ignore"):
                ta = (lo[axis] - p[:, axis]) / d
                tb = (hi[axis] - p[:, axis]) / d
            inside = (p[:, axis] > lo[axis]) & (p[:, axis] < hi[axis])
            flat = d == 0
            t_in = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(ta, tb))
            t_out = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(ta, tb))
            t0 = np.maximum(t0, t_in)
            t1 = np.minimum(t1, t_out)
        hit |= t0 < t1
    return hit


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", help="scenario file (TOML), as for swarm simulate")
    parser.add_argument("--position-step", type=float, default=None,
                        help="step of the grid of robot positions (default: the cell edge)")
    args = parser.parse_args()
    try:
        with open(args.scenario, "rb") as f:
            scenario = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        fail(f"{args.scenario}: {e}")
    coverage = scenario.get("coverage", {})
    if coverage.get("target_regions") or coverage.get("priority_regions"):
        fail("coverage.target_regions / priority_regions: only a uniform target is supported")
    target = float(coverage.get("target", 100.0))
    size = np.array(scenario["domain"]["size"], float)
    cell = float(scenario["domain"].get("resolution", 1.0))
    cells = np.maximum(np.round(size / cell), 1).astype(int)
    edge = size / cells
    walls = [(np.array(w["min"], float), np.array(w["max"], float))
             for w in scenario.get("walls", [])]
    actuator = scenario["actuator"]
    line_of_sight = actuator.get("line_of_sight", bool(walls))
    action, reach = polynomial_action(actuator)
    robots = int(scenario["team"]["robots"])
    if any("range" in o for o in scenario["team"].get("overrides", [])):
        fail("team.overrides: robots with their own actuator range are not supported")
    radius = float(scenario["team"].get("radius", 0.5))
    step = args.position_step or float(edge.min())

    # Targets: the free cells' centres (a centre on a wall's boundary is in the wall).
    gx, gy = np.meshgrid((np.arange(cells[0]) + 0.5) * edge[0],
                         (np.arange(cells[1]) + 0.5) * edge[1], indexing="ij")
    targets = np.column_stack([gx.ravel(), gy.ravel()])
    free = np.ones(len(targets), bool)
    for lo, hi in walls:
        free &= ~np.all((targets >= lo) & (targets <= hi), axis=1)
    targets = targets[free]

    # Positions: a grid whose robot disc stays in the domain and off every wall.
    px, py = np.meshgrid(np.arange(radius, size[0] - radius + 1e-9, step),
                         np.arange(radius, size[1] - radius + 1e-9, step), indexing="ij")
    positions = np.column_stack([px.ravel(), py.ravel()])
    clear = np.ones(len(positions), bool)
    for lo, hi in walls:
        nearest = np.clip(positions, lo, hi)
        clear &= np.hypot(*(positions - nearest).T) >= radius
    positions = positions[clear]

    # alpha(x, p) for every target x within R of a position p.
    rows, cols, values = [], [], []
    order = np.argsort(targets[:, 0])
    tx = targets[order, 0]
    for j, p in enumerate(positions):
        a, b = np.searchsorted(tx, [p[0] - reach, p[0] + reach])
        near = order[a:b]
        r = np.hypot(*(targets[near] - p).T)
        keep = r < reach
        near, r = near[keep], r[keep]
        v = action(r)
        seen = v > 0
        near, v = near[seen], v[seen]
        if line_of_sight and walls and len(near):
            visible = ~crosses(walls, np.repeat(p[None, :], len(near), 0), targets[near])
            near, v = near[visible], v[visible]
        rows.append(near)
        cols.append(np.full(len(near), j))
        values.append(v)
    a = csr_matrix((np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(len(targets), len(positions)))
    if np.any(a.getnnz(axis=1) == 0):
        fail("some free cell can be reached by no robot position")
    start = time.time()
    res = linprog(np.ones(len(positions)), A_ub=-a, b_ub=-target * np.ones(len(targets)),
                  bounds=(0, None), method="highs-ipm")
    if res.status != 0:
        fail(f"the linear programme did not solve: {res.message}")
    full_disc = float(action(np.hypot(*(np.mgrid[-reach:reach:0.01, -reach:reach:0.01]))).sum()) * 1e-4
    t_lb = target * len(targets) * edge.prod() / (robots * full_disc)
    bound = res.fun / robots
    area = len(targets) * edge.prod()
    print(f"{args.scenario}: free area {area:.0f}, {len(positions)} positions, "
          f"line of sight {'on' if line_of_sight else 'off'}")
    print(f"coverage time >= {bound:.1f} for {robots} robots ({bound / area * 1e4:.2f} per 10000 "
          f"of free area; the full-disc T_LB: {t_lb:.1f}, ratio {bound / t_lb:.3f}); "
          f"LP solved in {time.time() - start:.0f} s")


if __name__ == "__main__":
    main()
