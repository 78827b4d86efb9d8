"""The edge orchestrator node: a thin ROS shell over edge_orchestrator.core.Orchestrator.

Services: register_uav (profile + credential token), submit_task. Subscriptions: signed
/uav/status (also the heartbeat) and /uav/outcome. Timers: dispatch rounds (publishing
/orchestrator/assignments, possibly empty, and /orchestrator/tasks) and the application
heartbeat deadline check. The status subscription also requests a QoS deadline and
liveliness lease (qos.status); a liveliness loss feeds on_liveliness_lost for each UAV
whose status publisher node (named after its uav_id) left the graph, and every such event
triggers an immediate deadline check. Every refused input is counted
and logged by the core; the node never lets one escape a callback.

Core time = seconds of the node's clock (use_sim_time works) since the node started,
divided by tick_period_s: one core clock unit is one world step.
"""
from __future__ import annotations

import collections
import sys
import threading
from typing import Optional

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from uav_crowd_msgs.msg import (AssignmentArray, EpisodeMetrics as EpisodeMetricsMsg,
                                PaymentArray, TaskArray, TaskOutcome, UavStatus)
from uav_crowd_msgs.srv import RegisterUav, SubmitTask

from edge_orchestrator import conversions as conv
from edge_orchestrator.core.credentials import (CredentialAuthority, load_secret,
                                                make_throwaway_secret)
from edge_orchestrator.core import enrolment
from edge_orchestrator.core.dispatch import DispatchParams
from edge_orchestrator.core.dropout import DropoutParams
from edge_orchestrator.core.orchestrator import Orchestrator, OrchestratorConfig
from edge_orchestrator.core.validation import Rejected
from edge_orchestrator.lockstep_mode import LockstepMixin
from edge_orchestrator.params import CORE_MODE, ORCHESTRATOR
from uav_crowd_common import names, qos
from uav_crowd_common.drain import create_drained_subscription
from uav_crowd_common.params import declare_all
from uav_crowd_common.runtime import run_nodes
from uav_crowd_common.secure_node import SecureNode
from uav_crowd_common.secure_service import serving


