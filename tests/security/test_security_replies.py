"""Signed service replies (issue 14, item 3): the orchestrator seals its RegisterUav and
SubmitTask replies, bound to their request, and answers a request sent again alike, with no
second effect; a request refused by its field limits is told the limit; and a client (the
agent's registration, the world's task submission) never follows a reply its server did not
seal, whichever comes first: it counts it, asks again and waits for the server's."""
from __future__ import annotations

import collections
import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from sim_world.conversions import grid_map_to_msg, task_msg
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import default_scenario
from uav_agent import conversions as conv
from uav_crowd_common import names, qos, secure_service
from uav_crowd_common.secure_node import request_digest
from uav_crowd_msgs.msg import GridMap, Seal
from uav_crowd_msgs.srv import RegisterUav, SubmitTask

from security_helpers import completed, sealed, secured_nodes

SPEC = sample_episode(default_scenario(), 0, 0)


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """world, orchestrator (episode 0 open) and uav_0 under one keystore, the test's guards of
    it, and a probe node of no enclave on one executor."""
    from edge_orchestrator.node import OrchestratorNode
    from sim_world.node import WorldNode
    from uav_agent.node import AgentNode
    nodes, g, context = secured_nodes(tmp_path_factory, {
        "world": lambda c: WorldNode(context=c), "orchestrator": lambda c: OrchestratorNode(context=c),
        "uav_0": lambda c: AgentNode(context=c)})
    nodes["probe"] = rclpy.create_node("reply_probe", context=context)
    nodes["orchestrator"]._on_map(sealed(g["world"], names.WORLD_MAP, _map()))
    assert nodes["orchestrator"].ep is not None
    executor = SingleThreadedExecutor(context=context)
    for who in ("uav_0", "probe"):   # the agent's registration, against the probe's server
        executor.add_node(nodes[who])
    yield nodes, g, executor
    executor.shutdown()
    for node in nodes.values():
        node.destroy_node()
    context.try_shutdown()


def _map():
    return grid_map_to_msg(SPEC.grid, episode=0, t_max=SPEC.config.t_max, action_set=SPEC.config.action_set)


def _answer(node, name: str, req, res):
    """The reply the node's service gives req (its callback as rclpy calls it; a coroutine
    that must not wait: episode 0 is open)."""
    callback = next(s for s in node.services if s.srv_name == name).callback
    return completed(callback(req, res))


def _register_request(g, agent):
    return sealed(g["uav_0"], names.SRV_REGISTER_UAV, conv.register_request(
        0, "uav_0", SPEC.uavs[0], agent.participant.credential.token))


def _refusals(node) -> collections.Counter:
    return collections.Counter({r: n for r, n in node.secure.guard.counts.items() if n})


def test_a_registration_reply_is_sealed_for_its_request_and_asking_again_has_no_second_effect(rig):
    nodes, g, _ = rig
    orch, agent = nodes["orchestrator"], nodes["uav_0"]
    req = _register_request(g, agent)
    res = _answer(orch, names.SRV_REGISTER_UAV, req, RegisterUav.Response())
    assert res.accepted and res.seal.signer == "orchestrator", res.message
    other = _register_request(g, agent)
    other.episode = 1
    before = _refusals(agent)
    assert not agent.secure.admit_reply(names.SRV_REGISTER_UAV, res, other)   # bound to its request
    assert agent.secure.admit_reply(names.SRV_REGISTER_UAV, res, req)
    assert _refusals(agent) - before == {"bad_signature": 1}
    registered, rejected = set(orch.orch.registry.uavs), sum(orch.rejections.values())
    again = _answer(orch, names.SRV_REGISTER_UAV, _register_request(g, agent), RegisterUav.Response())
    assert (again.accepted, again.rep, again.message) == (True, res.rep, res.message)   # not "already registered"
    assert again.seal.seq > res.seal.seq
    assert set(orch.orch.registry.uavs) == registered and sum(orch.rejections.values()) == rejected
    replay = _answer(orch, names.SRV_REGISTER_UAV, req, RegisterUav.Response())   # the same request again
    assert not replay.accepted and replay.seal.signer == "orchestrator"
    assert replay.message.startswith("refused (replayed): /orchestrator/register_uav: seq "), replay.message


