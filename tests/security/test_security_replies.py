"""Signed service replies (issue 14, item 3): the orchestrator seals its RegisterUav and
SubmitTask replies, bound to their request; a retried request gets the first answer again with
no second effect; a request refused by its field limits is told the limit; and a client never
follows a reply its server did not seal: it counts it, sends the request again and, when no
sealed reply comes, fails saying why (the agent's registration, the world's task submission)."""
from __future__ import annotations

import collections
import os

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.task import Future

from sim_world.conversions import grid_map_to_msg, task_msg
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import default_scenario
from uav_agent import conversions as conv
from uav_crowd_common import names, qos, secure_service
from uav_crowd_common.secure_node import request_digest
from uav_crowd_common.secure_service import Retries
from uav_crowd_common.security.keystore import KEYSTORE_ENV
from uav_crowd_msgs.msg import GridMap, Seal
from uav_crowd_msgs.srv import RegisterUav, SubmitTask

from security_helpers import guards, sealed

SPEC = sample_episode(default_scenario(), 0, 0)


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """world, orchestrator (episode 0 open) and uav_0 under one keystore, the test's guards of
    it, and a probe node of no enclave on one executor."""
    from edge_orchestrator.node import OrchestratorNode
    from sim_world.node import WorldNode
    from uav_agent.node import AgentNode
    from conftest import TEST_DOMAIN_ID

    path = str(tmp_path_factory.mktemp("ks") / "keystore")
    g = guards(path)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=TEST_DOMAIN_ID)
    old, os.environ[KEYSTORE_ENV] = os.environ.get(KEYSTORE_ENV), path
    try:
        nodes = {"world": WorldNode(context=context), "orchestrator": OrchestratorNode(context=context),
                 "uav_0": AgentNode(context=context)}
    finally:
        os.environ.pop(KEYSTORE_ENV) if old is None else os.environ.__setitem__(KEYSTORE_ENV, old)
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
    out = callback(req, res)
    if hasattr(out, "send"):
        with pytest.raises(StopIteration) as done:
            out.send(None)
        out = done.value.value
    return out


def _register_request(g, agent):
    return sealed(g["uav_0"], names.SRV_REGISTER_UAV, conv.register_request(
        0, "uav_0", SPEC.uavs[0], agent.participant.credential.token))


def _refusals(node) -> collections.Counter:
    return collections.Counter({r: n for r, n in node.secure.guard.counts.items() if n})


def test_a_registration_reply_is_sealed_for_its_request_and_a_retry_has_no_second_effect(rig):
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
    assert (again.accepted, again.rep, again.message) == (True, res.rep, res.message)
    assert again.seal.seq > res.seal.seq
    assert set(orch.orch.registry.uavs) == registered and sum(orch.rejections.values()) == rejected
    replay = _answer(orch, names.SRV_REGISTER_UAV, req, RegisterUav.Response())   # the first, again
    assert not replay.accepted and replay.message.startswith("refused (replayed): ")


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


def _bad_reply(res, req, how: str, g):
    """res as a second server answers: unsigned, sealed with a UAV's key, or a forged seal."""
    if how == "uav_1's key":
        sealed(g["uav_1"], names.SRV_REGISTER_UAV, res, request_digest(req))
    elif how == "forged":
        res.seal = Seal(signer="orchestrator", seq=2**62, signature="ab" * 64)
    return res


@pytest.mark.parametrize("bad,honest_after", [(("unsigned",), True), (("uav_1's key", "forged"), True),
                                              (("unsigned",) * 4, False)])
def test_an_agent_is_registered_only_by_a_reply_the_orchestrator_sealed(rig, spin_until, monkeypatch, bad,
                                                                        honest_after):
    """The probe answers as a second server would: first `bad` (each reply counted, never
    followed: the agent asks again), then, unless the agent has given up, as the orchestrator."""
    from uav_agent.core.agent_core import AgentEpisode

    nodes, g, executor = rig
    agent, probe, orch = nodes["uav_0"], nodes["probe"], nodes["orchestrator"]
    for service in [s for s in orch.services if s.srv_name == names.SRV_REGISTER_UAV]:
        orch.destroy_service(service)   # the probe is the only server
    answers = list(bad)

    def on_register(req, res):
        res.accepted, res.rep, res.message = True, 0.5, "registered"
        if answers:
            return _bad_reply(res, req, answers.pop(0), g)
        return sealed(g["orchestrator"], names.SRV_REGISTER_UAV, res, request_digest(req)) if honest_after else res
    whys = []
    registered_with = AgentEpisode.registered_with
    monkeypatch.setattr(AgentEpisode, "registered_with", lambda ep, rep, why="": (
        whys.append(why), registered_with(ep, rep, why))[1])
    monkeypatch.setattr(secure_service, "RETRIES", 2)   # gives up after 3 tries
    monkeypatch.setattr(agent, "first_tick_timeout_s", 30.0)
    service = probe.create_service(RegisterUav, names.SRV_REGISTER_UAV, on_register, qos_profile=qos.SERVICE)
    pub = probe.create_publisher(GridMap, names.WORLD_MAP, qos.MAP)
    try:
        before, stats = _refusals(agent), collections.Counter(agent.stats)
        map_msg = _map()
        map_msg.episode = agent.ep.k + 1 if agent.ep is not None else 0
        pub.publish(sealed(g["world"], names.WORLD_MAP, map_msg))
        assert spin_until(executor, lambda: agent.ep is not None and agent.ep.k == map_msg.episode
                          and agent.ep.registered, timeout_s=20.0)
    finally:
        probe.destroy_service(service)
        probe.destroy_publisher(pub)
    refused = _refusals(agent) - before
    assert sum(refused.values()) == min(len(bad), 3), refused   # every reply but the sealed one
    assert set(refused) <= {"unsigned", "not_permitted", "bad_signature"}, refused
    added = collections.Counter(agent.stats) - stats
    if honest_after:
        assert added["registrations"] == 1 and not added["registration_failures"] and agent.ep.rep == 0.5
    else:
        assert added["registration_failures"] == 1 and not added["registrations"]
        assert whys == ["no reply to /orchestrator/register_uav sealed by its server in 3 tries "
                        "(another node answers it: see the refused replies)"], whys


def test_the_world_sends_a_task_again_when_its_reply_is_not_sealed_by_the_orchestrator(rig):
    nodes, g, _ = rig
    world = nodes["world"]
    world._start_episode()   # episode 0: its map, then its tasks

    def unsigned_reply_to(req, retries):
        reply = Future()
        reply.set_result(SubmitTask.Response(accepted=True, task_id=req.task.task_id))
        world._submitting, world._submit_call, world._to_submit = reply, (req, retries), []
        before = _refusals(world)
        world._submit_next()
        assert _refusals(world) - before == {"unsigned": 1}
        return reply

    req = world.secure.seal(names.SRV_SUBMIT_TASK, SubmitTask.Request(episode=0, task=task_msg(SPEC.tasks[0])))
    reply = unsigned_reply_to(req, Retries(1))
    again, retries = world._submit_call   # sent again, sealed anew
    assert world._submitting is not reply and again.seal.seq > req.seal.seq and retries.sent_again == 1
    assert again.task.task_id == req.task.task_id and world._phase == "submitting"
    unsigned_reply_to(again, retries)
    assert world._submitting is None and world._phase == "tick"   # given up: the episode goes on