class OrchestratorNode(LockstepMixin, Node):
    def __init__(self, node_name: str = names.NODE_ORCHESTRATOR, **kwargs):
        super().__init__(node_name, **kwargs)
        p = self._declare_parameters()
        self.params = p
        self._lock = threading.RLock()   # end_episode() may come from another thread
        self._t0_ns = self.get_clock().now().nanoseconds
        self.episode = 0
        self.internal_errors = 0
        self.last_report = None
        self._live_watch: set[str] = set()   # UAVs whose status node is named after them
        self.secure = SecureNode(self, owned=(names.ORCH_ASSIGNMENTS, names.ORCH_TASKS, names.ORCH_PAYMENTS,
                                              names.ORCH_METRICS, names.SRV_REGISTER_UAV, names.SRV_SUBMIT_TASK))
        self.authority = CredentialAuthority(self._load_secret(p))   # survives episodes
        self.lockstep = p["lockstep"]
        if not self.lockstep:
            config = OrchestratorConfig(
                grid_size=p["grid_size"], mode=CORE_MODE[p["mode"]], t_max=p["t_max"],
                dispatch=DispatchParams(gating=p["gating"]),
                dropout=DropoutParams(deadline=p["heartbeat_deadline_s"] / p["tick_period_s"]),
                ledger_path=p["ledger_path"] or None, redispatch_failed=p["redispatch_failed"])
            self.orch = Orchestrator(config, self.authority, p["seed"])

        self.pub_assign = self.create_publisher(AssignmentArray, names.ORCH_ASSIGNMENTS, qos.LOCKSTEP,
                                                 event_callbacks=qos.QUIET_PUB)
        self.pub_tasks = self.create_publisher(TaskArray, names.ORCH_TASKS, qos.LOCKSTEP, event_callbacks=qos.QUIET_PUB)
        self.pub_pay = self.create_publisher(PaymentArray, names.ORCH_PAYMENTS, qos.EPISODE_RESULTS,
                                              event_callbacks=qos.QUIET_PUB)
        self.pub_metrics = self.create_publisher(EpisodeMetricsMsg, names.ORCH_METRICS,
                                                 qos.EPISODE_RESULTS, event_callbacks=qos.QUIET_PUB)
        lock = self.lockstep
        # The lockstep handlers are coroutines that may await the episode's map. A coroutine
        # holds its callback group while it waits, so in the node's default (mutually exclusive)
        # group it would shut out the map subscription and the poll timer that end the wait:
        # a deadlock whenever a request came before its map.
        services = ReentrantCallbackGroup()
        register = self.create_service(RegisterUav, names.SRV_REGISTER_UAV, serving(
            self.secure, names.SRV_REGISTER_UAV, self._lockstep_register if lock else self._on_register),
                                       qos_profile=qos.SERVICE, callback_group=services)
        qos.introspect(self, register, contents=False)   # its requests carry credential tokens
        qos.introspect(self, self.create_service(SubmitTask, names.SRV_SUBMIT_TASK, serving(
            self.secure, names.SRV_SUBMIT_TASK, self._lockstep_submit if lock else self._on_submit),
                                                 qos_profile=qos.SERVICE, callback_group=services))
        events = SubscriptionEventCallbacks(deadline=self._on_deadline_missed,
                                            liveliness=self._on_liveliness_changed,
                                            incompatible_qos=self._on_incompatible_qos)
        on_status = (lambda m: self._lockstep_report(m, "status")) if lock else self._on_status
        on_outcome = (lambda m: self._lockstep_report(m, "outcome")) if lock else self._on_outcome
        create_drained_subscription(self, UavStatus, names.UAV_STATUS, on_status,
                                    qos.inbox(qos.status(p["heartbeat_deadline_s"])), event_callbacks=events)
        create_drained_subscription(self, TaskOutcome, names.UAV_OUTCOME, on_outcome, qos.LOCKSTEP_IN,
                                    event_callbacks=qos.QUIET_SUB)
        if lock:
            self._setup_lockstep(CORE_MODE[p["mode"]])
            self.get_logger().info(
                f"orchestrator (lockstep): mode {p['mode']}, gating {'on' if p['gating'] else 'off'}"
                f", redispatch_failed {p['redispatch_failed']}, tick timeout {p['tick_timeout_s']} s")
            return
        self.create_timer(p["dispatch_period_s"], self.dispatch_round)
        check_period = min(max(p["heartbeat_deadline_s"] / 4.0, 0.01), 1.0)
        self.create_timer(check_period, self.check_deadlines)
        if p["episode_length_s"] > 0:
            self.create_timer(p["episode_length_s"], self.end_episode)
        self.get_logger().info(
            f"orchestrator: mode {p['mode']}, gating {'on' if p['gating'] else 'off'}, heartbeat "
            f"deadline {p['heartbeat_deadline_s']} s, dispatch every {p['dispatch_period_s']} s")

    # ---- set-up --------------------------------------------------------------------------
    def _declare_parameters(self) -> dict:
        return declare_all(self, ORCHESTRATOR)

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

    # ---- time and helpers ----------------------------------------------------------------
    def now(self) -> float:
        """Core clock: steps since the node started, on the node's clock (never negative);
        lockstep: the pending tick of the episode."""
        if self.lockstep:
            return self._now_tick()
        elapsed = (self.get_clock().now().nanoseconds - self._t0_ns) / 1e9
        return max(elapsed, 0.0) / self.params["tick_period_s"]

    def tick(self) -> int:
        return int(max(self.now() - self.orch.episode_start, 0.0))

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

    # ---- services ------------------------------------------------------------------------
    def _on_register(self, req: RegisterUav.Request, res: RegisterUav.Response):
        why = self.secure.request_refused(names.SRV_REGISTER_UAV, req)
        if why:
            res.accepted, res.message = False, why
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

    def _on_submit(self, req: SubmitTask.Request, res: SubmitTask.Response):
        why = self.secure.request_refused(names.SRV_SUBMIT_TASK, req)
        if why:
            res.accepted, res.message = False, why
            return res
        now = self.now()
        args = conv.task_arguments(req.task, now - self.orch.episode_start)
        ok, why = self._guard("submit_task", lambda: self.orch.submit_task(now=now, **args))
        res.accepted, res.message = ok, ("queued" if ok else why)
        res.task_id = req.task.task_id if ok else ""
        return res

    # ---- subscriptions -------------------------------------------------------------------
    def _on_status(self, msg: UavStatus) -> None:
        ok, _ = self._guard("status", self.orch.report_status, conv.status_envelope(msg), self.now())
        if ok and msg.uav_id not in self._live_watch and msg.uav_id in self._status_publisher_nodes():
            self._live_watch.add(msg.uav_id)

    def _status_publisher_nodes(self) -> set:
        return {e.node_name for e in self.get_publishers_info_by_topic(names.UAV_STATUS)}

    def _on_outcome(self, msg: TaskOutcome) -> None:
        ok, s = self._guard("outcome", self.orch.report_outcome, conv.outcome_envelope(msg),
                            self.now())
        if ok:
            self.get_logger().info(f"outcome {s.uav_id}/{s.task_id}: success {s.success}, "
                                   f"rep {s.rep:.3f}")

    def _on_deadline_missed(self, event) -> None:
        if self.lockstep:   # lockstep: only the facade's deadline in ticks drops a UAV
            return
        self.get_logger().debug(f"status deadline missed ({event.total_count_change} new)")
        self.check_deadlines()

    def _on_liveliness_changed(self, event) -> None:
        if self.lockstep:
            return
        if event.alive_count_change >= 0 and event.not_alive_count_change <= 0:
            return   # a publisher came (back): nothing to drop
        # MessageInfo carries no publisher gid in these wheels: a UAV is attributed by the name
        # of the node publishing its status (the agent node is named after its uav_id)
        alive = self._status_publisher_nodes()
        for uav_id in sorted(self._live_watch - alive):
            self._live_watch.discard(uav_id)
            ok, dropped = self._guard("liveliness", self.orch.on_liveliness_lost, uav_id, self.now())
            if ok and dropped:
                self.get_logger().warning(f"{uav_id} dropped: QoS liveliness lost")
        self.check_deadlines()

    def _on_incompatible_qos(self, event) -> None:
        self.get_logger().error(f"a {names.UAV_STATUS} publisher has incompatible QoS (policy "
                                f"{event.last_policy_kind}); publish with uav_crowd_common.qos.status")

    # ---- timers and episode ----------------------------------------------------------------
    def check_deadlines(self) -> list:
        ok, dropped = self._guard("check_deadlines", self.orch.check_deadlines, self.now())
        for uav_id in dropped if ok else []:
            self.get_logger().warning(f"{uav_id} dropped: no status for "
                                      f"{self.params['heartbeat_deadline_s']} s")
        return dropped if ok else []

    def dispatch_round(self) -> list:
        """One dispatch round; publishes the assignments (possibly none) and the task pool."""
        with self._lock:
            ok, out = self._guard("dispatch_round", self.orch.dispatch_round, self.now())
            out = out if ok else []
            stamp, tick = self.get_clock().now().to_msg(), self.tick()
            self.pub_assign.publish(self.secure.seal(names.ORCH_ASSIGNMENTS, conv.assignments_to_msg(
                out, self.orch.pool, self.episode, tick, stamp)))
            self.pub_tasks.publish(self.secure.seal(names.ORCH_TASKS, conv.tasks_to_msg(
                self.orch.pool.view(), self.episode, tick, stamp)))
        for a in out:
            self.get_logger().info(f"assigned {a.task_id} -> {a.uav_id}"
                                   + (" (re-dispatch)" if a.reassignment else ""))
        return out

    def end_episode(self, uav_steps: Optional[int] = None):
        """Close the episode: publish payments and metrics, start the next; returns the report."""
        with self._lock:
            ok, report = self._guard("end_episode", self.orch.end_episode, self.now(), uav_steps)
            if not ok:
                return None
            stamp = self.get_clock().now().to_msg()
            self.pub_pay.publish(self.secure.seal(names.ORCH_PAYMENTS, conv.payments_to_msg(
                report, self.episode, stamp)))
            self.pub_metrics.publish(self.secure.seal(names.ORCH_METRICS, conv.metrics_to_msg(
                report, self.episode, self.params["seed"], self.params["mode"], stamp)))
            self.get_logger().info(f"episode {self.episode} ended: success "
                                   f"{report.metrics.success:.2f}, payment {report.metrics.payment:.3f}, "
                                   f"{report.metrics.rejections} rejected inputs")
            self.last_report = report
            self.episode += 1
            self.orch.new_episode(self.now())
        return report


def main(args=None) -> None:
    sys.exit(run_nodes([OrchestratorNode], args=args))
