"""The in-process episode runner: determinism, a hand-checked episode, centralized mode,
re-dispatch after dropout, and the batch form agreeing with single episodes."""
import math

import pytest

from edge_orchestrator.core.metrics import NOT_APPLICABLE
from sim_world.core.scenario import NEVER, sample_episode
from sim_world.core.scenario_io import default_scenario
from uav_crowd_eval.methods import METHODS, get_method
from uav_crowd_eval.runner import run_batch, run_episode, run_specs

from uav_agent.core.policy import load_policy

from eval_helpers import DOUBLES, corridor

# the hand-written rule: on the open corridors below it flies straight at the goal, so the
# episodes are hand-checkable whatever the shipped checkpoints do
POLICY = load_policy("greedy_direction")


@pytest.mark.parametrize("method", ["centralized_ppo", "proposed", "gating_off"])
def test_same_seed_same_metrics_and_events(method):
    cfg = default_scenario().replace(unreliable_ratio=0.4, p_drop=0.2)
    a = run_episode(cfg, 3, 5, method, POLICY)
    b = run_episode(cfg, 3, 5, method, POLICY)
    assert a.metrics == b.metrics
    assert a.events == b.events
    assert [t.tolist() for t in a.trajectories] == [t.tolist() for t in b.trajectories]


def test_batch_equals_single_episodes():
    cfg = default_scenario().replace(unreliable_ratio=0.2)
    batch = run_batch(cfg, 1, range(4), "proposed", POLICY)
    for k, res in enumerate(batch):
        assert res.metrics == run_episode(cfg, 1, k, "proposed", POLICY).metrics


def test_centralized_tiny_episode_by_hand():
    res = run_episode(corridor(), 0, 0, "centralized_ppo", POLICY)
    m = res.metrics
    # 3 moves east from (0, 0) to (3, 0), delivered at t = 3, battery 10 moves
    assert [tuple(c) for c in res.trajectories[0]] == [(0, 0), (1, 0), (2, 0), (3, 0)]
    assert (m.success, m.reach_steps, m.c_col, m.coll_per_step) == (1.0, 3.0, 0.0, 0.0)
    assert m.v_task == 2.0 and m.utility == pytest.approx(2.0)
    assert m.energy_left == pytest.approx(0.7, abs=1e-6)
    assert m.payment == 0.0 and m.gini is None
    assert m.to_csv_row()["Gini"] == NOT_APPLICABLE
    assert [e["kind"] for e in res.events] == ["assign", "plan", "delivered", "end"]   # the same route as proposed


def test_proposed_tiny_episode_payment_by_hand():
    res = run_episode(corridor(), 0, 0, "proposed", POLICY)
    m = res.metrics
    # Eq. (2): d = 3 (d_max = 2G = 12), e = 0.3, urgency 0.5, success
    c = 0.2 * 3 / 12 + 0.2 * 0.3 + 0.3 * 0.5 + 1.0
    rep = 0.8 * 0.8 + 0.2 * 1.0  # Eq. (3), eta = 0.2
    r = 1.0 + math.tanh(c) + 0.5 * rep  # Eq. (4)
    assert m.success == 1.0 and m.reach_steps == 3.0
    assert m.payment == pytest.approx(r, abs=1e-6)
    assert m.gini == pytest.approx(0.0, abs=1e-6)  # one participant
    assert m.utility == pytest.approx(2.0 - 0.1 * r, abs=1e-6)  # Eq. (1), lambda_pay = 0.1
    assert any(e["kind"] == "plan" and e["success"] for e in res.events)


@pytest.mark.parametrize("method", ["centralized_ppo", "proposed"])
def test_dropout_triggers_one_redispatch(method):
    fixed = corridor(starts=((0, 0), (0, 2)), goal=(7, 0), size=8)
    spec = sample_episode(fixed, 0, 0)
    first = run_specs([spec], method, POLICY)[0]
    holder = next(e["uav"] for e in first.events if e["kind"] == "assign")
    other = "uav_1" if holder == "uav_0" else "uav_0"
    spec.dropout_tick[:] = NEVER
    spec.dropout_tick[int(holder.split("_")[1])] = 2  # goes silent at t = 2, mid-flight
    res = run_specs([spec], method, POLICY)[0]
    kinds = [(e["kind"], e["uav"]) for e in res.events]
    assert ("dropout", holder) in kinds and ("dropout_detected", holder) in kinds
    assert kinds.count(("redispatch", other)) == 1
    assert ("delivered", other) in kinds
    detected = next(e["t"] for e in res.events if e["kind"] == "dropout_detected")
    assert detected == 5  # last heard at t = 1, heartbeat deadline 3 steps
    assert res.metrics.success == 1.0


