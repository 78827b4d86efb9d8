"""Campaigns (issue 13): the pool persists, rep is carried and learned, batching is exact."""
import numpy as np
import pytest

from sim_world.core.campaign import PoolOptions, campaign_episode, draw_pool
from sim_world.core.config import ConfigError, ScenarioConfig
from uav_crowd_eval.campaign import first_attempt, run_campaign, run_campaigns
from uav_crowd_eval.methods import CAMPAIGN_METHODS, campaign_method, get_method
from uav_crowd_eval.runner import run_specs
from uav_crowd_eval.stats import paired_permutation_test

CFG = ScenarioConfig(n_uavs=6, n_tasks=3, unreliable_ratio=0.5, t_max=120)


def test_pool_is_drawn_once_and_flies_every_episode():
    pool = draw_pool(CFG, 5, PoolOptions(failure=(0.2, 0.6)))
    again = draw_pool(CFG, 5, PoolOptions(failure=(0.2, 0.6)))
    assert again.profiles == pool.profiles and np.array_equal(again.unreliable, pool.unreliable)
    assert np.array_equal(again.delivery_failure, pool.delivery_failure)
    assert pool.unreliable.sum() == CFG.n_unreliable == 3
    assert np.all((pool.delivery_failure[pool.unreliable] >= 0.2) & (pool.delivery_failure[pool.unreliable] <= 0.6))
    assert np.all(pool.delivery_failure[~pool.unreliable] == 0.0)
    e0, e1 = campaign_episode(CFG, pool, 0), campaign_episode(CFG, pool, 1)
    for e in (e0, e1):
        assert e.uavs == pool.profiles
        assert np.array_equal(e.unreliable, pool.unreliable)
        assert np.array_equal(e.delivery_failure, pool.delivery_failure)
    assert not np.array_equal(e0.starts, e1.starts) or e0.tasks != e1.tasks   # the maps change
    other = draw_pool(CFG, 6, PoolOptions(failure=(0.2, 0.6)))
    assert not np.array_equal(other.delivery_failure, pool.delivery_failure)


def test_over_declaring_owners_claim_high_priors_whatever_the_truth():
    honest = draw_pool(CFG, 1)
    liars = draw_pool(CFG, 1, PoolOptions(over_declare=1.0))
    assert np.all(liars.declared_prior >= 0.9) and liars.over_declared.all()
    assert np.array_equal(liars.unreliable, honest.unreliable)   # the truth does not move
    assert not honest.over_declared.any()
    assert np.array_equal(honest.success_probability,
                          np.where(honest.unreliable, 1.0 - CFG.unreliable_delivery_failure, 1.0))


@pytest.mark.parametrize("kwargs, field", [(dict(failure=(0.7, 0.2)), "failure"),
                                           (dict(over_declare=1.5), "over_declare"),
                                           (dict(over_declare_range=(0.9, 1.2)), "over_declare_range")])
def test_pool_options_refuse_bad_values_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        PoolOptions(**kwargs)


def test_world_applies_each_uavs_own_failure_probability():
    always = run_campaign(CFG, 3, 3, "random", options=PoolOptions(failure=(1.0, 1.0)))
    bad = {f"uav_{i}" for i in np.flatnonzero(always.pool.unreliable)}
    events = [e for r in always.episodes for e in r.events]
    assert not any(e["kind"] == "delivered" and e["uav"] in bad for e in events)
    assert any(e["kind"] == "delivery_failed" and e["uav"] in bad for e in events)
    never = run_campaign(CFG, 3, 3, "random", options=PoolOptions(failure=(0.0, 0.0)))
    events = [e for r in never.episodes for e in r.events]
    assert not any(e["kind"] == "delivery_failed" for e in events)


def test_rep_is_carried_across_episodes_and_learned_from_outcomes():
    c = run_campaign(CFG, 3, 6, "random", options=PoolOptions(failure=(1.0, 1.0)))
    assert np.array_equal(c.rep[0], c.pool.declared_prior)
    flown = {(k, e["uav"]) for k, r in enumerate(c.episodes) for e in r.events if e["kind"] in ("assign", "redispatch")}
    for k in range(6):
        for i in range(CFG.n_uavs):
            if (k, f"uav_{i}") not in flown:   # no settlement: rep unchanged through the episode
                assert c.rep[k + 1, i] == c.rep[k, i]
    bad = c.pool.unreliable
    moved = c.rep[-1] != c.rep[0]
    assert np.all(c.rep[-1][bad & moved] < c.rep[0][bad & moved])   # a UAV that always fails
    assert (bad & moved).any()
    assert c.rep.shape == (7, CFG.n_uavs) and c.payments.shape == (6, CFG.n_uavs)


def test_campaign_episode_zero_equals_a_fresh_facade():
    """Episode 0 on a campaign facade is the same episode as on a fresh facade."""
    c = run_campaign(CFG, 4, 1, "aco_rep")
    spec = campaign_episode(CFG, c.pool, 0)
    fresh = run_specs([spec], campaign_method("aco_rep"))[0]
    assert fresh.metrics == c.episodes[0].metrics
    assert fresh.events == c.episodes[0].events


