"""Per-field limits of every message the system exchanges: one declarative table per type.

A receiver checks a message against its type's table before the message has any effect
(uav_crowd_common.field_limits, after the seal): a number outside its range or NaN/inf where
none is meaningful, an id not of the id form, an undefined enum value is OUT_OF_RANGE; a string
or array longer than its bound is OVERSIZED. Both are counted like the guard's reasons. A cell
coordinate must lie inside the grid: the receiver's last admitted map, else names.MAX_GRID.
Numeric types bound the rest (a uint32 is never negative). The tables mirror the comments of
uav_crowd_msgs and the orchestrator core's own checks; `check` never raises, and a type with no
table is refused (a new message must be given its limits).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Optional

from uav_crowd_common import names
from uav_crowd_common.security.guard import OUT_OF_RANGE, OVERSIZED, Refusal
from uav_crowd_common.security.tags import TAG_BYTES

MAX_ID_LEN = 64
ID_RE = re.compile(r"[A-Za-z0-9_.:\-]+")   # uav, task, method and node ids
HEX_RE = re.compile(r"[0-9a-f]*")
MAX_TICK = 10**7          # ticks, steps, deadlines (the orchestrator core's bound on steps)
MAX_REAL = 1e9            # task value, utility, costs: finite and at most this
MAX_TEXT = 1024           # free text: a reply's message
MAX_CELLS = names.MAX_GRID**2
MAX_TASKS = 10_000        # tasks in a pool (ScenarioConfig.n_tasks, the orchestrator's max_tasks)
GRID = "grid"             # a bound meaning "the grid size" (the receiver's map)


@dataclass(frozen=True)
class Num:
    """lo <= x <= hi (GRID: the grid size; integer fields below it); `nan`: NaN allowed."""
    lo: float
    hi: object
    nan: bool = False

    def check(self, value, grid: int) -> Optional[Refusal]:
        x = float(value)
        if x != x:
            return None if self.nan else Refusal(OUT_OF_RANGE, ": NaN")
        hi = (grid - 1 if isinstance(value, int) else grid) if self.hi == GRID else self.hi
        if not self.lo <= x <= hi:
            return Refusal(OUT_OF_RANGE, f": {value!r} outside [{self.lo}, {hi}]")
        return None


@dataclass(frozen=True)
class Text:
    """A string of at most max_len chars matching `form` (empty allowed when `empty`)."""
    max_len: int
    form: Optional[re.Pattern] = None
    empty: bool = False

    def check(self, value, grid: int) -> Optional[Refusal]:
        if len(value) > self.max_len:
            return Refusal(OVERSIZED, f": {len(value)} chars exceeds {self.max_len}")
        if not value:
            return None if self.empty else Refusal(OUT_OF_RANGE, ": empty")
        if self.form is not None and not self.form.fullmatch(value):
            return Refusal(OUT_OF_RANGE, f": {value[:64]!r} is not of the form {self.form.pattern}")
        return None


@dataclass(frozen=True)
class OneOf:
    values: tuple

    def check(self, value, grid: int) -> Optional[Refusal]:
        return None if value in self.values else Refusal(OUT_OF_RANGE, f": {value!r} not in {self.values}")


@dataclass(frozen=True)
class Sub:
    """A nested message, checked against its own type's table."""
    def check(self, value, grid: int) -> Optional[Refusal]:
        return _walk(value, grid)


@dataclass(frozen=True)
class Many:
    """An array of at most max_len items, each within `item`."""
    max_len: int
    item: object = Sub()

    def check(self, value, grid: int) -> Optional[Refusal]:
        if len(value) > self.max_len:
            return Refusal(OVERSIZED, f": {len(value)} items exceeds {self.max_len}")
        check = self.item.check
        for i, v in enumerate(value):
            refusal = check(v, grid)
            if refusal is not None:
                return Refusal(refusal.reason, f"[{i}]{refusal.text}")
        return None


@dataclass(frozen=True)
class Sized:
    """Bytes of at most max_len (each byte is meaningful)."""
    max_len: int

    def check(self, value, grid: int) -> Optional[Refusal]:
        return None if len(value) <= self.max_len else Refusal(OVERSIZED, f": {len(value)} bytes exceeds {self.max_len}")


