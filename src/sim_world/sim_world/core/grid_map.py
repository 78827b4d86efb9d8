"""A static map: the part of a scenario that the planner and the world share."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class GridMap:
    """Obstacles and restricted zones of one G x G episode map, arrays indexed [x, y].

    restricted_mode "hard": a restricted cell may not be entered (planner) and entering
    it is a violation (world); "penalty": it may be entered at a cost.
    region_center/region_radius: the disaster region is every cell within Euclidean
    distance region_radius of region_center (radius 0: a single goal cell).
    version: increases whenever the map changes, so a plan made for one map is never
    used on another.
    """

    size: int
    obstacles: np.ndarray  # (G, G) bool
    restricted: np.ndarray = field(default=None)  # (G, G) bool
    restricted_mode: str = "hard"
    region_center: tuple[int, int] = (0, 0)
    region_radius: float = 0.0
    version: int = 0

    def __post_init__(self) -> None:
        self.obstacles = np.asarray(self.obstacles, dtype=bool)
        if self.restricted is None:
            self.restricted = np.zeros_like(self.obstacles)
        self.restricted = np.asarray(self.restricted, dtype=bool)
        shape = (self.size, self.size)
        if self.obstacles.shape != shape or self.restricted.shape != shape:
            raise ValueError(f"obstacles and restricted must have shape {shape}")
        if self.restricted_mode not in ("hard", "penalty"):
            raise ValueError("restricted_mode must be 'hard' or 'penalty'")

    def in_bounds(self, cell: tuple[int, int]) -> bool:
        x, y = cell
        return 0 <= x < self.size and 0 <= y < self.size

    def region_mask(self) -> np.ndarray:
        """(G, G) bool: the cells of the disaster region."""
        xs, ys = np.meshgrid(np.arange(self.size), np.arange(self.size), indexing="ij")
        cx, cy = self.region_center
        return (xs - cx) ** 2 + (ys - cy) ** 2 <= self.region_radius**2 + 1e-9

    def blocked(self) -> np.ndarray:
        """(G, G) bool: cells a UAV may not enter (obstacles, plus restricted cells in hard mode)."""
        if self.restricted_mode == "hard":
            return self.obstacles | self.restricted
        return self.obstacles.copy()

    def penalty(self) -> np.ndarray:
        """(G, G) bool: restricted cells a UAV may enter at a cost (penalty mode only)."""
        if self.restricted_mode == "penalty":
            return self.restricted.copy()
        return np.zeros_like(self.restricted)

    def to_dict(self) -> dict:
        """Plain-data form used by the scenario files (cell lists, not arrays)."""
        return {
            "grid_size": int(self.size),
            "obstacles": [[int(x), int(y)] for x, y in np.argwhere(self.obstacles)],
            "restricted": [[int(x), int(y)] for x, y in np.argwhere(self.restricted)],
            "restricted_mode": self.restricted_mode,
            "region": {"center": [int(c) for c in self.region_center], "radius": float(self.region_radius)},
        }

    @classmethod
    def from_cells(cls, size: int, obstacles=(), restricted=(), restricted_mode: str = "hard",
                   region_center=(0, 0), region_radius: float = 0.0) -> "GridMap":
        """Build from cell lists; a cell outside the grid raises ValueError naming the field."""
        arrays = []
        for name, cells in (("obstacles", obstacles), ("restricted", restricted)):
            arr = np.zeros((size, size), dtype=bool)
            for cell in cells:
                if len(cell) != 2 or not all(0 <= int(v) < size for v in cell):
                    raise ValueError(f"{name}: cell {list(cell)!r} outside [0, {size - 1}]^2")
                arr[int(cell[0]), int(cell[1])] = True
            arrays.append(arr)
        center = tuple(int(v) for v in region_center)
        if len(center) != 2 or not all(0 <= v < size for v in center):
            raise ValueError(f"region.center: {list(region_center)!r} outside [0, {size - 1}]^2")
        return cls(size, arrays[0], arrays[1], restricted_mode, center, float(region_radius))
