"""What knowing the next K steps is worth on the anticipation task (docs/experiments.md,
"What a window of the future is worth").

A receding-horizon planner that is told the true slope and slip of the next K control
periods (more than the terrain map's noisy slopes at four distances tell a controller):
at each step it solves the hindsight bound's node search (`slope_env.hindsight.dp.lower`)
over those K steps from where the mechanism is, with nothing counted beyond them, and
moves toward the search's first node. K = the episode's length is the bound's own search;
K = 1 is the per-step greedy optimum on the lattice. Scored on the first suite episodes
as the gain over the paper's rule (steering toward (1/6, 35 cm)) with the bound's lower
value as 1, from suite totals.

    python scripts/window_planner_pilot.py [env id] [episodes] [K ...]
    python scripts/window_planner_pilot.py SlopeTractionAnticipation-v2 10 1 10 40

The same search run on what the controller *observes* (docs/experiments.md, "What the map
carries, and anticipation v3"): ``--observed MARGIN`` plans K steps ahead from the
observation alone: the terrain slope now (the clinometer reading less the body pitch the
model predicts, as the greedy oracle reads it), the map's slopes ahead (linear between the
readings, the last held beyond; without a map the slope now is held), the slip forecast
from the meter (held where the slip is constant through an episode, else the OU mean
reversion), and the front-load limit raised by MARGIN W against the forecast's error. The
soil (fixed on these tasks) is the task's. No future is read from the env.

    python scripts/window_planner_pilot.py SlopeTractionAnticipation-v3 20 40 --observed 0.001

``--env-kwargs KEY=VALUE ...`` (last) changes the id's keywords (the candidates of
docs/experiments.md, "What the map carries, and anticipation v3").
"""

from __future__ import annotations

import sys
import time

import numpy as np

from agents.controllers.baselines import make_baseline
from agents.environments import parse_env_kwargs
from agents.evaluation.suite import suite_seeds
from slope_env.envs import action_toward
from slope_env.envs._setup import CONTROL_PERIOD, OU_THETA
from slope_env.hindsight import hindsight_bound
from slope_env.hindsight.bound import _flat_of, episodes_of, lattice_for, setup_of
from slope_env.hindsight.dp import Episodes, budget_of, lower, surfaces
from slope_env.hindsight.trajectory import make_episode_env, record_trajectories


def steer(env, seed: int, target) -> float:
    """The return of ``target(t, e, h)`` -> (e, H) steered toward at every step."""
    setup = setup_of(env)
    _, info = env.reset(seed=int(seed))
    e, h = float(info["eccentricity"]), float(info["hook_height"])
    total = 0.0
    for t in range(10_000):
        a = action_toward(setup, e, h, *target(t, e, h))
        _, r, terminated, truncated, info = env.step(a)
        total += float(r)
        e, h = float(info["eccentricity"]), float(info["hook_height"])
        if terminated or truncated:
            return total
    raise RuntimeError("the episode did not end")


def window_returns(env, seed: int, windows: list[int]) -> dict[int, float]:
    """The return of the planner told the next ``k`` steps, for each ``k`` of ``windows``,
    on the episode of ``seed``. A task with an episode cost limit is refused: each window
    would be planned with the whole budget, so the planner could spend it many times."""
    setup = setup_of(env)
    if budget_of(setup) is not None:
        raise ValueError(f"{env.spec.id if env.spec else env}: the window planner does not "
                         "carry an episode cost limit across windows")
    lattice = lattice_for(setup)
    [traj] = record_trajectories(env, [int(seed)])
    full = episodes_of(setup, [traj])
    surf = surfaces(setup, lattice, full)
    out = {}
    for k in windows:
        def plan(t, e, h, k=k):
            window = slice(t, min(traj.n_steps, t + k))
            eps = Episodes(slope=full.slope[:, window], slip_ratio=full.slip_ratio[:, window],
                           flats=full.flats, start=np.array([[e, h]]))
            node = lower(setup, lattice, eps, surf[:, window]).path[0, 0]
            return float(node[0]), float(node[1])
        out[k] = steer(env, seed, plan)
    return out


