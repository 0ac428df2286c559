"""The cost of scoring a learner on the benchmark suite at each env-step budget.

Measured in one run, CPU seconds (``time.process_time``: what the machine's load does not
inflate) and wall seconds:

* ``VectorSuite`` set-up, once per training run: the hindsight bound read from its cache
  and replayed, and ``paper_rule`` and ``untuned`` rolled out in the native vector env;
* one budget evaluation: a PPO policy of the default recipe's size (64 × 64, observation
  normalisation) on the suite in the native vector env (``VectorSuite.score``), against
  the same policy through single envs in lock-step (``evaluate_on_suite`` with
  ``EnvPool``, how the trial scores the final model);
* with ``--train STEPS``: the same PPO run (the Zoo recipe, seed 0) trained without and
  with evaluations at the budgets 1e4, 3e4, 1e5, 3e5 within STEPS, alternately
  ``--repeats`` times each; the least CPU time of each is kept (the machine's other load
  only adds to it).

Usage::

    python benchmarks/bench_budget_evaluations.py                    # 100 episodes, every id
    python benchmarks/bench_budget_evaluations.py --train 100000     # + PPO on SlopeTraction-v0
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

BUDGETS = (10_000, 30_000, 100_000, 300_000)


def _timed(fn):
    cpu, wall = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - cpu, time.perf_counter() - wall


def _policy(env_id: str):
    """A PPO policy of the default recipe's size, observation normalisation included."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.environments import make_training_env
    from agents.runs.loading import TrainedAgent

    venv = make_training_env(env_id, 4, 0, {}, normalize=True)
    model = PPO("MlpPolicy", venv, seed=0, device="cpu",
                policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]}})
    assert isinstance(model.get_vec_normalize_env(), VecNormalize)
    return TrainedAgent(model, model.get_vec_normalize_env())


def suite_costs(env_id: str, n_episodes: int) -> dict:
    from agents.evaluation.rollouts import EnvPool
    from agents.evaluation.suite import VectorSuite, evaluate_on_suite, suite_seeds

    agent = _policy(env_id)
    suite, setup_cpu, setup_wall = _timed(lambda: VectorSuite(env_id, n_episodes))
    scores, eval_cpu, eval_wall = _timed(lambda: suite.score(agent))
    suite.close()
    pool = EnvPool(env_id, min(25, n_episodes))
    single, single_cpu, single_wall = _timed(
        lambda: evaluate_on_suite(agent, "ppo", pool, suite_seeds(n_episodes)))
    pool.close()
    return {"env_id": env_id, "episodes": n_episodes,
            "setup_cpu_s": setup_cpu, "setup_wall_s": setup_wall,
            "evaluation_cpu_s": eval_cpu, "evaluation_wall_s": eval_wall,
            "single_envs_cpu_s": single_cpu, "single_envs_wall_s": single_wall,
            "max_abs_return_difference": float(np.max(np.abs(
                np.asarray(scores["returns"]) - single.returns)))}


def training_overhead(env_id: str, steps: int, n_episodes: int, repeats: int = 2) -> dict:
    from agents.runs.files import read_budget_evaluations
    from agents.training.train_config import TrainConfig
    from agents.training.trainer import train

    budgets = [b for b in BUDGETS if b <= steps]
    out: dict = {"env_id": env_id, "timesteps": steps, "budgets": budgets}
    with tempfile.TemporaryDirectory() as tmp:
        for label, b in (("without", None), ("with", budgets)) * repeats:
            cfg = TrainConfig(env_id=env_id, seed=0, total_timesteps=steps,
                              output_dir=Path(tmp) / label, progress_bar=False,
                              tensorboard=False, eval_freq=10**9, checkpoint_freq=10**9,
                              budgets=b, budget_episodes=n_episodes, overwrite=True)
            run, cpu, wall = _timed(lambda cfg=cfg: train(cfg))
            out.setdefault(f"{label}_cpu_s_each", []).append(cpu)
            out[f"{label}_cpu_s"] = min(out[f"{label}_cpu_s_each"])
            out[f"{label}_wall_s"] = min(out.get(f"{label}_wall_s", wall), wall)
            if b:
                data = read_budget_evaluations(run)
                out["evaluated_at"] = [e["timesteps"] for e in data["evaluations"]]
                out["evaluation_wall_s"] = [e["eval_wall_time_s"] for e in data["evaluations"]]
                out["setup_wall_s"] = data["setup_wall_time_s"]
    out["overhead_cpu_s"] = out["with_cpu_s"] - out["without_cpu_s"]
    out["overhead_cpu_fraction"] = out["overhead_cpu_s"] / out["without_cpu_s"]
    return out


def main() -> None:
    from slope_env.envs.registration import ENV_IDS

    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--ids", nargs="+", default=None, help="env ids (default: every id)")
    p.add_argument("--episodes", type=int, default=100, help="suite episodes (default 100)")
    p.add_argument("--train", type=int, default=None, metavar="STEPS",
                   help="also train PPO for STEPS steps without and with the evaluations")
    p.add_argument("--train-id", default="SlopeTraction-v0",
                   help="the env id of the --train runs (default SlopeTraction-v0)")
    p.add_argument("--repeats", type=int, default=2,
                   help="training runs of each kind with --train (default 2)")
    args = p.parse_args()
    import torch

    torch.set_num_threads(1)
    for env_id in args.ids or list(ENV_IDS):
        print(json.dumps(suite_costs(env_id, args.episodes)), flush=True)
    if args.train:
        print(json.dumps(training_overhead(args.train_id, args.train, args.episodes,
                                           args.repeats)), flush=True)


if __name__ == "__main__":
    main()
