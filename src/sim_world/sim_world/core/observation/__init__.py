"""Observation modes of Section 5.2 (training, evaluation and the agent node import them).

- `local` (local.py, 9 + 3 (2R+1)^2): the paper's o_t, an egocentric (2R+1)^2 window and
  nothing from the map beyond it. The default everywhere.
- `bfs_oracle` (bfs_oracle.py, OBS_DIM = 32): o_t with the A8 neighbourhood and the whole-map
  BFS geodesic progress per move, an oracle no UAV has (the `*_oracle` checkpoints; it was
  called `edge_context`, a name checkpoint JSONs may still carry). Reports show it only as a
  labelled reference.

An ObservationSpec names a mode (and R); a checkpoint records it (to_meta) and whoever loads
one asks check_compatible before flying it.
"""
from __future__ import annotations

from dataclasses import dataclass

from .bfs_oracle import OBS_DIM, build_observations, obs_fields, observe_one
from .local import (DEFAULT_RADIUS, LocalObserver, check_radius, local_fields, local_obs_dim,
                    observe_local_one)

MODES = ("local", "bfs_oracle")
DEFAULT_MODE = "local"
# the old name of bfs_oracle, read from checkpoint JSONs written before the rename
LEGACY_MODES = {"edge_context": "bfs_oracle"}

__all__ = ["MODES", "OBS_DIM", "DEFAULT_MODE", "DEFAULT_RADIUS", "ObservationSpec", "LocalObserver", "build_observations",
           "check_compatible", "fields_of", "local_fields", "local_obs_dim", "obs_fields", "observe", "observer_for",
           "observe_local_one", "observe_one", "observe_uav"]


@dataclass(frozen=True)
class ObservationSpec:
    """What a policy reads: mode, window radius R (local only; None for bfs_oracle) and,
    when known, the action set it acts in (None: any)."""

    mode: str = DEFAULT_MODE
    radius: int | None = None
    action_set: int | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode: observation mode must be one of {MODES}, got {self.mode!r}")
        if self.mode == "local":
            object.__setattr__(self, "radius", check_radius(DEFAULT_RADIUS if self.radius is None
                                                            else self.radius))
        else:
            object.__setattr__(self, "radius", None)  # bfs_oracle has no window
        if self.action_set not in (None, 4, 8):
            raise ValueError(f"action_set: must be 4, 8 or None, got {self.action_set!r}")

    @property
    def obs_dim(self) -> int:
        return OBS_DIM if self.mode == "bfs_oracle" else local_obs_dim(self.radius)

    def describe(self) -> str:
        a = "any" if self.action_set is None else f"A{self.action_set}"
        r = "-" if self.radius is None else self.radius
        return f"mode={self.mode}, radius={r}, obs_dim={self.obs_dim}, action_set={a}"

    def to_meta(self) -> dict:
        """The checkpoint JSON keys (obs_mode, obs_radius, obs_dim)."""
        return {"obs_mode": self.mode, "obs_radius": self.radius, "obs_dim": self.obs_dim}

    @classmethod
    def from_meta(cls, meta: dict) -> "ObservationSpec":
        """A checkpoint's spec from its JSON (no obs_mode: a checkpoint from before the modes,
        which read bfs_oracle)."""
        mode = meta.get("obs_mode", "bfs_oracle")
        spec = cls(LEGACY_MODES.get(mode, mode), meta.get("obs_radius"), meta.get("action_set"))
        if "obs_dim" in meta and int(meta["obs_dim"]) != spec.obs_dim:
            raise ValueError(f"obs_dim: checkpoint records {meta['obs_dim']}, but {spec.describe()}")
        return spec


def check_compatible(checkpoint: ObservationSpec, wanted: ObservationSpec) -> None:
    """Raise ValueError naming both specs when the checkpoint cannot fly where it is wanted
    (mode, radius, obs_dim, or action set differ; an action set of None matches any)."""
    diff = [name for name in ("mode", "radius", "obs_dim")
            if getattr(checkpoint, name) != getattr(wanted, name)]
    if None not in (checkpoint.action_set, wanted.action_set) and checkpoint.action_set != wanted.action_set:
        diff.append("action_set")
    if diff:
        raise ValueError(f"observation: checkpoint ({checkpoint.describe()}) does not fit the wanted "
                         f"({wanted.describe()}): {', '.join(diff)} differ")


def fields_of(spec: ObservationSpec) -> list[str]:
    return obs_fields() if spec.mode == "bfs_oracle" else local_fields(spec.radius)


def observer_for(spec: ObservationSpec) -> LocalObserver | None:
    """The reusable LocalObserver a spec's mode needs across steps (None for bfs_oracle)."""
    return LocalObserver(spec.radius) if spec.mode == "local" else None


def observe(world, spec: ObservationSpec, distance_fields=None, rep=None, observer=None):
    """(B, N, spec.obs_dim) float32 observations of a BatchWorld in the spec's mode.

    distance_fields: bfs_oracle only (see build_observations). observer: a LocalObserver
    of the spec's radius to reuse across steps (local only; a fresh one when None)."""
    if spec.mode == "bfs_oracle":
        return build_observations(world, distance_fields, rep)
    if observer is None:
        observer = LocalObserver(spec.radius)
    elif observer.radius != spec.radius:
        raise ValueError(f"observer: radius {observer.radius} != the spec's {spec.radius}")
    return observer(world, rep)


def observe_uav(spec: ObservationSpec, grid, pos, goal, energy: float, rep, others, field_of=None):
    """One UAV's o_t in the spec's mode (the agent node's path; its row of observe()).

    grid: the episode's GridMap; others: cells of the other UAVs in the air; field_of(goal):
    the BFS distance field to goal (bfs_oracle only, called only there)."""
    if spec.mode == "bfs_oracle":
        return observe_one(grid.blocked(), pos, goal, energy, rep, others, field_of(goal))
    return observe_local_one(grid.blocked(), grid.penalty(), pos, goal, energy, rep, others, spec.radius)
