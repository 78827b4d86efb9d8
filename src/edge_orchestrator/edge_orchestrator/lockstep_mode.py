"""The orchestrator node in lockstep mode (docs/lockstep.md): the ROS side of core.lockstep.

Per episode k a fresh facade (core.lockstep.open_episode, as the in-process runner opens it)
starts on the first /world/map naming k (core.lockstep.lockstep_config from the map and the
node's parameters, ledger_path included: every episode appends to one hash-chained reliability
record L, which the facade verifies when it opens it); messages naming k that
come before its map are held, and the services wait for it (up to tick_timeout_s). Statuses,
outcomes and WorldTicks are buffered per tick; once WorldTick t and every expected message of
t are in, or tick_timeout_s (wall clock) passed since WorldTick t came, tick t is applied in
the canonical order and AssignmentArray t (+ TaskArray t; payments and metrics at the end)
is published. Messages for an applied tick or an older episode are refused and counted.
In a campaign (`campaign_id`) one facade (core.lockstep.open_campaign, as the runner's
uav_crowd_eval.campaign) plays every episode (next_episode): rep, outcome counts and the trail
carry over, and its ledger, verified when the node starts, gives each UAV's rep back after a
restart. The campaign's ledger genesis is bound to the operator secret (authority.bind).
"""
from __future__ import annotations

import collections
import time

from rclpy.task import Future

from uav_crowd_msgs.msg import Cell, GridMap as GridMapMsg, TaskAssignment, WorldTick

from edge_orchestrator import conversions as conv
from edge_orchestrator.core.ledger import Ledger, campaign_genesis
from edge_orchestrator.core.lockstep import (LockstepEpisode, dispatch_fields, lockstep_config,
                                             next_episode, open_campaign, open_episode, tick_uav)
from edge_orchestrator.ops_report import append_ops
from edge_orchestrator.secure_reports import admit_report
from uav_crowd_common import names, qos

_EARLY_LIMIT = 10_000   # messages held for an episode whose map has not come yet


