"""Map families: seeded, structured as named, starts and goals always connected, bad input named."""
import numpy as np
import pytest

from sim_world.core.config import ConfigError, ScenarioConfig
from sim_world.core.distance import UNREACHABLE, distance_field
from sim_world.core.map_families import FAMILIES
from sim_world.core.scenario import NoMapError, sample_episode
from sim_world.core.scenario_io import FAMILIES_DIR, ScenarioFileError, family_scenario, load_scenarios


def _a4_components(free):
    """Number of 4-connected components of the free cells."""
    seen, comps = np.zeros_like(free), 0
    for start in map(tuple, np.argwhere(free)):
        if seen[start]:
            continue
        comps += 1
        stack = [start]
        seen[start] = True
        while stack:
            x, y = stack.pop()
            for c in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
                if 0 <= c[0] < free.shape[0] and 0 <= c[1] < free.shape[1] and free[c] and not seen[c]:
                    seen[c] = True
                    stack.append(c)
    return comps


def _a4_edges(free):
    return int((free[1:] & free[:-1]).sum() + (free[:, 1:] & free[:, :-1]).sum())


def test_every_family_has_an_example_file_and_connected_starts_and_goals():
    assert sorted(p.stem for p in FAMILIES_DIR.glob("*.yaml")) == sorted(FAMILIES)
    assert [c.map_family for c in load_scenarios(FAMILIES_DIR)] == sorted(FAMILIES)
    for family in FAMILIES:
        cfg = family_scenario(family)
        for ep in range(12):
            s = sample_episode(cfg, 5, ep)
            free = ~s.grid.blocked()
            for t in s.tasks:
                d = distance_field(free, t.goal, cfg.action_set)
                assert (d[s.starts[:, 0], s.starts[:, 1]] < UNREACHABLE).all(), (family, ep)


def test_families_are_seeded():
    for family in FAMILIES:
        cfg = family_scenario(family)
        a, b, c = (sample_episode(cfg, seed, 0).grid.obstacles for seed in (1, 1, 2))
        assert np.array_equal(a, b) and not np.array_equal(a, c), family


def test_maze_is_perfect_at_width_1_and_connected_at_width_2():
    for ep in range(5):
        obs = sample_episode(ScenarioConfig(map_family="maze"), 0, ep).grid.obstacles
        free = ~obs
        assert _a4_components(free) == 1 and _a4_edges(free) == free.sum() - 1  # a tree: one path
        obs2 = sample_episode(ScenarioConfig(map_family="maze", corridor_width=2), 0, ep).grid.obstacles
        assert _a4_components(~obs2) == 1 and obs2[0:2, 0:2].sum() == 0  # 2x2 corridor cells


def test_rooms_serpentine_and_u_traps_are_shaped_as_named():
    g = 16
    rooms = sample_episode(ScenarioConfig(map_family="rooms", room_size=4, door_width=2), 0, 0).grid.obstacles
    assert _a4_components(~rooms) == 1
    for wall in (4, 9):  # 3 x 3 rooms (the last takes the leftover 6): 3 doors of 2 per wall line
        assert (~rooms[wall]).sum() == 3 * 2 and (~rooms[:, wall]).sum() == 3 * 2
    snake = sample_episode(ScenarioConfig(map_family="serpentine"), 0, 0).grid.obstacles
    walls = [k for k in range(g) if snake[k].sum() == g - 1] or [k for k in range(g) if snake[:, k].sum() == g - 1]
    assert walls == [1, 3, 5, 7, 9, 11, 13] and _a4_components(~snake) == 1
    ends = np.argwhere(~snake)
    d = distance_field(~snake, tuple(ends[0]), 8)
    assert d[~snake].max() >= 7 * (g - 1)  # the way across runs along every corridor
    traps = sample_episode(ScenarioConfig(map_family="u_trap", n_traps=1, trap_size=5), 0, 0).grid.obstacles
    assert traps.sum() == 3 * 5 - 2
    xs, ys = np.nonzero(traps)
    assert xs.max() - xs.min() == 4 and ys.max() - ys.min() == 4


@pytest.mark.parametrize("kw,field", [
    ({"map_family": "cave"}, "map_family"),
    ({"map_family": "maze", "corridor_width": 8}, "corridor_width"),
    ({"map_family": "serpentine", "corridor_width": 8}, "corridor_width"),
    ({"map_family": "rooms", "room_size": 8}, "room_size"),
    ({"map_family": "rooms", "room_size": 3, "door_width": 4}, "door_width"),
    ({"map_family": "u_trap", "trap_size": 2}, "trap_size"),
    ({"map_family": "u_trap", "trap_size": 17}, "trap_size"),
    ({"map_family": "maze", "corridor_width": 0}, "corridor_width"),
])
def test_impossible_family_parameters_name_the_field(kw, field):
    with pytest.raises(ConfigError) as e:
        ScenarioConfig(**kw)
    assert e.value.field == field and str(e.value).startswith(field + ":")


def test_no_free_path_is_a_value_error_naming_the_family():
    # (1, 1) is a wall crossing of every width-1 maze: no start can be placed at that depot
    cfg = ScenarioConfig(map_family="maze", depot=(1, 1), max_resamples=20)
    with pytest.raises(NoMapError) as e:
        sample_episode(cfg, 0, 0)
    assert isinstance(e.value, ValueError) and e.value.field == "map_family" and "maze" in str(e.value)


def test_bad_family_field_in_a_file_names_file_and_line(tmp_path):
    p = tmp_path / "m.yaml"
    p.write_text("kind: scenario\nmap_family: maze\ncorridor_width: 9\n")
    with pytest.raises(ScenarioFileError) as e:
        load_scenarios(p)
    assert e.value.line == 3 and e.value.field == "corridor_width"
    with pytest.raises(ValueError, match="map_family: no example file"):
        family_scenario("cave")