def forecast(setup, obs: np.ndarray, slope_now: float, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The slope [rad] and slip of the next ``k`` control periods as the observation tells
    them: the slip held (constant slip) or reverting to the OU mean; the positions those
    slips advance the vehicle to; the map's slopes there, linear between its readings and
    the slope now (``slope_now`` held without a map)."""
    slip_now = float(obs[1])
    if setup.slip_mode == "ou":
        mean = 0.5 * (setup.slip_range[0] + setup.slip_range[1])
        slip = mean + (slip_now - mean) * (1.0 - OU_THETA) ** np.arange(k)
    else:
        slip = np.full(k, slip_now)
    ahead = np.concatenate([[0.0], np.cumsum(setup.wheel_speed * (1.0 - slip[:-1])
                                             * CONTROL_PERIOD)])
    distances = setup.preview_distances
    if not distances:
        return np.full(k, slope_now), slip
    readings = np.asarray(obs[-len(distances):], dtype=np.float64)
    return np.interp(ahead, np.concatenate([[0.0], distances]),
                     np.concatenate([[slope_now], readings])), slip


def observed_return(env, seed: int, k: int, margin: float) -> float:
    """The return of the planner that reads only the observation (the module docstring):
    at each step the node search over its K-step forecast, the front-load line raised by
    ``margin`` W, and a move toward the first node. Refuses a task with a cost limit (as
    :func:`window_returns`), a soil pool (the soil would be read from the env) or a task
    without the slip meter."""
    setup = setup_of(env)
    if budget_of(setup) is not None or setup.pool is not None or setup.slip_sensor != "meter":
        raise ValueError(f"{env.spec.id if env.spec else env}: the observed planner needs a "
                         "fixed soil, a slip meter and no episode cost limit")
    lattice, flat = lattice_for(setup), _flat_of(setup, 0)
    reader = make_baseline("greedy_oracle", env)  # its terrain_slope: the pitch taken off
    obs, info = env.reset(seed=int(seed))
    e, h = float(info["eccentricity"]), float(info["hook_height"])
    total, left = 0.0, env.spec.max_episode_steps
    for _ in range(10_000):
        slope_now = float(reader.terrain_slope(np.asarray(obs, dtype=np.float64)[None])[0])
        slope, slip = forecast(setup, obs, slope_now, min(k, left))
        eps = Episodes(slope=slope[None], slip_ratio=slip[None], flats=[flat],
                       start=np.array([[e, h]]))
        surf = surfaces(setup, lattice, eps)
        surf[..., 1] -= margin * setup.weight  # W_f taken as lower by the margin
        node = lower(setup, lattice, eps, surf).path[0, 0]
        obs, r, terminated, truncated, info = env.step(
            action_toward(setup, e, h, float(node[0]), float(node[1])))
        total += float(r)
        left -= 1
        e, h = float(info["eccentricity"]), float(info["hook_height"])
        if terminated or truncated:
            return total
    raise RuntimeError("the episode did not end")


def main(env_id: str, n_episodes: int, windows: list[int], margin: float | None = None,
         env_kwargs: dict | None = None) -> None:
    env = make_episode_env(env_id, env_kwargs)
    seeds = [int(s) for s in suite_seeds(100)[:n_episodes]]
    paper = 0.0
    totals = {k: 0.0 for k in windows}
    start = time.process_time()
    for seed in seeds:
        paper += steer(env, seed, lambda t, e, h: (1.0 / 6.0, 35.0))
        if margin is None:
            for k, ret in window_returns(env, seed, windows).items():
                totals[k] += ret
        else:
            for k in windows:
                totals[k] += observed_return(env, seed, k, margin)
    cpu = time.process_time() - start
    best = sum(b.lower for b in hindsight_bound(env_id, seeds, env_kwargs))
    told = "the true window" if margin is None else f"the observation, margin {margin:g} W"
    print(f"{env_id}, first {n_episodes} suite episodes, planners told {told} "
          f"({cpu:.0f} CPU s for the planners): "
          f"bound lower {best:.4f}, paper's rule {paper:.4f}")
    for k, total in totals.items():
        print(f"  K={k}: return {total:.4f}, gain over the paper's rule "
              f"{(total - paper) / (best - paper):.3f}")


if __name__ == "__main__":
    args = sys.argv[1:]
    kwargs = None
    if "--env-kwargs" in args:  # the rest: KEY=VALUE items (YAML values), as train.py's
        i = args.index("--env-kwargs")
        kwargs, args = parse_env_kwargs(args[i + 1:]), args[:i]
    observed = None
    if "--observed" in args:
        i = args.index("--observed")
        observed = float(args[i + 1])
        args = args[:i] + args[i + 2:]
    main(args[0] if args else "SlopeTractionAnticipation-v2",
         int(args[1]) if len(args) > 1 else 10,
         [int(a) for a in args[2:]] or [1, 10, 40], observed, kwargs)
