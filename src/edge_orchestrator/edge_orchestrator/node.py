"""The edge orchestrator node: the ROS side of edge_orchestrator.core.lockstep (docs/lockstep.md).

Per episode k a fresh facade (core.lockstep.open_episode, as the in-process runner opens it)
starts on the first /world/map naming k (core.lockstep.lockstep_config from the map and the
node's parameters, ledger_path included: every episode appends to one hash-chained reliability
record L, which the facade verifies when it opens it); messages naming k that come before its
map are held, and the services (register_uav with a credential token, submit_task) wait for it
up to tick_timeout_s (edge_orchestrator.early). Signed statuses, outcomes and WorldTicks are
buffered per tick; once WorldTick t and every expected message of t are in, or tick_timeout_s
(wall clock) passed since WorldTick t came, tick t is applied in the canonical order and
AssignmentArray t (+ TaskArray t; payments and metrics at the end) is published. Messages for
an applied tick or an older episode are refused and counted; every input the facade refuses
is counted and logged by the core, and the node never lets one escape a callback.
In a campaign (`campaign_id`) one facade (core.lockstep.open_campaign, as the runner's
uav_crowd_eval.campaign) plays every episode (next_episode): rep, outcome counts and the trail
carry over, and its ledger, verified when the node starts, gives each UAV's rep back after a
restart. The campaign's ledger genesis is bound to the operator secret (authority.bind).
Core time is the tick number; a UAV silent past the facade's deadline (in ticks) is dropped.
"""
from __future__ import annotations

import collections
import sys
import threading
import time

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from uav_crowd_msgs.msg import (AssignmentArray, Cell, EpisodeMetrics as EpisodeMetricsMsg,
                                GridMap as GridMapMsg, PaymentArray, TaskArray, TaskAssignment,
                                TaskOutcome, UavStatus, WorldTick)
from uav_crowd_msgs.srv import RegisterUav, SubmitTask

from edge_orchestrator import conversions as conv
from edge_orchestrator.core import enrolment
from edge_orchestrator.core.credentials import (CredentialAuthority, load_secret,
                                                make_throwaway_secret)
from edge_orchestrator.core.ledger import Ledger, campaign_genesis
from edge_orchestrator.core.lockstep import (LockstepEpisode, dispatch_fields, lockstep_config,
                                             next_episode, open_campaign, open_episode, tick_uav)
from edge_orchestrator.core.validation import Rejected
from edge_orchestrator.early import Early
from edge_orchestrator.ops_report import append_ops
from edge_orchestrator.params import CORE_MODE, ORCHESTRATOR
from edge_orchestrator.secure_reports import admit_report
from uav_crowd_common import names, qos
from uav_crowd_common.drain import create_drained_subscription
from uav_crowd_common.params import declare_all
from uav_crowd_common.runtime import run_nodes
from uav_crowd_common.secure_node import SecureNode
from uav_crowd_common.secure_service import serving


