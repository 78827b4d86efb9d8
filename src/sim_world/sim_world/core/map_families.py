"""Map families: the obstacle layouts a scenario draws its maps from (ScenarioConfig.map_family).

- uniform: obstacle_count cells uniform at random (the paper's Section 5.1; drawn in scenario.py).
- maze: a perfect maze (one path between any two cells; randomized depth-first search) with
  corridors corridor_width cells wide and walls one cell thick.
- rooms: square rooms of room_size cells, one-cell walls, a door of door_width cells at a
  random place in every wall two rooms share.
- serpentine: parallel walls corridor_width apart, each open (corridor_width cells) at
  alternate ends, so the only way across is the whole snake; orientation and side drawn.
- u_trap: n_traps concave U-shaped walls of side trap_size, each open on a random side, at
  random places on an open grid (a greedy move towards a goal behind one runs into it).
Every generator takes the episode's "map" generator and returns (G, G) bool obstacles; the
caller (scenario._sample_map) places starts and region and rejects maps where a start cannot
reach the region, so every drawn map has its starts and goals connected.
"""
from __future__ import annotations

import numpy as np

FAMILIES = ("uniform", "maze", "rooms", "serpentine", "u_trap")
_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def lattice_cells(grid_size: int, width: int) -> int:
    """Maze/room cells per side when cells are `width` wide with one-cell walls between them."""
    return (grid_size + 1) // (width + 1)


def _spanning_tree(rng: np.random.Generator, m: int) -> list:
    """Edges ((i, j), (i2, j2)) of a uniform-start randomized DFS tree over an m x m lattice."""
    seen = np.zeros((m, m), dtype=bool)
    start = (int(rng.integers(m)), int(rng.integers(m)))
    stack, edges = [start], []
    seen[start] = True
    while stack:
        i, j = stack[-1]
        nxt = [(i + di, j + dj) for di, dj in _STEPS
               if 0 <= i + di < m and 0 <= j + dj < m and not seen[i + di, j + dj]]
        if not nxt:
            stack.pop()
            continue
        c = nxt[int(rng.integers(len(nxt)))]
        seen[c] = True
        edges.append(((i, j), c))
        stack.append(c)
    return edges


def maze(rng: np.random.Generator, g: int, corridor_width: int) -> np.ndarray:
    w = corridor_width
    p, m = w + 1, lattice_cells(g, w)
    obstacles = np.ones((g, g), dtype=bool)
    for i in range(m):
        for j in range(m):
            obstacles[i * p:i * p + w, j * p:j * p + w] = False
    for (i, j), (i2, j2) in _spanning_tree(rng, m):
        x0, y0 = min(i, i2) * p, min(j, j2) * p
        obstacles[x0:x0 + (w if i == i2 else p + w), y0:y0 + (w if j == j2 else p + w)] = False
    return obstacles


def rooms(rng: np.random.Generator, g: int, room_size: int, door_width: int) -> np.ndarray:
    s, p = room_size, room_size + 1
    m = lattice_cells(g, s)
    obstacles = np.zeros((g, g), dtype=bool)
    for wall in range(m - 1):  # the last room takes the cells left over at the far side
        obstacles[wall * p + s, :] = True
        obstacles[:, wall * p + s] = True
    for k in range(m):  # a door in every wall two rooms share
        for wall in range(m - 1):
            off = k * p + int(rng.integers(0, s - door_width + 1))
            obstacles[wall * p + s, off:off + door_width] = False  # wall between rooms along x
            off = k * p + int(rng.integers(0, s - door_width + 1))
            obstacles[off:off + door_width, wall * p + s] = False  # along y
    return obstacles


def serpentine(rng: np.random.Generator, g: int, corridor_width: int) -> np.ndarray:
    w, p = corridor_width, corridor_width + 1
    obstacles = np.zeros((g, g), dtype=bool)
    left = bool(rng.integers(2))
    for y in range(w, g - 1, p):  # walls at y = w, w + p, ... leave the last corridor open
        obstacles[:, y] = True
        gap = slice(0, w) if left else slice(g - w, g)
        obstacles[gap, y] = False
        left = not left
    return obstacles if rng.integers(2) else obstacles.T.copy()


def u_trap(rng: np.random.Generator, g: int, n_traps: int, trap_size: int) -> np.ndarray:
    t = trap_size
    obstacles = np.zeros((g, g), dtype=bool)
    for _ in range(n_traps):
        u = np.zeros((t, t), dtype=bool)
        u[0, :], u[-1, :], u[:, 0] = True, True, True  # open at the high-y side
        u = np.rot90(u, int(rng.integers(4)))
        x0, y0 = rng.integers(0, g - t + 1, size=2)
        obstacles[x0:x0 + t, y0:y0 + t] |= u
    return obstacles


def draw_obstacles(cfg, rng: np.random.Generator) -> np.ndarray:
    """(G, G) bool obstacles of one map of a structured family (not "uniform")."""
    g, family = cfg.grid_size, cfg.map_family
    if family == "maze":
        return maze(rng, g, cfg.corridor_width)
    if family == "rooms":
        return rooms(rng, g, cfg.room_size, cfg.door_width)
    if family == "serpentine":
        return serpentine(rng, g, cfg.corridor_width)
    if family == "u_trap":
        return u_trap(rng, g, cfg.n_traps, cfg.trap_size)
    raise ValueError(f"map_family: must be one of {FAMILIES[1:]} here, got {family!r}")