def test_a_task_reply_is_sealed_and_a_task_outside_its_limits_is_told_the_limit(rig):
    nodes, g, _ = rig
    orch, world = nodes["orchestrator"], nodes["world"]
    req = sealed(g["world"], names.SRV_SUBMIT_TASK, SubmitTask.Request(episode=0, task=task_msg(SPEC.tasks[0])))
    res = _answer(orch, names.SRV_SUBMIT_TASK, req, SubmitTask.Response())
    assert res.accepted and res.task_id == req.task.task_id and res.seal.signer == "orchestrator"
    assert world.secure.admit_reply(names.SRV_SUBMIT_TASK, res, req)
    again = _answer(orch, names.SRV_SUBMIT_TASK, sealed(g["world"], names.SRV_SUBMIT_TASK, SubmitTask.Request(
        episode=0, task=task_msg(SPEC.tasks[0]))), SubmitTask.Response())
    assert again.accepted and again.message == res.message   # not "duplicate task id"
    far = SubmitTask.Request(episode=0, task=task_msg(SPEC.tasks[1]))
    far.task.goal.x = SPEC.grid.size + 3   # off this episode's map
    refused = _answer(orch, names.SRV_SUBMIT_TASK, sealed(g["world"], names.SRV_SUBMIT_TASK, far),
                      SubmitTask.Response())
    assert not refused.accepted and refused.seal.signer == "orchestrator"
    assert refused.message.startswith("refused (out_of_range): SubmitTask_Request.task.goal.x"), refused.message
    assert far.task.task_id not in orch.orch.pool.tasks


BAD = {"unsigned": "unsigned", "uav_1's key": "not_permitted", "forged": "bad_signature"}


def _bad_reply(name: str, res, req, how: str, g):
    """res as a second server answers: unsigned, sealed with a UAV's key, or under a forged seal."""
    if how == "uav_1's key":
        sealed(g["uav_1"], name, res, request_digest(req))
    elif how == "forged":
        res.seal = Seal(signer="orchestrator", seq=2**62, signature="ab" * 64)
    return res


def _slow_server(context, g, delay_s: float):
    """The orchestrator's registration server, answering late from its own thread (rep 0.5)."""
    node = rclpy.create_node("slow_orchestrator", context=context)

    def on_register(req, res):
        time.sleep(delay_s)
        res.accepted, res.rep, res.message = True, 0.5, "registered"
        return sealed(g["orchestrator"], names.SRV_REGISTER_UAV, res, request_digest(req))
    node.create_service(RegisterUav, names.SRV_REGISTER_UAV, on_register, qos_profile=qos.SERVICE)
    executor, stop = SingleThreadedExecutor(context=context), threading.Event()
    executor.add_node(node)
    thread = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.02) for _ in iter(stop.is_set, True)])
    thread.start()

    def close():
        stop.set()
        thread.join()
        executor.shutdown()
        node.destroy_node()
    return close


@pytest.mark.parametrize("how,orchestrator_too", [(how, True) for how in BAD] + [("unsigned", False)])
def test_an_agent_is_registered_only_by_the_reply_the_orchestrator_sealed(rig, spin_until, monkeypatch, how,
                                                                          orchestrator_too):
    """A second server answers first (`how`): its replies are counted and never followed (the
    agent asks again, RESENDS times); the orchestrator's, later, registers the agent; without it,
    the registration fails in time."""
    from uav_agent.core.agent_core import AgentEpisode

    nodes, g, executor = rig
    agent, probe, orch = nodes["uav_0"], nodes["probe"], nodes["orchestrator"]
    for service in [s for s in orch.services if s.srv_name == names.SRV_REGISTER_UAV]:
        orch.destroy_service(service)   # the test's servers only

    def on_register(req, res):
        res.accepted, res.rep, res.message = True, 1.0, "registered by the rogue"
        return _bad_reply(names.SRV_REGISTER_UAV, res, req, how, g)
    whys = []
    registered_with = AgentEpisode.registered_with
    monkeypatch.setattr(AgentEpisode, "registered_with", lambda ep, rep, why="": (
        whys.append(why), registered_with(ep, rep, why))[1])
    monkeypatch.setattr(agent, "first_tick_timeout_s", 10.0 if orchestrator_too else 2.0)
    service = probe.create_service(RegisterUav, names.SRV_REGISTER_UAV, on_register, qos_profile=qos.SERVICE)
    close = _slow_server(probe.context, g, 0.5) if orchestrator_too else (lambda: None)
    pub = probe.create_publisher(GridMap, names.WORLD_MAP, qos.MAP)
    try:
        before, stats = _refusals(agent), collections.Counter(agent.stats)
        map_msg = _map()
        map_msg.episode = agent.ep.k + 1 if agent.ep is not None else 0
        pub.publish(sealed(g["world"], names.WORLD_MAP, map_msg))
        assert spin_until(executor, lambda: agent.ep is not None and agent.ep.k == map_msg.episode
                          and agent.ep.registered, timeout_s=20.0)
    finally:
        close()
        probe.destroy_service(service)
        probe.destroy_publisher(pub)
    refused = _refusals(agent) - before
    assert set(refused) == {BAD[how]} and 1 <= refused[BAD[how]] <= 1 + secure_service.RESENDS, refused
    if not orchestrator_too:   # the request and each re-send: one refused reply each
        assert refused[BAD[how]] == 1 + secure_service.RESENDS
    added = collections.Counter(agent.stats) - stats
    if orchestrator_too:
        assert added["registrations"] == 1 and not added["registration_failures"] and agent.ep.rep == 0.5
    else:
        assert added["registration_failures"] == 1 and not added["registrations"]
        assert whys == ["no answer within 2.0 s"], whys