class OrchestratorNode(Node):
    def __init__(self, node_name: str = names.NODE_ORCHESTRATOR, **kwargs):
        super().__init__(node_name, **kwargs)
        p = self.params = declare_all(self, ORCHESTRATOR)
        self._lock = threading.RLock()   # the services may run on another executor thread
        self._core_mode = CORE_MODE[p["mode"]]
        self.episode = -1
        self.ep: LockstepEpisode | None = None
        self.orch = None
        self.internal_errors = 0
        self.last_report = None
        self.counts = collections.Counter()   # stale, lost_status, lost_outcome, timeouts, ...
        self.early = Early(p["tick_timeout_s"])
        self._tick_seen: dict[int, float] = {}    # tick -> monotonic time WorldTick came
        self.secure = SecureNode(self, owned=(names.ORCH_ASSIGNMENTS, names.ORCH_TASKS, names.ORCH_PAYMENTS,
                                              names.ORCH_METRICS, names.SRV_REGISTER_UAV, names.SRV_SUBMIT_TASK))
        self.authority = CredentialAuthority(self._load_secret(p))   # survives episodes

        self.pub_assign = self.create_publisher(AssignmentArray, names.ORCH_ASSIGNMENTS, qos.LOCKSTEP,
                                                 event_callbacks=qos.QUIET_PUB)
        self.pub_tasks = self.create_publisher(TaskArray, names.ORCH_TASKS, qos.LOCKSTEP, event_callbacks=qos.QUIET_PUB)
        self.pub_pay = self.create_publisher(PaymentArray, names.ORCH_PAYMENTS, qos.EPISODE_RESULTS,
                                              event_callbacks=qos.QUIET_PUB)
        self.pub_metrics = self.create_publisher(EpisodeMetricsMsg, names.ORCH_METRICS,
                                                 qos.EPISODE_RESULTS, event_callbacks=qos.QUIET_PUB)
        # The service handlers are coroutines that may await the episode's map. A coroutine
        # holds its callback group while it waits, so in the node's default (mutually exclusive)
        # group it would shut out the map subscription and the poll timer that end the wait:
        # a deadlock whenever a request came before its map.
        services = ReentrantCallbackGroup()
        register = self.create_service(RegisterUav, names.SRV_REGISTER_UAV, serving(
            self.secure, names.SRV_REGISTER_UAV, self._on_register),
                                       qos_profile=qos.SERVICE, callback_group=services)
        qos.introspect(self, register, contents=False)   # its requests carry credential tokens
        qos.introspect(self, self.create_service(SubmitTask, names.SRV_SUBMIT_TASK, serving(
            self.secure, names.SRV_SUBMIT_TASK, self._on_submit),
                                                 qos_profile=qos.SERVICE, callback_group=services))
        events = SubscriptionEventCallbacks(incompatible_qos=self._on_incompatible_qos)
        create_drained_subscription(self, UavStatus, names.UAV_STATUS, lambda m: self._on_report(m, "status"),
                                    qos.inbox(qos.status(p["heartbeat_deadline_s"])), event_callbacks=events)
        create_drained_subscription(self, TaskOutcome, names.UAV_OUTCOME, lambda m: self._on_report(m, "outcome"),
                                    qos.LOCKSTEP_IN, event_callbacks=qos.QUIET_SUB)
        self._campaign = self._check_campaign()    # the campaign facade, opened on the first map
        self.create_subscription(GridMapMsg, names.WORLD_MAP, self._on_map, qos.MAP_IN)
        self.create_subscription(WorldTick, names.WORLD_TICK, self._on_world_tick, qos.LOCKSTEP_IN,
                                 event_callbacks=qos.QUIET_SUB)
        self.create_timer(min(max(p["tick_timeout_s"] / 10.0, 0.005), 0.1), self._on_poll)
        self.get_logger().info(
            f"orchestrator: mode {p['mode']}, gating {'on' if p['gating'] else 'off'}"
            f", redispatch_failed {p['redispatch_failed']}, tick timeout {p['tick_timeout_s']} s")

    # ---- set-up --------------------------------------------------------------------------
    def _load_secret(self, p) -> bytes:
        if self.secure.enabled and not p["secret_file"]:
            return enrolment.secret_from(self.secure.keystore)
        try:
            return load_secret(p["secret_file"] or None)
        except OSError as err:
            raise ValueError(f"secret_file: cannot read {p['secret_file']}: {err.strerror}") from None
        except ValueError as err:
            if p["secret_file"] or not p["allow_throwaway_secret"]:
                raise
            self.get_logger().warning(f"{err}; using a throwaway secret (demo only: credentials "
                                      "issued elsewhere will not verify)")
            return make_throwaway_secret()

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

    # ---- time and helpers ----------------------------------------------------------------
    def now(self) -> float:
        """Core clock: the pending tick of the episode."""
        return float(self.ep.tick) if self.ep is not None else 0.0

    @property
    def rejections(self):
        """reason -> count of every refused input since start (the core's counter)."""
        return self.orch.rejections if self.orch is not None else collections.Counter()

    def _guard(self, what: str, fn, *args):
        """Run a core call; a Rejected is logged (the core counted it); returns (ok, value|reason)."""
        try:
            with self._lock:
                return True, fn(*args)
        except Rejected as rej:
            self.get_logger().warning(f"rejected {what}: {rej}")
            return False, str(rej)
        except Exception as exc:  # a bug must not take the node down; make it visible
            self.internal_errors += 1
            self.get_logger().error(f"{what} failed: {type(exc).__name__}: {exc}")
            return False, f"internal error: {type(exc).__name__}"

    def issue_credential(self, uav_id: str):
        """Operator side (demo/tests in this process): a Credential for uav_id."""
        return self.authority.issue(uav_id, self.now())

    def _count(self, what: str, text: str) -> None:
        self.counts[what] += 1
        self.get_logger().warning(f"refused ({what}): {text}")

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
            self.ep.orch.use_energy(conv.energy_rule_from_map(msg))   # operations: Eq. (13) whole trips
            self.orch = self.ep.orch
            self._tick_seen = {}
            self.get_logger().info(f"episode {k}: G {msg.size}, t_max {msg.t_max}, "
                                   f"A{msg.action_set}")
            held, stale = self.early.opened(k)
            self.counts["stale"] += stale
        for fn, m in held:
            fn(m)

    async def _episode_ready(self, k: int) -> bool:
        """True once episode k's facade is up (waits up to tick_timeout_s for its map)."""
        if k == self.episode and self.ep is not None:
            return True
        if k < self.episode:
            return False
        return bool(await self.early.wait(k))

    def _hold(self, k: int, fn, msg) -> bool:
        """A message naming a later episode than the current one: keep it for that map."""
        if k <= self.episode:
            return False
        if not self.early.hold(k, fn, msg):
            self._count("overflow", f"episode {k} message before its map")
        return True

    # ---- services ---------------------------------------------------------------------------
    async def _on_register(self, req: RegisterUav.Request, res: RegisterUav.Response):
        if not await self._current(req, res):
            return res
        uav_id, profile = conv.profile_from_msg(req.profile)
        ok, why = self._guard("register_uav", self.orch.register, uav_id, profile,
                              req.credential, self.now())
        res.accepted = ok
        if ok:
            res.message, res.rep = "registered", float(self.orch.registry.uavs[uav_id].status.rep)
            self.get_logger().info(f"registered {uav_id} (rep {res.rep:.3f})")
        else:
            res.message = why
        return res

    async def _on_submit(self, req: SubmitTask.Request, res: SubmitTask.Response):
        if not await self._current(req, res):
            return res
        now = self.now()
        args = conv.task_arguments(req.task, now - self.orch.episode_start)
        ok, why = self._guard("submit_task", lambda: self.orch.submit_task(now=now, **args))
        res.accepted, res.message = ok, ("queued" if ok else why)
        res.task_id = req.task.task_id if ok else ""
        return res

    async def _current(self, req, res) -> bool:
        """The request's episode is up and the guard lets it in; else res says why."""
        k = int(req.episode)
        if not await self._episode_ready(k):
            res.accepted, res.message = False, f"episode {k}: not current (now {self.episode})"
            self.counts["stale"] += 1
            return False
        name = names.SRV_REGISTER_UAV if isinstance(req, RegisterUav.Request) else names.SRV_SUBMIT_TASK
        why = self.secure.request_refused(name, req)
        if why:
            res.accepted, res.message = False, why
            return False
        return True

    def _on_incompatible_qos(self, event) -> None:
        self.get_logger().error(f"a {names.UAV_STATUS} publisher has incompatible QoS (policy "
                                f"{event.last_policy_kind}); publish with uav_crowd_common.qos.status")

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

    def _on_report(self, msg, kind: str) -> None:
        topic = names.UAV_STATUS if kind == "status" else names.UAV_OUTCOME
        if not self.secure.limits.admit(topic, msg):
            return
        k = int(msg.episode)
        if self._hold(k, lambda m: self._on_report(m, kind), msg):
            return
        env = conv.status_envelope(msg) if kind == "status" else conv.outcome_envelope(msg)
        with self._lock:
            if k == self.episode and self.ep is not None and not admit_report(
                    self.secure, topic, self.orch.registry, env):
                return
            if k != self.episode or self.ep is None or not self.ep.offer(
                    int(msg.tick), msg.uav_id, kind, int(msg.seq), env):
                return self._count("stale", f"{kind} of {msg.uav_id[:64]} for {k}/{msg.tick} "
                                            f"(pending {self.episode}/{self.now():.0f})")
            self._advance()

    def _on_poll(self) -> None:
        now = time.monotonic()
        self.early.expire(now)
        with self._lock:
            ep = self.ep
            if ep is None or ep.done or not ep.has_world_tick():
                return
            limit = self.params["first_tick_timeout_s" if ep.tick == 0 else "tick_timeout_s"]
            if now - self._tick_seen.get(ep.tick, now) >= limit:
                self._advance(force=True)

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


def main(args=None) -> None:
    sys.exit(run_nodes([OrchestratorNode], args=args))
