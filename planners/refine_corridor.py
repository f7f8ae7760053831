"""A start for the refinement that goes round what cannot be flown over: the shortest way through a grid of the airspace.

When the planner's path runs into a wall, a valley's side or a massif above the ceiling, IPOPT
started on it is caught in a local minimum: the clearance's gradient pushes the path up, and the
ceiling stops it. :func:`corridor_start` finds the way round in plan view instead:

* the map (inset by the lateral margin) is cut into square cells, at most
  :data:`CELLS_PER_SIDE` along its longer side and no finer than the terrain's detail;
* a cell is open when the highest terrain in it (sampled at its centre, corners and edge midpoints)
  plus the planned clearance stays below the planned ceiling;
* Dijkstra's algorithm (E. W. Dijkstra, "A note on two problems in connexion with graphs",
  Numerische Mathematik 1:269-271, 1959, doi:10.1007/BF01386390; scipy's ``csgraph``) finds the
  shortest 8-connected way through open cells from the start's cell to the goal's, each step
  weighted by its length and a small penalty near closed cells (so that the way keeps to the middle
  of a passage where it can: :data:`WALL_PENALTY`);
* the altitude along the way is the straight interpolation from start to goal, raised wherever
  the terrain under it asks for more than the planned clearance, limited to the planned ceiling.

The result is a polyline the refinement fits its spline to; it keeps no turn radius (IPOPT does).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from planners.resolution import terrain_spacing_m

CELLS_PER_SIDE = 160
WALL_PENALTY = 0.5  # a step next to a closed cell costs this much more (per cell of distance, fading over 3 cells)
CLEARANCE_HEADROOM = 1.2  # the altitude profile keeps this many planned clearances above the terrain where it can


def corridor_start(problem) -> np.ndarray | None:
    """The polyline (N, 3) from start to goal through the open cells, or None when no way is open."""
    grid = _grid(problem)
    if grid is None:
        return None
    xs, ys, open_cells = grid
    start_cell, goal_cell = _cell_of(xs, ys, problem.start_m), _cell_of(xs, ys, problem.goal_m)
    open_cells[start_cell] = open_cells[goal_cell] = True  # the ends are given: their cells are usable
    route = _shortest_route(open_cells, start_cell, goal_cell)
    if route is None:
        return None
    xy = np.column_stack([xs[route[:, 1]], ys[route[:, 0]]])
    xy = np.vstack([problem.start_m[:2], xy[1:-1], problem.goal_m[:2]]) if len(xy) > 2 else np.array([problem.start_m[:2], problem.goal_m[:2]])
    xy = _smoothed(xy)
    return np.column_stack([xy, _altitude_profile(xy, problem)])


def _grid(problem):
    (x0, x1), (y0, y1) = problem.terrain.x_bounds_m, problem.terrain.y_bounds_m
    inset = problem.map_inset_m
    x0, x1, y0, y1 = x0 + inset, x1 - inset, y0 + inset, y1 - inset
    if x1 <= x0 or y1 <= y0:
        return None
    detail = terrain_spacing_m(problem.terrain, problem.min_clearance_m)
    cell = max(max(x1 - x0, y1 - y0) / CELLS_PER_SIDE, min(detail, max(x1 - x0, y1 - y0) / 20))
    xs = np.linspace(x0, x1, max(2, int(math.ceil((x1 - x0) / cell)) + 1))
    ys = np.linspace(y0, y1, max(2, int(math.ceil((y1 - y0) / cell)) + 1))
    hx, hy = 0.5 * (xs[1] - xs[0]), 0.5 * (ys[1] - ys[0])
    gx, gy = np.meshgrid(xs, ys)
    highest = np.full(gx.shape, -np.inf)
    for dx in (-hx, 0.0, hx):
        for dy in (-hy, 0.0, hy):
            np.maximum(highest, problem.terrain.height(gx + dx, gy + dy), out=highest)
    return xs, ys, highest + problem.planned_clearance_m <= problem.planned_ceiling_m


def _cell_of(xs: np.ndarray, ys: np.ndarray, point) -> tuple[int, int]:
    return int(np.argmin(np.abs(ys - point[1]))), int(np.argmin(np.abs(xs - point[0])))


def _shortest_route(open_cells: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray | None:
    """(row, column) of the cells on the cheapest 8-connected way from ``start`` to ``goal``."""
    rows, cols = open_cells.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    near_wall = ndimage.distance_transform_edt(open_cells)
    penalty = 1.0 + WALL_PENALTY * np.clip(1.0 - (near_wall - 1.0) / 3.0, 0.0, 1.0)
    sources, targets, weights = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = open_cells[r0:r1, c0:c1] & open_cells[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        step = math.hypot(dr, dc) * 0.5 * (penalty[r0:r1, c0:c1] + penalty[r0 + dr:r1 + dr, c0 + dc:c1 + dc])
        sources.append(index[r0:r1, c0:c1][a])
        targets.append(index[r0 + dr:r1 + dr, c0 + dc:c1 + dc][a])
        weights.append(step[a])
    source, target, weight = np.concatenate(sources), np.concatenate(targets), np.concatenate(weights)
    graph = coo_matrix((weight, (source, target)), shape=(rows * cols, rows * cols)).tocsr()
    _, predecessors = dijkstra(graph, directed=False, indices=index[start], return_predecessors=True)
    node, route = index[goal], []
    while node >= 0:
        route.append(node)
        if node == index[start]:
            break
        node = predecessors[node]
    if not route or route[-1] != index[start]:
        return None
    return np.array([divmod(int(n), cols) for n in reversed(route)])


def _smoothed(xy: np.ndarray, passes: int = 3) -> np.ndarray:
    """The route with its staircase rounded: a few passes of neighbour averaging, the ends fixed."""
    out = np.asarray(xy, dtype=float).copy()
    for _ in range(passes):
        if len(out) < 3:
            break
        out[1:-1] = 0.25 * out[:-2] + 0.5 * out[1:-1] + 0.25 * out[2:]
    return out


def _altitude_profile(xy: np.ndarray, problem) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    z0, z1 = problem.start_m[2], problem.goal_m[2]
    line = z0 + (z1 - z0) * s / max(s[-1], 1e-9)
    ground = problem.terrain.height(xy[:, 0], xy[:, 1])
    wanted = np.maximum(line, ground + CLEARANCE_HEADROOM * problem.planned_clearance_m)
    wanted[[0, -1]] = z0, z1
    return np.minimum(wanted, problem.planned_ceiling_m)