def test_batched_campaigns_equal_single_campaigns():
    both = run_campaigns(CFG, [1, 2], 3, "aco_rep_pheromone")
    for c in both:
        one = run_campaign(CFG, c.seed, 3, "aco_rep_pheromone")
        assert np.array_equal(one.rep, c.rep) and np.array_equal(one.first, c.first)
        assert [e.metrics for e in one.episodes] == [e.metrics for e in c.episodes]


def test_every_campaign_rule_redispatches_alike_and_only_the_oracle_knows_truth():
    for name, m in CAMPAIGN_METHODS.items():
        assert m.redispatch_failed and m.mode == "crowd" and m.policy == "ppo8_local"
        assert m.oracle == (name == "oracle")
    assert campaign_method("random").orchestrator_config(CFG).dispatch.rule == "random"
    with pytest.raises(ValueError, match="^method:"):   # the launcher's lookup refuses them
        get_method("random")


def test_first_attempt_counts_only_the_first_uav_sent():
    class R:
        t_end = 10
        events = [{"t": 0, "kind": "assign", "uav": "a", "task": "t0"},
                  {"t": 1, "kind": "delivery_failed", "uav": "a", "task": "t0"},
                  {"t": 1, "kind": "redispatch", "uav": "b", "task": "t0"},
                  {"t": 3, "kind": "delivered", "uav": "b", "task": "t0"},
                  {"t": 0, "kind": "assign", "uav": "c", "task": "t1"},
                  {"t": 2, "kind": "delivered", "uav": "c", "task": "t1"}]
    assert first_attempt(R, 3) == pytest.approx(1 / 3)   # t1 only; t2 never assigned


@pytest.mark.parametrize("kwargs, field", [(dict(episodes=0), "episodes"), (dict(seeds=[]), "seeds"),
                                           (dict(seeds=[1, 1]), "seeds")])
def test_bad_campaign_arguments_are_refused_naming_the_field(kwargs, field):
    args = dict(scenario=CFG, seeds=[1], episodes=2, method="random") | kwargs
    with pytest.raises(ValueError, match=f"^{field}:"):
        run_campaigns(**args)


@pytest.mark.parametrize("field", ["n_uavs", "n_tasks"])
def test_a_campaign_without_uavs_or_tasks_is_refused(field):
    with pytest.raises(ConfigError) as e:
        run_campaigns(CFG.replace(**{field: 0}), [1], 2, "random")
    assert e.value.field == field


def test_paired_permutation_test():
    rng = np.random.default_rng(0)
    x = rng.random(40)
    assert paired_permutation_test(x, x) == 1.0
    assert paired_permutation_test(x + 0.05, x) < 0.001      # a consistent shift
    assert paired_permutation_test(x, rng.permutation(x)) > 0.05
    with pytest.raises(ValueError, match="paired"):
        paired_permutation_test(x, x[:-1])


def test_campaign_ledger_resumes_rep_and_refuses_tampered_or_foreign_ledgers(tmp_path):
    import json
    import shutil
    first = run_campaign(CFG, 3, 3, "random", ledger_dir=tmp_path)
    path = tmp_path / "campaign_3.jsonl"
    assert path.exists() and len(path.read_text().splitlines()) > 0
    from edge_orchestrator.core.ledger import Ledger, campaign_genesis
    from sim_world.core.campaign import campaign_id
    history = Ledger(str(path), campaign_genesis(campaign_id(CFG, 3))).reps()
    assert sum(n for _, n in history.values()) == len(path.read_text().splitlines())
    assert {u: r for u, (r, _) in history.items()} == {
        f"uav_{i}": first.rep[-1][i] for i in range(CFG.n_uavs) if f"uav_{i}" in history}
    # a restart: a new facade on the same ledger starts from the reps where the ledger ends
    resumed = run_campaigns(CFG, [3], 1, "random", ledger_dir=tmp_path, first_episode=3)[0]
    assert np.allclose(resumed.rep[0], first.rep[-1])
    # another campaign's ledger (seed 4's name) is refused at its first line
    shutil.copy(path, tmp_path / "campaign_4.jsonl")
    shutil.copy(str(path) + ".head", str(tmp_path / "campaign_4.jsonl") + ".head")
    with pytest.raises(ValueError, match="line 1 .*another campaign"):
        run_campaigns(CFG, [4], 1, "random", ledger_dir=tmp_path)
    # an edited entry is refused, naming its line
    lines = path.read_text().splitlines()
    e = json.loads(lines[1])
    e["rep"] = 1.0
    lines[1] = json.dumps(e, sort_keys=True, separators=(",", ":"))
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="line 2 .*edited"):
        run_campaigns(CFG, [3], 1, "random", ledger_dir=tmp_path, first_episode=4)


def test_a_pool_of_another_size_is_refused_and_plain_episodes_are_unchanged():
    from sim_world.core.scenario import sample_episode
    pool = draw_pool(CFG, 1)
    with pytest.raises(ValueError, match="^pool:"):
        campaign_episode(CFG.replace(n_uavs=5), pool, 0)
    plain = sample_episode(CFG, 1, 0)
    assert plain.delivery_failure is None     # the world uses the config's value, as before
    assert plain.uavs != pool.profiles
