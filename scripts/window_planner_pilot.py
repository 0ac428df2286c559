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
"""

from __future__ import annotations

import sys
import time

import numpy as np

from agents.evaluation.suite import suite_seeds
from slope_env.envs import action_toward
from slope_env.hindsight import hindsight_bound
from slope_env.hindsight.bound import episodes_of, lattice_for, setup_of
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


def main(env_id: str, n_episodes: int, windows: list[int]) -> None:
    env = make_episode_env(env_id)
    seeds = [int(s) for s in suite_seeds(100)[:n_episodes]]
    paper = 0.0
    totals = {k: 0.0 for k in windows}
    start = time.process_time()
    for seed in seeds:
        paper += steer(env, seed, lambda t, e, h: (1.0 / 6.0, 35.0))
        for k, ret in window_returns(env, seed, windows).items():
            totals[k] += ret
    cpu = time.process_time() - start
    best = sum(b.lower for b in hindsight_bound(env_id, seeds))
    print(f"{env_id}, first {n_episodes} suite episodes ({cpu:.0f} CPU s for the planners): "
          f"bound lower {best:.4f}, paper's rule {paper:.4f}")
    for k, total in totals.items():
        print(f"  K={k}: return {total:.4f}, gain over the paper's rule "
              f"{(total - paper) / (best - paper):.3f}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[0] if args else "SlopeTractionAnticipation-v2",
         int(args[1]) if len(args) > 1 else 10,
         [int(a) for a in args[2:]] or [1, 10, 40])