def test_the_world_takes_a_task_reply_only_from_the_orchestrator_whichever_comes_first(rig):
    """The world's client as rclpy's executor drives it: each reply to the request's sequence
    goes to get_pending_request(seq).set_result; only the orchestrator's completes the call, and
    each refused one sends the request again (sealed anew), RESENDS times at most."""
    nodes, g, _ = rig
    world = nodes["world"]
    req = world.secure.seal(names.SRV_SUBMIT_TASK, SubmitTask.Request(episode=0, task=task_msg(SPEC.tasks[2])))
    future = world.submit.call_async(req)
    seq = next(s for s, f in world.submit._pending_requests.items() if f is future)
    first = req.seal.seq
    for sent, (how, reason) in enumerate(list(BAD.items()) * 2, start=1):
        before = _refusals(world)
        res = SubmitTask.Response(accepted=True, message="queued by the rogue", task_id="task_rogue")
        world.submit.get_pending_request(seq).set_result(_bad_reply(names.SRV_SUBMIT_TASK, res, req, how, g))
        assert not future.done() and _refusals(world) - before == {reason: 1}
        assert len(world.submit._pending_requests) == 1 + min(sent, secure_service.RESENDS)
    assert req.seal.seq > first   # sent again under a new seal, its fields the same
    res = SubmitTask.Response(accepted=True, message="queued", task_id=req.task.task_id)
    world.submit.get_pending_request(seq).set_result(sealed(g["orchestrator"], names.SRV_SUBMIT_TASK, res,
                                                            request_digest(req)))
    assert future.done() and future.result().message == "queued"
    assert not world.submit._pending_requests   # the re-sends are no longer waited for
    with pytest.raises(KeyError):   # answered: a later reply finds no request
        world.submit.get_pending_request(seq)


def test_a_secured_client_keeps_nothing_of_a_finished_call():
    """A long run's every call was kept (issue 29): each _Call held its own future, the key of
    the WeakKeyDictionary it was the value of."""
    import gc
    import weakref

    from rclpy.task import Future

    class Secure:
        enabled = True

        def seal(self, name, req):
            return req

        def admit_reply(self, name, res, req):
            return True

    class Client:   # rclpy's Client as sealed_replies uses it
        def __init__(self):
            self.pending, self.n = {}, 0

        def call_async(self, req):
            self.n += 1
            f = self.pending[self.n] = Future()
            f.add_done_callback(lambda _f, n=self.n: self.pending.pop(n, None))
            return f

        def get_pending_request(self, seq):
            return self.pending[seq]

        def remove_pending_request(self, f):
            pass

    raw = Client()
    client = secure_service.sealed_replies(Secure(), raw, names.SRV_SUBMIT_TASK)
    done = []
    for k in range(200):
        future = client.call_async(object())
        client.get_pending_request(raw.n).set_result(k)
        done.append(future.result())
        del future
    gc.collect()
    calls = next(c.cell_contents for c in client.call_async.__closure__
                 if isinstance(c.cell_contents, weakref.WeakKeyDictionary))
    assert done == list(range(200)) and len(calls) == 0 and raw.pending == {}


def test_a_server_gives_an_answer_again_only_for_a_while_and_keeps_a_bounded_number():
    """The answers kept for requests sent again are dropped after HELD_S and past HELD_ANSWERS:
    a long run's every SubmitTask answer was kept, and the orchestrator grew with the run (issue 29)."""
    from uav_crowd_common import secure_service
    from uav_crowd_msgs.srv import SubmitTask

    class Secure:
        enabled = True

        def request_refused(self, name, req):
            return ""

        def seal_reply(self, name, res, req):
            return res

    now = [0.0]

    def call(answers, task_id):
        req = SubmitTask.Request(episode=0)
        req.task.task_id, req.seal.signer = task_id, "world"
        again = answers.again(req, SubmitTask.Response())
        return again if again is not None else answers.sealed(
            req, SubmitTask.Response(accepted=True, task_id=task_id, message=f"new at {now[0]}"))

    answers = secure_service._Answers(Secure(), "submit_task")
    answers.clock = lambda: now[0]
    assert call(answers, "task1").message == "new at 0.0"
    now[0] = secure_service.HELD_S - 1
    assert call(answers, "task1").message == "new at 0.0"      # sent again: the same answer
    now[0] = secure_service.HELD_S + 1
    assert call(answers, "task1").message == f"new at {now[0]}"   # long after: answered anew
    for k in range(secure_service.HELD_ANSWERS + 10):
        call(answers, f"many{k}")
    assert len(answers._held) == secure_service.HELD_ANSWERS
    now[0] += 2 * secure_service.HELD_S
    call(answers, "last")
    assert len(answers._held) == 1
