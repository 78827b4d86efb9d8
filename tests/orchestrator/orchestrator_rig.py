"""The orchestrator node's test rig (not a test module): the node and a probe node on one
executor, the probe playing world and agents over ROS."""
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from uav_crowd_msgs.msg import (AssignmentArray, Cell, EpisodeMetrics, GridMap, PaymentArray,
                                Task, TaskOutcome, UavObservation, UavProfile, UavStatus,
                                WorldTick)
from uav_crowd_msgs.srv import RegisterUav, SubmitTask

from edge_orchestrator.conversions import sign_outcome, sign_status
from edge_orchestrator.core.messages import Participant
from edge_orchestrator.node import OrchestratorNode
from uav_crowd_common import names, qos


class Rig:
    """The orchestrator node and a probe playing world and agents over ROS."""

    def __init__(self, ctx, spin_until, **params):
        params = {"tick_timeout_s": 0.3, "seed": 7, **params}
        self.node = OrchestratorNode(context=ctx, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        self.probe = rclpy.create_node("probe", context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        for n in (self.node, self.probe):
            self.ex.add_node(n)
        self.spin_until = spin_until
        p = self.probe
        self.map_pub = p.create_publisher(GridMap, names.WORLD_MAP, qos.MAP)
        self.tick_pub = p.create_publisher(WorldTick, names.WORLD_TICK, qos.LOCKSTEP)
        self.status_pub = p.create_publisher(UavStatus, names.UAV_STATUS, qos.status(1.0))
        self.outcome_pub = p.create_publisher(TaskOutcome, names.UAV_OUTCOME, qos.LOCKSTEP)
        self.got = {AssignmentArray: [], EpisodeMetrics: [], PaymentArray: []}
        for t, topic, prof in ((AssignmentArray, names.ORCH_ASSIGNMENTS, qos.LOCKSTEP),
                               (EpisodeMetrics, names.ORCH_METRICS, qos.EPISODE_RESULTS),
                               (PaymentArray, names.ORCH_PAYMENTS, qos.EPISODE_RESULTS)):
            p.create_subscription(t, topic, self.got[t].append, prof)
        self.reg = p.create_client(RegisterUav, names.SRV_REGISTER_UAV, qos_profile=qos.SERVICE)
        self.sub = p.create_client(SubmitTask, names.SRV_SUBMIT_TASK, qos_profile=qos.SERVICE)
        self.parts: dict = {}
        self.episode = 0
        assert spin_until(self.ex, lambda: self.tick_pub.get_subscription_count() > 0
                          and self.status_pub.get_subscription_count() > 0
                          and self.reg.service_is_ready() and self.sub.service_is_ready(), 10.0)

    def call(self, client, req):
        fut = client.call_async(req)
        assert self.spin_until(self.ex, fut.done, 10.0)
        return fut.result()

    def start(self, k, grid_msg, profiles, tasks):
        """Map, registrations (uav_id -> (owner, payload, energy, rep)), submissions."""
        self.episode = k
        self.map_pub.publish(grid_msg)
        for uid, (owner, cap, energy, rep) in profiles.items():
            res = self.register(uid, owner_kind=owner, payload_capacity_kg=cap,
                                energy_capacity=energy, rep_prior=rep)
            assert res.accepted, res.message
        for task in tasks:
            assert self.submit(task).accepted

    def register(self, uid, token=None, **profile):
        """RegisterUav for the current episode with a fresh credential (or `token`)."""
        cred = self.node.issue_credential(uid)
        profile = {"payload_capacity_kg": 1.0, "energy_capacity": 100.0, "rep_prior": 0.8, **profile}
        res = self.call(self.reg, RegisterUav.Request(
            episode=self.episode, credential=cred.token if token is None else token,
            profile=UavProfile(uav_id=uid, **profile)))
        if res.accepted:
            self.parts[uid] = Participant(cred)
        return res

    def submit(self, task):
        return self.call(self.sub, SubmitTask.Request(episode=self.episode, task=task))

    def status(self, uid, t, cell, energy=1.0, task_id="", state=UavStatus.STATE_IDLE, payload=0.0):
        msg = UavStatus(uav_id=uid, episode=self.episode, tick=t, cell=Cell(x=cell[0], y=cell[1]),
                        energy=float(energy), payload_kg=float(payload), state=state,
                        task_id=task_id or "")
        return sign_status(msg, self.parts[uid])

    def outcome(self, uid, t, task_id, success=True, collision=False):
        msg = TaskOutcome(uav_id=uid, episode=self.episode, tick=t, task_id=task_id,
                          success=success, collision=collision)
        return sign_outcome(msg, self.parts[uid])

    def publish(self, msgs):
        for m in msgs:
            (self.status_pub if isinstance(m, UavStatus) else self.outcome_pub).publish(m)

    def answer(self, t, timeout=5.0) -> AssignmentArray:
        ok = self.spin_until(self.ex, lambda: any(
            a.tick == t and a.episode == self.episode for a in self.got[AssignmentArray]), timeout)
        assert ok, f"no AssignmentArray for tick {t}"
        return [a for a in self.got[AssignmentArray] if a.tick == t and a.episode == self.episode][-1]

    def close(self):
        for n in (self.node, self.probe):
            self.ex.remove_node(n)
            n.destroy_node()
        self.ex.shutdown()


def grid_map(k=0, size=8, t_max=20):
    return GridMap(episode=k, version=k + 1, size=size, t_max=t_max, action_set=8)


def task(j, goal, deadline=100):
    return Task(task_id=f"task{j}", goal=Cell(x=goal[0], y=goal[1]), urgency=0.8,
                payload_required_kg=0.0, deadline_tick=deadline, value=1.0)


def world_tick(k, t, uavs, steps=0, collisions=0, t_max=20):
    """uavs: [(cell, in_contact, flags dict)] in index order."""
    return WorldTick(episode=k, tick=t, t_max=t_max, uav_steps=steps, collision_events=collisions,
                     uavs=[UavObservation(uav_id=f"uav_{i}", cell=Cell(x=c[0], y=c[1]), energy=1.0,
                                          in_contact=on, alive=True, **f)
                           for i, (c, on, f) in enumerate(uavs)])
