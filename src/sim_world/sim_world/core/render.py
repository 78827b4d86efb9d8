"""Pictures of a scenario: a fast numpy RGB raster (env render()) and matplotlib PNGs
(the paper's Figure 5, the environment, and Figure 12, trajectories). North (+y) is up."""
from __future__ import annotations

import pathlib

import numpy as np

_COLORS = {"free": (245, 245, 245), "obstacle": (40, 40, 40), "restricted": (250, 190, 120),
           "region": (250, 150, 150), "goal": (210, 30, 30), "uav": (30, 90, 220), "trail": (150, 180, 240)}
_UAV_CYCLE = ["tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:cyan", "tab:olive", "tab:pink"]


def rgb_array(grid, positions=(), targets=(), trails=(), cell_px: int = 12) -> np.ndarray:
    """(G*cell_px, G*cell_px, 3) uint8 image of a GridMap with UAVs, targets and trails."""
    g = grid.size
    img = np.empty((g, g, 3), dtype=np.uint8)  # indexed [x, y] first
    img[...] = _COLORS["free"]
    img[grid.region_mask()] = _COLORS["region"]
    img[grid.restricted] = _COLORS["restricted"]
    img[grid.obstacles] = _COLORS["obstacle"]
    for trail in trails:
        for x, y in np.asarray(trail).reshape(-1, 2):
            img[x, y] = _COLORS["trail"]
    for x, y in np.asarray(targets).reshape(-1, 2):
        img[x, y] = _COLORS["goal"]
    for x, y in np.asarray(positions).reshape(-1, 2):
        img[x, y] = _COLORS["uav"]
    img = np.transpose(img, (1, 0, 2))[::-1]  # rows = y from the top, columns = x
    return np.ascontiguousarray(np.repeat(np.repeat(img, cell_px, axis=0), cell_px, axis=1))


def draw_episode(spec, trajectories=None, title: str | None = None, ax=None):
    """Matplotlib figure of an EpisodeSpec: obstacles, restricted zones, disaster region, task
    goals, UAV starts and, if given, trajectories (list of (T_i, 2) cell arrays, one per UAV)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    grid = spec.grid
    g = grid.size
    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6), dpi=100)
    for x, y in np.argwhere(grid.restricted):
        ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, facecolor="#fbbf77", hatch="//", edgecolor="#c77d2a",
                               lw=0.5))
    for x, y in np.argwhere(grid.obstacles):
        ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color="#333333"))
    cx, cy = grid.region_center
    ax.add_patch(Circle((cx, cy), max(grid.region_radius, 0.45), facecolor="#f28b8b", alpha=0.45,
                        edgecolor="#c02020", lw=1.5, label="disaster region"))
    goals = np.array([t.goal for t in spec.tasks])
    ax.scatter(goals[:, 0], goals[:, 1], marker="*", s=180, c="#c02020", zorder=4, label="task goals")
    for i, (x, y) in enumerate(spec.starts):
        ax.scatter([x], [y], marker="^", s=90, c=_UAV_CYCLE[i % len(_UAV_CYCLE)], edgecolors="k", zorder=5,
                   label="UAV starts" if i == 0 else None)
    for i, traj in enumerate(trajectories or ()):
        traj = np.asarray(traj).reshape(-1, 2)
        ax.plot(traj[:, 0], traj[:, 1], "-o", ms=2.5, lw=1.6, color=_UAV_CYCLE[i % len(_UAV_CYCLE)],
                alpha=0.9, zorder=3, label=f"UAV {i}")
    ax.set_xlim(-0.5, g - 0.5)
    ax.set_ylim(-0.5, g - 0.5)
    ax.set_aspect("equal")
    ax.set_xticks(range(0, g, max(1, g // 8)))
    ax.set_yticks(range(0, g, max(1, g // 8)))
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.8)
    ax.set_title(title or f"G={g}, {int(grid.obstacles.sum())} obstacles, {spec.n_uavs} UAVs")
    return fig if fig is not None else ax.figure


def save_png(spec, path, trajectories=None, title: str | None = None) -> pathlib.Path:
    """Draw an episode (Figure 5; with trajectories, Figure 12) to a PNG file."""
    import matplotlib.pyplot as plt

    fig = draw_episode(spec, trajectories, title)
    path = pathlib.Path(path)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path