FREE = None   # a field every value of whose type is meaningful (bools, stamps, seeds)
ID, MAYBE_ID = Text(MAX_ID_LEN, ID_RE), Text(MAX_ID_LEN, ID_RE, empty=True)
UNIT, UNIT_OR_NAN, TICK = Num(0.0, 1.0), Num(0.0, 1.0, nan=True), Num(0, MAX_TICK)
COORD, RADIUS = Num(0, GRID), Num(0.0, 2 * names.MAX_GRID)
COST, REAL = Num(0.0, MAX_REAL), Num(-MAX_REAL, MAX_REAL)
ROUTE_COST = Num(0.0, math.inf, nan=True)   # a failed plan reports inf (or NaN) costs
CELLS = Many(MAX_CELLS)
SEAL = Sub()

TABLES: dict = {
    "Seal": {"signer": MAYBE_ID, "seq": FREE, "signature": Text(128, HEX_RE, empty=True),
             "tag_for": Many(names.MAX_UAVS, ID), "tags": Sized(names.MAX_UAVS * TAG_BYTES)},
    "Cell": {"x": COORD, "y": COORD},
    "WorldTick": {"stamp": FREE, "episode": FREE, "tick": TICK, "t_max": Num(1, names.MAX_T_MAX),
                  "map_version": FREE, "uav_steps": Num(0, names.MAX_UAVS * MAX_TICK),
                  "collision_events": FREE, "uavs": Many(names.MAX_UAVS), "seal": SEAL},
    "UavObservation": {"uav_id": ID, "cell": Sub(), "energy": UNIT, "in_contact": FREE, "alive": FREE,
                       "active": FREE, "reached": FREE, "delivery_failed": FREE, "collided": FREE,
                       "crashed": FREE, "out_of_energy": FREE, "dropped": FREE},
    "GridMap": {"stamp": FREE, "episode": FREE, "version": FREE, "size": Num(1, names.MAX_GRID),
                "obstacles": CELLS, "restricted": CELLS, "restricted_mode": OneOf((0, 1)),
                "region_center": Sub(), "region_radius": RADIUS, "t_max": Num(1, names.MAX_T_MAX),
                "action_set": OneOf((4, 8)), "recharge_points": CELLS, "energy_reserve": Num(0.0, 1.0),
                "seal": SEAL},
    "UavAction": {"stamp": FREE, "episode": FREE, "tick": TICK, "uav_id": ID, "action": Num(0, 7),
                  "flying": FREE, "new_target": FREE, "target": Sub(), "target_radius": RADIUS,
                  "used_planner": FREE, "seal": SEAL},
    "TaskAssignment": {"stamp": FREE, "episode": FREE, "tick": TICK, "uav_id": ID, "task_id": ID,
                       "goal": Sub(), "region_radius": RADIUS, "urgency": UNIT, "reassignment": FREE,
                       "waypoints": CELLS},
    "AssignmentArray": {"stamp": FREE, "episode": FREE, "tick": TICK, "episode_done": FREE,
                        "assignments": Many(names.MAX_UAVS), "withdrawals": Many(names.MAX_UAVS),
                        "seal": SEAL},
    "Task": {"task_id": ID, "goal": Sub(), "region_radius": RADIUS, "urgency": Num(1e-12, 1.0),
             "payload_required_kg": Num(0.0, 1e4), "deadline_tick": TICK, "value": COST,
             "state": Num(0, 6), "assigned_uav": MAYBE_ID},
    "TaskArray": {"stamp": FREE, "episode": FREE, "tick": TICK, "tasks": Many(MAX_TASKS), "seal": SEAL},
    "PaymentRecord": {"uav_id": ID, "task_id": MAYBE_ID, "contribution": Num(0.0, MAX_REAL, nan=True),
                      "payment": Num(0.0, MAX_REAL, nan=True), "rep": UNIT_OR_NAN},
    "PaymentArray": {"stamp": FREE, "episode": FREE, "records": Many(MAX_TASKS + names.MAX_UAVS),
                     "total_payment": Num(0.0, MAX_REAL, nan=True), "gini": UNIT_OR_NAN, "seal": SEAL},
    "EpisodeMetrics": {"stamp": FREE, "episode": FREE, "seed": FREE, "method": ID,
                       "success": UNIT_OR_NAN, "utility": Num(-MAX_REAL, MAX_REAL, nan=True),
                       "payment": Num(0.0, MAX_REAL, nan=True), "gini": UNIT_OR_NAN,
                       "coll_per_step": Num(0.0, MAX_REAL, nan=True),
                       "reach_steps": Num(0.0, MAX_TICK, nan=True), "energy_left": UNIT_OR_NAN,
                       "v_task": Num(-MAX_REAL, MAX_REAL, nan=True), "c_col": Num(0.0, MAX_REAL, nan=True),
                       "rejected_inputs": FREE, "seal": SEAL},
    "UavStatus": {"stamp": FREE, "uav_id": ID, "episode": FREE, "tick": TICK, "cell": Sub(),
                  "energy": UNIT, "payload_kg": Num(0.0, 1e4), "state": Num(0, 4), "rep": UNIT,
                  "task_id": MAYBE_ID, "seq": FREE, "signature": Text(128, HEX_RE, empty=True)},
    "TaskOutcome": {"stamp": FREE, "episode": FREE, "tick": TICK, "uav_id": ID, "task_id": ID,
                    "success": FREE, "collision": FREE, "dropout": FREE, "handback": FREE, "steps": TICK,
                    "energy_used": UNIT,
                    "distance": Num(0.0, 2 * MAX_TICK), "seq": FREE, "signature": Text(128, HEX_RE, empty=True)},
    "SecurityCounters": {"stamp": FREE, "node": ID, "reasons": Many(32, ID), "counts": Many(32, Num(0, math.inf)),
                         "seal": SEAL},
    "UavProfile": {"uav_id": ID, "owner_kind": Num(0, 2), "payload_capacity_kg": Num(0.0, 1e4),
                   "energy_capacity": Num(1e-12, 1e7), "rep_prior": UNIT},
    "RegisterUav_Request": {"episode": FREE, "profile": Sub(), "credential": Text(4096, empty=True), "seal": SEAL},
    "RegisterUav_Response": {"accepted": FREE, "message": Text(MAX_TEXT, empty=True), "rep": UNIT, "seal": SEAL},
    "SubmitTask_Request": {"episode": FREE, "task": Sub(), "seal": SEAL},
    "SubmitTask_Response": {"accepted": FREE, "message": Text(MAX_TEXT, empty=True), "task_id": MAYBE_ID, "seal": SEAL},
    "PlanRoute_Request": {"map_version": FREE, "start": Sub(), "goal": Sub(), "algorithm": Num(0, 3),
                          "lambda_l": COST, "lambda_o": COST, "lambda_z": COST, "lambda_e": COST,
                          "time_budget_s": Num(0.0, math.inf), "seed": FREE, "seal": SEAL},
    "PlanRoute_Response": {"success": FREE, "message": Text(MAX_TEXT, empty=True), "waypoints": CELLS,
                           "cost_j": ROUTE_COST, "length": ROUTE_COST, "near_obstacle": ROUTE_COST,
                           "zone_violations": ROUTE_COST, "energy": ROUTE_COST, "iterations": FREE,
                           "time_s": Num(0.0, math.inf), "proven_optimal": FREE, "seal": SEAL},
}


def check(msg, grid: int = names.MAX_GRID) -> Optional[Refusal]:
    """The first field of msg outside its limits, as a Refusal naming it; None when within."""
    try:
        if type(msg).__name__ == "GridMap":   # a map's cells lie in that map
            grid = msg.size
        refusal = _walk(msg, max(1, min(int(grid), names.MAX_GRID)))
        return None if refusal is None else Refusal(refusal.reason, type(msg).__name__ + refusal.text)
    except Exception as exc:   # a malformed message object: refused, never raised
        return Refusal(OUT_OF_RANGE, f"{type(msg).__name__}: {type(exc).__name__}: {exc}")


_CHECKED = {name: tuple((f, s) for f, s in table.items() if s is not FREE) for name, table in TABLES.items()}


def _walk(msg, grid: int) -> Optional[Refusal]:
    """The first refusal in msg, its text the field's path below msg (".target.x: ...")."""
    checked = _CHECKED.get(type(msg).__name__)
    if checked is None:
        return Refusal(OUT_OF_RANGE, f": no limits for type {type(msg).__name__}")
    for field, spec in checked:
        refusal = spec.check(getattr(msg, field), grid)
        if refusal is not None:
            return Refusal(refusal.reason, f".{field}{refusal.text}")
    return None