class LockstepMixin:
    """Mixed into OrchestratorNode when the `lockstep` parameter is true."""

    def _setup_lockstep(self, core_mode: str) -> None:
        self._core_mode = core_mode
        self.ep: LockstepEpisode | None = None
        self.orch = None
        self.episode = -1
        self.counts = collections.Counter()   # stale, lost_status, lost_outcome, timeouts, ...
        self._early: dict[int, list] = collections.defaultdict(list)
        self._waiters: dict[int, list] = collections.defaultdict(list)   # (Future, deadline)
        self._tick_seen: dict[int, float] = {}    # tick -> monotonic time WorldTick came
        self._campaign = self._check_campaign()    # the campaign facade, opened on the first map
        self.create_subscription(GridMapMsg, names.WORLD_MAP, self._on_map, qos.MAP_IN)
        self.create_subscription(WorldTick, names.WORLD_TICK, self._on_world_tick, qos.LOCKSTEP_IN,
                                 event_callbacks=qos.QUIET_SUB)
        period = min(max(self.params["tick_timeout_s"] / 10.0, 0.005), 0.1)
        self.create_timer(period, self._on_poll)

    # ---- episodes -------------------------------------------------------------------------
    def _on_map(self, msg: GridMapMsg) -> None:
        if not self.secure.admit(names.WORLD_MAP, msg):
            return
        k = int(msg.episode)
        if k < self.episode:
            return self._count("stale", f"map of episode {k} (now {self.episode})")
        if k == self.episode:
            return   # the same map again (transient local)
        with self._lock:
            if self.ep is not None and not self.ep.done:
                self._count("abandoned", f"episode {self.episode} left at tick {self.ep.tick}")
            p = self.params
            cfg = lockstep_config(int(msg.size), int(msg.t_max), int(msg.action_set),
                                  self._core_mode, p["gating"], p["redispatch_failed"],
                                  p["ledger_path"], eta=p["eta"] or None, eta_n0=p["eta_n0"],
                                  campaign_id=self._campaign and self._campaign[0],
                                  **dispatch_fields(p["dispatch"]))
            if self._campaign is None:
                self.ep = open_episode(cfg, self.authority, p["seed"], k)
            else:
                if self._campaign[1] is None:
                    self._campaign = (self._campaign[0], open_campaign(cfg, self.authority))
                self.ep = next_episode(self._campaign[1], p["seed"], k)
            self.episode = k
            self.ep.operations = bool(p["operations"])
            self.orch = self.ep.orch
            self.orch.use_energy(conv.energy_rule_from_map(msg))   # operations: Eq. (13) whole trips
            self._tick_seen = {}
            self.get_logger().info(f"episode {k}: G {msg.size}, t_max {msg.t_max}, "
                                   f"A{msg.action_set}")
            for old in [e for e in self._early if e < k]:
                self.counts["stale"] += len(self._early.pop(old))
            held = self._early.pop(k, [])
            for fut, _ in self._waiters.pop(k, []):
                fut.set_result(True)
            for old in [e for e in self._waiters if e < k]:
                for fut, _ in self._waiters.pop(old):
                    fut.set_result(False)
        for fn, m in held:
            fn(m)

    def _check_campaign(self):
        """(campaign name, None) in a campaign, else None; a campaign's ledger is verified now
        (the node refuses to start on a bad one, naming its first bad entry)."""
        p = self.params
        dispatch_fields(p["dispatch"])   # refused at start, naming the field
        if not p["campaign_id"]:
            return None
        name = self.authority.bind(p["campaign_id"])
        if p["ledger_path"]:
            try:
                ledger = Ledger(p["ledger_path"], campaign_genesis(name))
            except ValueError as err:
                raise ValueError(f"ledger_path: {err}") from None
            self.get_logger().info(f"campaign {p['campaign_id']}: ledger {p['ledger_path']}, "
                                   f"{ledger.count} entries verified, rep of {len(ledger.reps())} UAVs resumed")
        return (name, None)

    async def _episode_ready(self, k: int) -> bool:
        """True once episode k's facade is up (waits up to tick_timeout_s for its map)."""
        if k == self.episode and self.ep is not None:
            return True
        if k < self.episode:
            return False
        fut = Future()
        self._waiters[k].append((fut, time.monotonic() + self.params["tick_timeout_s"]))
        return bool(await fut)

    def _hold(self, k: int, fn, msg) -> bool:
        """A message naming a later episode than the current one: keep it for that map."""
        if k <= self.episode:
            return False
        if sum(map(len, self._early.values())) >= _EARLY_LIMIT:
            self._count("overflow", f"episode {k} message before its map")
        else:
            self._early[k].append((fn, msg))
        return True

    def _now_tick(self) -> float:
        return float(self.ep.tick) if self.ep is not None else 0.0

    # ---- services ---------------------------------------------------------------------------
    async def _lockstep_register(self, req, res):
        k = int(req.episode)
        if not await self._episode_ready(k):
            res.accepted, res.message = False, f"episode {k}: not current (now {self.episode})"
            self.counts["stale"] += 1
            return res
        return self._on_register(req, res)

    async def _lockstep_submit(self, req, res):
        k = int(req.episode)
        if not await self._episode_ready(k):
            res.accepted, res.message = False, f"episode {k}: not current (now {self.episode})"
            self.counts["stale"] += 1
            return res
        return self._on_submit(req, res)

    # ---- tick traffic -------------------------------------------------------------------------
    def _on_world_tick(self, msg: WorldTick, checked: bool = False) -> None:
        if not (checked or self.secure.admit(names.WORLD_TICK, msg)):
            return
        k = int(msg.episode)
        if self._hold(k, lambda m: self._on_world_tick(m, checked=True), msg):
            return
        if k != self.episode or self.ep is None:
            return self._count("stale", f"world tick {k}/{msg.tick} (now episode {self.episode})")
        uavs = [tick_uav(u.uav_id, u) for u in msg.uavs]
        with self._lock:
            if not self.ep.offer_tick(int(msg.tick), uavs, int(msg.uav_steps),
                                      int(msg.collision_events)):
                return self._count("stale", f"world tick {msg.tick} (pending {self.ep.tick})")
            self._tick_seen[int(msg.tick)] = time.monotonic()
            self._advance()

    def _lockstep_report(self, msg, kind: str) -> None:
        if not self.secure.limits.admit(names.UAV_STATUS if kind == "status" else names.UAV_OUTCOME, msg):
            return
        k = int(msg.episode)
        if self._hold(k, lambda m: self._lockstep_report(m, kind), msg):
            return
        env = conv.status_envelope(msg) if kind == "status" else conv.outcome_envelope(msg)
        with self._lock:
            if k == self.episode and self.ep is not None and not admit_report(
                    self.secure, names.UAV_STATUS if kind == "status" else names.UAV_OUTCOME, self.orch.registry, env):
                return
            if k != self.episode or self.ep is None or not self.ep.offer(
                    int(msg.tick), msg.uav_id, kind, int(msg.seq), env):
                return self._count("stale", f"{kind} of {msg.uav_id[:64]} for {k}/{msg.tick} "
                                            f"(pending {self.episode}/{self._now_tick():.0f})")
            self._advance()

    def _on_poll(self) -> None:
        now = time.monotonic()
        for k in list(self._waiters):
            keep = []
            for fut, deadline in self._waiters[k]:
                if deadline <= now:
                    fut.set_result(False)
                else:
                    keep.append((fut, deadline))
            self._waiters[k] = keep
            if not keep:
                del self._waiters[k]
        with self._lock:
            ep = self.ep
            if ep is None or ep.done or not ep.has_world_tick():
                return
            limit = self.params["first_tick_timeout_s" if ep.tick == 0 else "tick_timeout_s"]
            if now - self._tick_seen.get(ep.tick, now) >= limit:
                self._advance(force=True)

    def _count(self, what: str, text: str) -> None:
        self.counts[what] += 1
        self.get_logger().warning(f"refused ({what}): {text}")

    # ---- applying a tick ------------------------------------------------------------------------
    def _advance(self, force: bool = False) -> None:
        while self.ep is not None and not self.ep.done and self.ep.has_world_tick() and (
                force or self.ep.ready()):
            force = False
            ok, res = self._guard("tick", self.ep.apply)
            if not ok:   # a bug: skip the tick rather than stall the episode
                self.ep.skip()
                continue
            self._publish_tick(res)
            self._tick_seen.pop(res.tick, None)

    def _publish_tick(self, res) -> None:
        ep, orch, stamp = self.ep, self.orch, self.get_clock().now().to_msg()
        if res.lost:
            self.counts["timeouts"] += 1
            self.counts["lost_status"] += sum(s for s, _ in res.lost.values())
            self.counts["lost_outcome"] += sum(o for _, o in res.lost.values())
            self.get_logger().warning(f"episode {ep.episode} tick {res.tick}: applied without "
                                      f"{dict(sorted(res.lost.items()))} (statuses, outcomes)")
        for uid, kind, why in res.rejected:
            self.get_logger().warning(f"rejected {kind} of {uid}: {why}")
        for uid in res.dropped:
            self.get_logger().warning(f"episode {ep.episode} tick {res.tick}: {uid} dropped: silent "
                                      f"past the heartbeat deadline ({orch.monitor.deadline:g} ticks)")
        out = conv.assignments_to_msg(res.assignments, orch.pool, ep.episode, res.tick, stamp)
        out.episode_done = res.done
        out.withdrawals = [self._withdrawal(uid, tid, res.tick, stamp) for uid, tid in res.withdrawals]
        if res.done:
            self._publish_results(res.report, stamp)
        self.pub_assign.publish(self.secure.seal(names.ORCH_ASSIGNMENTS, out))
        if res.ops is not None:
            self.get_logger().info(append_ops(self.params["operations_report"], res.ops, ep.episode,
                                              self.params["seed"], self.params["method"]))
        # the pool (views, recording) after the answer the tick waits for, as dispatch_round
        self.pub_tasks.publish(self.secure.seal(names.ORCH_TASKS, conv.tasks_to_msg(
            orch.pool.view(), ep.episode, res.tick, stamp)))
        for a in res.assignments:
            self.get_logger().info(f"t {res.tick}: {a.task_id} -> {a.uav_id}"
                                   + (" (re-dispatch)" if a.reassignment else ""))

    def _withdrawal(self, uav_id, task_id, tick, stamp) -> TaskAssignment:
        task = self.orch.pool.tasks[task_id]
        return TaskAssignment(stamp=stamp, episode=self.ep.episode, tick=tick, uav_id=uav_id,
                              task_id=task_id, goal=Cell(x=task.goal[0], y=task.goal[1]),
                              region_radius=float(task.region_radius), urgency=float(task.urgency))

    def _publish_results(self, report, stamp) -> None:
        p, k = self.params, self.ep.episode
        self.pub_pay.publish(self.secure.seal(names.ORCH_PAYMENTS, conv.payments_to_msg(report, k, stamp)))
        self.pub_metrics.publish(self.secure.seal(names.ORCH_METRICS, conv.metrics_to_msg(
            report, k, p["seed"], p["method"], stamp)))
        self.last_report = report
        m = report.metrics
        self.get_logger().info(f"episode {k} ended at tick {self.ep.tick}: success {m.success:.2f}, "
                               f"utility {m.utility:.3f}, {m.rejections} rejected inputs")
