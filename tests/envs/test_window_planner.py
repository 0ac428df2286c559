"""scripts/window_planner_pilot.py: the planner told the next K steps. Told the whole
episode it is the bound's own node search (the principle of optimality: re-planning from
where its first move led finds the rest of the same best path); told less it earns no more."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

import slope_env  # noqa: F401
from slope_env.hindsight import hindsight_bound
from slope_env.hindsight.trajectory import make_episode_env

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "window_planner_pilot.py"


def _script():
    spec = importlib.util.spec_from_file_location("window_planner_pilot", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("env_id", ["SlopeTractionAnticipation-v2", "SlopeTraction-v0"])
def test_the_whole_window_is_the_bounds_node_search_and_less_earns_no_more(env_id):
    kwargs, seed = {"max_episode_steps": 30}, 1_000_003
    env = make_episode_env(env_id, kwargs)
    returns = _script().window_returns(env, seed, [1, 5, 30])
    env.close()
    [b] = hindsight_bound(env_id, [seed], kwargs, workers=1)
    assert returns[30] == pytest.approx(b.search_value, rel=1e-9, abs=1e-9)
    assert max(returns.values()) <= b.upper
    assert returns[1] <= returns[30] + 1e-9 and returns[5] <= returns[30] + 1e-9


def test_a_task_with_a_cost_limit_is_refused():
    env = make_episode_env("SlopeTractionStable-v1", {"max_episode_steps": 5})
    with pytest.raises(ValueError, match="cost limit"):
        _script().window_returns(env, 1_000_000, [1])
    env.close()
