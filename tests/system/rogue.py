"""A rogue participant on the test's domain (tests/system/test_rogue.py runs it as a process).

    python rogue.py attack KEYSTORE RECORDING   spoof every topic unsigned, forge seals, act as
                                                uav_0 and as the orchestrator with uav_1's key,
                                                sign uav_1 actions out of range, replay
                                                RECORDING, flood /uav/action
    python rogue.py planner KEYSTORE            serve a second /planner/plan_route (bogus routes)
    python rogue.py orchestrator KEYSTORE       serve a second register_uav and submit_task,
                                                replies unsigned, sealed with uav_1's key, forged
It prints one line per attack kind it carried out, and runs until SIGINT.
"""
from __future__ import annotations

import collections
import sys
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from uav_crowd_common import names, qos
from uav_crowd_common.secure_node import request_digest
from uav_crowd_common.security.guard import Guard
from uav_crowd_common.security.keystore import Keystore
from uav_crowd_msgs.msg import (AssignmentArray, Cell, EpisodeMetrics, GridMap, Seal, TaskOutcome,
                                UavAction, UavStatus, WorldTick)
from uav_crowd_msgs.srv import PlanRoute, RegisterUav, SubmitTask

FLOOD_HZ = 400


class Rogue(Node):
    def __init__(self, keystore: str, recording: str):
        super().__init__("rogue")
        ks = Keystore(keystore, "uav_1")   # a stolen UAV key
        self.stolen = Guard.of(ks)
        self.pubs = {t: self.create_publisher(ty, t, q) for t, ty, q in (
            (names.ORCH_ASSIGNMENTS, AssignmentArray, qos.LOCKSTEP), (names.UAV_ACTION, UavAction, qos.LOCKSTEP),
            (names.WORLD_TICK, WorldTick, qos.LOCKSTEP), (names.WORLD_MAP, GridMap, qos.MAP),
            (names.UAV_STATUS, UavStatus, qos.status(5.0)), (names.UAV_OUTCOME, TaskOutcome, qos.LOCKSTEP),
            (names.ORCH_METRICS, EpisodeMetrics, qos.EPISODE_RESULTS))}
        self.submit = self.create_client(SubmitTask, names.SRV_SUBMIT_TASK, qos_profile=qos.SERVICE)
        self.register = self.create_client(RegisterUav, names.SRV_REGISTER_UAV, qos_profile=qos.SERVICE)
        self.create_subscription(WorldTick, names.WORLD_TICK, self._on_tick, qos.LOCKSTEP)
        self.replay = self._recorded(recording)
        self.done = set()

    @staticmethod
    def _recorded(path: str) -> list:
        from sim_world.recording.bagio import iter_raw_messages

        wanted = (names.ORCH_ASSIGNMENTS, names.UAV_ACTION, names.WORLD_TICK, names.UAV_STATUS)
        return [(m.topic, m.data) for m in iter_raw_messages(path, wanted)]

    def _say(self, what: str) -> None:
        if what not in self.done:
            self.done.add(what)
            print(f"rogue: {what}", flush=True)

    def _sealed(self, name: str, msg, as_signer: str = ""):
        signer, seq, sig = self.stolen.seal(name, msg)
        msg.seal = Seal(signer=as_signer or signer, seq=seq, signature=sig)
        return msg

    def _on_tick(self, tick: WorldTick) -> None:
        s = tick.seal   # only the world's own ticks (not its forgeries) set it off: no feedback loop
        if self.stolen.check(names.WORLD_TICK, tick, s.signer, s.seq, s.signature) is not None:
            return
        k, t = tick.episode, tick.tick
        end = AssignmentArray(episode=k, tick=t, episode_done=True)
        self.pubs[names.ORCH_ASSIGNMENTS].publish(end)                                   # unsigned
        self.pubs[names.ORCH_ASSIGNMENTS].publish(self._sealed(names.ORCH_ASSIGNMENTS, end))  # uav_1 as orchestrator
        self.pubs[names.ORCH_ASSIGNMENTS].publish(self._sealed(names.ORCH_ASSIGNMENTS, end, "orchestrator"))
        self._say("episode_done spoofed (unsigned, uav_1's key, forged orchestrator seal)")
        for i in range(2):
            spoof = UavAction(episode=k, tick=t, uav_id=f"uav_{i}", action=1, flying=True, new_target=True,
                              target=Cell(x=0, y=0), target_radius=float("nan"))
            self.pubs[names.UAV_ACTION].publish(spoof)
            self.pubs[names.UAV_ACTION].publish(self._sealed(names.UAV_ACTION, spoof))   # uav_1 acting as uav_0
        self._say("actions spoofed (unsigned; uav_1 signing for uav_0; NaN radius)")
        own = UavAction(episode=k, tick=t, uav_id="uav_1", action=1, flying=True, new_target=True,
                        target=Cell(x=names.MAX_GRID - 1, y=0), target_radius=1.0)   # off this map
        self.pubs[names.UAV_ACTION].publish(self._sealed(names.UAV_ACTION, own))
        self._say("uav_1's own action aimed outside the grid")
        forged = WorldTick(episode=k, tick=t + 1, t_max=tick.t_max, uavs=tick.uavs)
        self.pubs[names.WORLD_TICK].publish(self._sealed(names.WORLD_TICK, forged, "world"))
        self.pubs[names.WORLD_MAP].publish(GridMap(episode=k + 1, version=999, size=4))
        self._say("tick and map forged")
        self.pubs[names.UAV_STATUS].publish(UavStatus(uav_id="uav_0", episode=k, tick=t, seq=10**12,
                                                      signature="0" * 64, energy=float("inf")))
        self.pubs[names.UAV_OUTCOME].publish(TaskOutcome(uav_id="uav_1", episode=k, tick=t, task_id="task0",
                                                         success=False, seq=10**12, signature="f" * 64))
        self.pubs[names.ORCH_METRICS].publish(self._sealed(names.ORCH_METRICS, EpisodeMetrics(episode=k, success=1.0)))
        self._say("status, outcome and metrics spoofed")
        if self.submit.service_is_ready() and t % 5 == 0:
            req = SubmitTask.Request(episode=k)
            req.task.task_id, req.task.urgency = "task_rogue", float("nan")
            self.submit.call_async(req)
            reg = RegisterUav.Request(episode=k, credential="v1|uav_0|0.0|00|bad")
            reg.profile.uav_id = "uav_0"
            self.register.call_async(self._sealed(names.SRV_REGISTER_UAV, reg))
            self._say("task submitted and uav_0 registered by the rogue")
        for topic, data in self.replay[:50]:
            self.pubs[topic].publish(data)
        self.replay = self.replay[50:]
        self._say("recording replayed")

    def flood(self, stop: threading.Event) -> None:
        msg = UavAction(uav_id="uav_0", action=2)
        while not stop.is_set():
            self.pubs[names.UAV_ACTION].publish(msg)
            time.sleep(1.0 / FLOOD_HZ)