def test_failed_delivery_is_redispatched_for_proposed_only():
    fixed = corridor(starts=((0, 0), (0, 2)), goal=(7, 0), size=8, unreliable_ratio=1.0,
                     unreliable_action_noise=0.0, unreliable_delivery_failure=1.0)
    prop = run_episode(fixed, 0, 0, "proposed", POLICY)
    cent = run_episode(fixed, 0, 0, "centralized_ppo", POLICY)
    once = run_episode(fixed, 0, 0, "no_redispatch", POLICY)
    for res in (prop, cent):   # every method re-dispatches alike: once, then the task fails
        assert [e["kind"] for e in res.events].count("delivery_failed") == 2
        assert any(e["kind"] == "redispatch" for e in res.events)
    assert [e["kind"] for e in once.events].count("delivery_failed") == 1   # its own ablation row
    assert prop.metrics.success == cent.metrics.success == once.metrics.success == 0.0


def test_a_method_flies_only_the_observation_it_names():
    """Every method reads the paper's o_t; the oracle checkpoint is refused there, naming both
    modes, and flies only in the labelled reference method."""
    cfg = default_scenario()
    with pytest.raises(ValueError, match=r"obs_mode: 'local' is asked for, but policy ppo8_oracle reads 'bfs_oracle'"):
        run_episode(cfg, 0, 0, "proposed", "ppo8_oracle")
    assert run_episode(cfg, 0, 0, "proposed_oracle_obs").metrics.success >= 0
    for name in ("proposed", "centralized_ppo", "centralized_dqn", "proposed_greedy", "centralized_greedy"):
        assert METHODS[name].obs_mode == "local" and METHODS[name].planner == "GA_ACO"


def test_full_is_proposed_and_bad_names_refused():
    cfg = default_scenario()
    assert run_episode(cfg, 0, 2, "full", POLICY).metrics == run_episode(cfg, 0, 2, "proposed", POLICY).metrics
    assert set(METHODS) >= {"centralized_ppo", "centralized_dqn", "proposed", "rl_only", "rl_ga",
                            "rl_aco", "gating_off", "full"}
    with pytest.raises(ValueError, match="method"):
        get_method("nope")
    with pytest.raises(ValueError, match=r"checkpoint \(.*A4\) does not fit the wanted \(.*A8\): action_set differ"):
        run_episode(cfg, 0, 0, "proposed", load_policy("greedy_direction", action_set=4))


def test_a_local_mode_policy_reads_its_own_window():
    """proposed (ppo8_local by default): the runner feeds it the `local` o_t (its recorded mode and R);
    a batch equals its single episodes there too."""
    from uav_agent.core.policy import load_policy
    pol, widths = load_policy("ppo8_local"), []

    class Spy:
        action_set, obs_spec = pol.action_set, pol.obs_spec

        def act(self, obs):
            widths.append(obs.shape[-1])
            return pol.act(obs)

    cfg = default_scenario()
    batch = run_batch(cfg, 2, range(3), "proposed", Spy())
    assert widths and set(widths) == {pol.obs_spec.obs_dim} == {156}
    assert [r.metrics for r in batch] == [run_episode(cfg, 2, k, "proposed").metrics for k in range(3)]
    assert any(e["kind"] == "delivered" for r in batch for e in r.events)


def test_doubles_shared():
    assert set(DOUBLES) == {"ppo8_local", "dqn8_local", "ppo8_oracle"}


def test_a_uav_that_arrives_on_its_dropout_tick_reports_nothing():
    """Silent from its dropout tick on, as the agent node is (one AgentEpisode rule): the
    orchestrator learns of the arrival never, drops the UAV and re-dispatches its task."""
    fixed = corridor(starts=((0, 0), (0, 2)), goal=(5, 0), size=8)
    spec = sample_episode(fixed, 0, 0)
    first = run_specs([spec], "proposed", POLICY)[0]
    holder, arrival = next((e["uav"], e["t"]) for e in first.events if e["kind"] == "delivered")
    spec.dropout_tick[:] = NEVER
    spec.dropout_tick[int(holder.split("_")[1])] = arrival
    res = run_specs([spec], "proposed", POLICY)[0]
    kinds = [(e["kind"], e["uav"]) for e in res.events]
    assert ("delivered", holder) not in kinds and ("dropout_detected", holder) in kinds
    assert [e["kind"] for e in res.events].count("redispatch") == 1
