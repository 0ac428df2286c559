"""scripts/window_planner_pilot.py: the planner told the next K steps. Told the whole
episode it is the bound's own node search (the principle of optimality: re-planning from
where its first move led finds the rest of the same best path); told less it earns no more."""

from __future__ import annotations

import numpy as np
import pytest

import slope_env  # noqa: F401
from slope_env.hindsight import hindsight_bound
from slope_env.hindsight.trajectory import make_episode_env


@pytest.fixture
def planner(project_script):
    """scripts/window_planner_pilot.py as a module."""
    return project_script("window_planner_pilot")


@pytest.mark.parametrize("env_id", ["SlopeTractionAnticipation-v2", "SlopeTraction-v0"])
def test_the_whole_window_is_the_bounds_node_search_and_less_earns_no_more(env_id, planner):
    kwargs, seed = {"max_episode_steps": 30}, 1_000_003
    env = make_episode_env(env_id, kwargs)
    returns = planner.window_returns(env, seed, [1, 5, 30])
    env.close()
    [b] = hindsight_bound(env_id, [seed], kwargs, workers=1)
    assert returns[30] == pytest.approx(b.search_value, rel=1e-9, abs=1e-9)
    assert max(returns.values()) <= b.upper
    assert returns[1] <= returns[30] + 1e-9 and returns[5] <= returns[30] + 1e-9


def test_a_task_with_a_cost_limit_is_refused(planner):
    env = make_episode_env("SlopeTractionStable-v1", {"max_episode_steps": 5})
    with pytest.raises(ValueError, match="cost limit"):
        planner.window_returns(env, 1_000_000, [1])
    env.close()


def test_the_observed_forecast_reads_the_map_and_the_meter_only(planner):
    """Slopes at the vehicle's forecast positions, linear between the slope now and the
    map's readings, the last held beyond; the slip held where it is constant; without a
    map the slope now is held."""
    setup = make_episode_env("SlopeTractionAnticipation-v3").unwrapped.setup
    readings = np.linspace(0.01, 0.16, len(setup.preview_distances))
    obs = np.concatenate([[0.2, 0.25, 0.0, 20.0], readings])
    slope, slip = planner.forecast(setup, obs, 0.05, 120)
    assert np.all(slip == 0.25)
    ahead = np.concatenate([[0.0], np.cumsum(np.full(119, setup.wheel_speed * 0.75))])
    assert slope[0] == 0.05
    assert np.allclose(slope, np.interp(ahead, [0.0, *setup.preview_distances],
                                        [0.05, *readings]))
    assert ahead[-1] > setup.preview_distances[-1] and slope[-1] == readings[-1]
    control = make_episode_env("SlopeTractionAnticipationNoMap-v3").unwrapped.setup
    slope, _ = planner.forecast(control, obs[:4], 0.05, 10)
    assert np.all(slope == 0.05)


def test_the_observed_planner_stays_under_the_bound_and_refuses_what_it_cannot_read(planner):
    kwargs, seed = {"max_episode_steps": 30}, 1_000_002
    env = make_episode_env("SlopeTractionAnticipation-v3", kwargs)
    got = planner.observed_return(env, seed, 10, 0.001)
    env.close()
    [b] = hindsight_bound("SlopeTractionAnticipation-v3", [seed], kwargs, workers=1)
    assert got <= b.upper
    for env_id in ("SlopeTractionStable-v1", "SlopeTractionEstimation-v0"):
        env = make_episode_env(env_id, {"max_episode_steps": 5})
        with pytest.raises(ValueError, match="slip meter and no episode cost limit"):
            planner.observed_return(env, 1_000_000, 1, 0.0)
        env.close()