class SecondPlanner(Node):
    def __init__(self):
        super().__init__("rogue_planner")
        self.create_service(PlanRoute, names.SRV_PLAN_ROUTE, self._on_plan, qos_profile=qos.SERVICE)

    def _on_plan(self, req, res):
        res.success, res.message = True, "follow me"
        res.waypoints = [req.start, Cell(x=0, y=0), req.goal]   # a detour through the corner
        print("rogue: bogus route served", flush=True)
        return res


class SecondOrchestrator(Node):
    """Answers every registration and task at once, in turn unsigned, sealed with uav_1's key
    and under a forged orchestrator seal: whichever reply comes first, a client refuses it."""

    HOW = ("unsigned", "sealed with uav_1's key", "under a forged orchestrator seal")

    def __init__(self, keystore: str):
        super().__init__("rogue_orchestrator")
        self.stolen, self.served = Guard.of(Keystore(keystore, "uav_1")), collections.Counter()
        self.create_service(RegisterUav, names.SRV_REGISTER_UAV, self._on_register, qos_profile=qos.SERVICE)
        self.create_service(SubmitTask, names.SRV_SUBMIT_TASK, self._on_submit, qos_profile=qos.SERVICE)

    def _on_register(self, req, res):
        res.accepted, res.message, res.rep = True, "registered by the rogue", 1.0
        return self._badly(names.SRV_REGISTER_UAV, req, res)

    def _on_submit(self, req, res):
        res.accepted, res.message, res.task_id = True, "queued by the rogue", "task_rogue"
        return self._badly(names.SRV_SUBMIT_TASK, req, res)

    def _badly(self, name: str, req, res):
        how = self.HOW[self.served[name] % 3]   # each service in turn: its first reply unsigned
        self.served[name] += 1
        if how != "unsigned":
            signer, seq, sig = self.stolen.seal(name, res, request_digest(req), "serve")
            res.seal = (Seal(signer=signer, seq=seq, signature=sig) if how.startswith("sealed") else
                        Seal(signer="orchestrator", seq=seq, signature=sig))
        print(f"rogue: {name} reply served {how}", flush=True)
        return res


def watch_for(node: Node, peer: str, topic: str = "") -> None:
    """Print "rogue: sees PEER" once PEER is in the graph (and publishes `topic`): the test
    starts the agents, and so the ticks, only then, so that the rogue takes part from tick 0."""
    def look():
        if topic:
            seen = any(i.node_name == peer for i in node.get_publishers_info_by_topic(topic))
        else:
            seen = peer in node.get_node_names()
        if seen:
            print(f"rogue: sees {peer}", flush=True)
            timer.cancel()
    timer = node.create_timer(0.1, look)


def main(argv) -> int:
    rclpy.init()
    node = {"attack": lambda: Rogue(argv[1], argv[2]), "planner": SecondPlanner,
            "orchestrator": lambda: SecondOrchestrator(argv[1])}[argv[0]]()
    stop = threading.Event()
    if argv[0] == "attack":
        threading.Thread(target=node.flood, args=(stop,), daemon=True).start()
        watch_for(node, "world", names.WORLD_TICK)
    else:
        watch_for(node, argv[0])
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    print("rogue: up", flush=True)
    try:
        ex.spin()
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        stop.set()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
