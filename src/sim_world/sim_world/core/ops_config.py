"""Operations mode's knobs (issue 13 item 5): a Poisson task stream, a depot that recharges.

A ScenarioConfig with `operations` set draws one long episode of `duration` ticks (its t_max)
in which tasks arrive as a Poisson stream of `rate` tasks per tick, each with a deadline drawn
from `tasks.deadline` counted from its arrival; UAVs start at the depot, fly home when they
hold no task and recharge there (sim_world.core.operations). Validated on construction; a bad
value raises ConfigError naming the field ("operations.rate", ...).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .config import ConfigError, _range

# every process draws the whole stream up front (with_stream): at most half this many tasks
# (the task pool holds only the unfinished ones, TaskPool.keep_finished)
MAX_STREAM_TASKS = 200_000
# the reserve: the least with no UAV run dry on the tuning seeds (docs/operations.md)
RESERVE = 0.15


@dataclass
class OperationsConfig:
    """rate lambda >= 0: expected task arrivals per tick (Poisson per tick, ticks 0 .. duration - 1);
    duration >= 1 ticks (the episode's t_max); recharge_rate in (0, 1]: share of its battery a
    UAV at the depot and not flying regains per tick; depot_radius >= 0: a UAV within this many
    cells (Euclidean) of the depot cell is home; reserve in [0, 1): the battery share a UAV
    keeps for the way to recharge (b_min of Eq. 13, edge_orchestrator.core.energy);
    recharge_points: further cells where UAVs recharge besides the depot ([x, y] each)."""

    rate: float = 0.5
    duration: int = 1000
    recharge_rate: float = 0.02
    depot_radius: float = 2.0
    reserve: float = RESERVE
    recharge_points: list = dataclasses.field(default_factory=list)

    def validate(self, prefix: str = "operations") -> None:
        _range(prefix + ".rate", self.rate, 0.0, math.inf)
        _range(prefix + ".duration", self.duration, 1, 1_000_000, integer=True)
        _range(prefix + ".recharge_rate", self.recharge_rate, 0.0, 1.0, lo_open=True)
        _range(prefix + ".depot_radius", self.depot_radius, 0.0, 64.0)
        _range(prefix + ".reserve", self.reserve, 0.0, 1.0, hi_open=True)
        if self.rate * self.duration > MAX_STREAM_TASKS / 2:
            raise ConfigError(prefix + ".rate", f"rate x duration = {self.rate * self.duration:g} "
                                                f"expected tasks; at most {MAX_STREAM_TASKS // 2}")
        self.rate, self.duration = float(self.rate), int(self.duration)


def coerce(cfg) -> None:
    """ScenarioConfig.__post_init__'s part: a dict becomes an OperationsConfig, validated; the
    episode lasts `duration` ticks and starts at the depot."""
    ops = cfg.operations
    if isinstance(ops, dict):
        from .config import _build
        ops = _build(OperationsConfig, ops, "operations")
    if not isinstance(ops, OperationsConfig):
        raise ConfigError("operations", f"must be a mapping or null, got {type(ops).__name__}")
    ops.validate()
    ops.recharge_points = _cells("operations.recharge_points", ops.recharge_points, cfg.grid_size)
    if cfg.start_mode != "depot":
        raise ConfigError("start_mode", f"operations need start_mode 'depot' (UAVs fly home to "
                                        f"recharge), got {cfg.start_mode!r}")
    cfg.operations, cfg.t_max = ops, ops.duration


def _cells(name: str, value, size: int) -> list:
    """A list of [x, y] cells on the G x G grid."""
    if not isinstance(value, (list, tuple)):
        raise ConfigError(name, f"must be a list of [x, y] cells, got {value!r}")
    out = []
    for k, c in enumerate(value):
        if not (isinstance(c, (list, tuple)) and len(c) == 2):
            raise ConfigError(f"{name}[{k}]", f"must be an [x, y] cell, got {c!r}")
        for v in c:
            _range(f"{name}[{k}]", v, 0, size - 1, integer=True)
        out.append([int(c[0]), int(c[1])])
    return out
