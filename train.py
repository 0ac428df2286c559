"""Train PPO on a SlopeTraction env (defaults: SlopeTraction-v0, agents/hyperparams/ppo.yml).

    python train.py                                  # the default run, < 5 min on 2 CPU cores
    python train.py --seed 0 1 2                     # three seeds, for IQM aggregation
    python train.py --resume                         # continue an interrupted run
    python train.py --env-kwargs                     # train on the env as registered
    tensorboard --logdir runs                        # watch it

Writes runs/ppo/<env>/seed_<s>/{model.zip, vecnormalize.pkl, config.yml, evaluations.json,
learning_curve.png, checkpoints/, tb/}. The logic lives in agents/training.py.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from agents.envs import DEFAULT_ENV_ID, parse_env_kwargs
from agents.hyperparams import HyperparamsError
from agents.loading import ModelLoadError
from agents.training import RunExistsError, TrainConfig, load_history, train


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", default=DEFAULT_ENV_ID, help="env id (default %(default)s)")
    p.add_argument("--timesteps", type=int, default=None,
                   help="total env steps (default: n_timesteps in the hyperparameter file)")
    p.add_argument("--seed", type=int, nargs="+", default=[0], help="one run per seed (default 0)")
    p.add_argument("--n-envs", type=int, default=None,
                   help="parallel envs (default: n_envs in the hyperparameter file)")
    p.add_argument("--output", type=Path, default=Path("runs"), help="output folder (default runs)")
    p.add_argument("--hyperparams", type=Path, default=None,
                   help="RL-Zoo-format YAML keyed by env id (default agents/hyperparams/ppo.yml)")
    p.add_argument("--env-kwargs", nargs="*", default=None, metavar="KEY=VALUE",
                   help="keywords of the training envs (values parsed as YAML); default: the\n"
                        "env id's training distribution (agents.envs.TRAINING_ENV_KWARGS);\n"
                        "--env-kwargs with nothing after it: the env as registered")
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    p.add_argument("--overwrite", action="store_true", help="replace an existing run")
    p.add_argument("--eval-freq", type=int, default=TrainConfig.eval_freq,
                   help="env steps between held-out evaluations (default %(default)s)")
    p.add_argument("--checkpoint-freq", type=int, default=TrainConfig.checkpoint_freq,
                   help="env steps between checkpoints (default %(default)s)")
    p.add_argument("--threads", type=int, default=TrainConfig.torch_threads,
                   help="torch threads (default %(default)s)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        env_kwargs = None if args.env_kwargs is None else parse_env_kwargs(args.env_kwargs)
    except ValueError as exc:
        print(f"train.py: error: {exc}", file=sys.stderr)
        return 2
    histories = {}
    for seed in args.seed:
        cfg = TrainConfig(
            env_id=args.env, seed=seed, total_timesteps=args.timesteps, n_envs=args.n_envs,
            output_dir=args.output, hyperparams_file=args.hyperparams, resume=args.resume,
            overwrite=args.overwrite, eval_freq=args.eval_freq,
            env_kwargs=None if env_kwargs is None else dict(env_kwargs),
            checkpoint_freq=args.checkpoint_freq, torch_threads=args.threads,
            progress_bar=not args.no_progress,
        )
        start = time.perf_counter()
        try:
            run_dir = train(cfg)
        except (RunExistsError, ModelLoadError, HyperparamsError, ValueError) as exc:
            print(f"train.py: error: {exc}", file=sys.stderr)
            return 2
        history = load_history(run_dir)
        histories[f"seed {seed}"] = history
        last = history[-1] if history else {}
        score = last.get("normalized_score", last.get("mean_return", float("nan")))
        print(f"seed {seed}: {run_dir} ({time.perf_counter() - start:.0f} s, "
              f"{last.get('timesteps', 0)} steps, held-out score {score:.4f})")
    if len(histories) > 1:
        from agents.plots import plot_learning_curves

        path = args.output / "ppo" / args.env / "learning_curves.png"
        plot_learning_curves(histories, path, title=f"PPO on {args.env}")
        print(f"learning curves: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
