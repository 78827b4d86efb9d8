"""The world stops waiting for an agent that missed ticks in a row (a crash), until it answers."""
from __future__ import annotations

from sim_world.core.lockstep import Intent, WorldStepper
from sim_world.core.scenario import sample_episode
from sim_world.core.scenario_io import resolve_scenarios


def _stepper(n_uavs=3):
    spec = sample_episode(resolve_scenarios(None, n_uavs=n_uavs)[0], 1, 0)
    spec.dropout_tick[:] = 10**6   # every UAV in contact throughout
    return WorldStepper(spec)


def test_an_agent_silent_for_n_ticks_is_no_longer_awaited_until_it_answers():
    st = _stepper()
    hold = Intent(0, False, False, (0, 0), 0.0)
    assert st.awaited(3) == [0, 1, 2]
    for t in range(3):
        assert st.awaited(3) == [0, 1, 2], t
        st.step({0: hold, 1: hold})     # uav_2 silent
    assert st.awaited(3) == [0, 1] and st.awaited(0) == [0, 1, 2]
    assert st.comm_losses == 3
    st.step({0: hold, 1: hold})
    assert st.comm_losses == 4          # still counted while not waited for
    st.step({0: hold, 1: hold, 2: hold})   # it answers again: waited for again
    assert st.awaited(3) == [0, 1, 2] and st.misses == [0, 0, 0]
