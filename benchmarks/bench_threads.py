"""Tianshou PPO through the adapter: its run time against a one-thread run, in one run.

torch's intra-op thread count is per process, so each configuration runs in a fresh
subprocess (``OMP_NUM_THREADS`` and ``MKL_NUM_THREADS`` removed from its environment),
interleaved ``--repeats`` times so machine load falls on all alike:

* ``adapter``: the code a Tianshou user writes, torch untouched before
  ``make_tianshou_env(id, num_envs)`` (its default ``torch_threads="auto"``);
* ``one_thread``: ``torch.set_num_threads(1)`` first, then
  ``make_tianshou_env(..., torch_threads=None)`` -- the reference;
* ``torch_default``: ``make_tianshou_env(..., torch_threads=None)`` with torch's own
  default (one thread per core) -- what the adapter avoids.

Each subprocess builds Tianshou's PPO (64x64 actor and critic, Gaussian policy) on
``--num-envs`` copies, runs one warm-up collection and update (Tianshou's replay buffer
compiles its numba kernels on first use), then times ``OnPolicyTrainer`` for ``--steps``
env steps in collections of ``--collect`` steps, each followed by PPO's update (4 epochs
of minibatches of 64). The report is each configuration's best (shortest) of its runs in
CPU time and in wall-clock time, the thread count it ran on, and the ratio
``adapter / one_thread`` (target: <= 1.5) with ``torch_default / one_thread`` beside it.

The ratios are of CPU time (all threads of the process) by default: on a machine shared
with other jobs the wall-clock time of the same one-thread run swings twofold from run to
run, while its CPU time does not, and oversubscribed threads show in both (they spin and
wait for each other). ``--clock wall`` takes the ratios of wall-clock time instead.

Usage::

    python benchmarks/bench_threads.py                 # a few minutes (9 runs)
    python benchmarks/bench_threads.py --repeats 5 --steps 3200
    python benchmarks/bench_threads.py --clock wall    # ratios of wall-clock time
    python benchmarks/bench_threads.py --json          # the figures as JSON

Needs Tianshou (``pip install -e ".[suites]"``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

CONFIGS = ("adapter", "one_thread", "torch_default")
TARGET_RATIO = 1.5


def _worker(config: str, steps: int, collect: int, num_envs: int) -> dict[str, float]:
    """One configuration in this process; its timed PPO run."""
    import torch

    if config == "one_thread":
        torch.set_num_threads(1)
    import warnings

    from tianshou.algorithm import PPO
    from tianshou.algorithm.modelfree.reinforce import ProbabilisticActorPolicy
    from tianshou.algorithm.optim import AdamOptimizerFactory
    from tianshou.data import Collector, VectorReplayBuffer
    from tianshou.trainer import OnPolicyTrainerParams
    from tianshou.utils.net.common import Net
    from tianshou.utils.net.continuous import ContinuousActorProbabilistic, ContinuousCritic
    from torch.distributions import Independent, Normal

    from slope_env.envs.adapters import make_tianshou_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the adapter's note that it set one thread
        if config == "adapter":
            envs = make_tianshou_env("SlopeTraction-v0", num_envs=num_envs)
        else:
            envs = make_tianshou_env("SlopeTraction-v0", num_envs=num_envs,
                                     torch_threads=None)
    torch.manual_seed(0)
    obs_shape, act_shape = envs.observation_space.shape, envs.action_space.shape
    actor = ContinuousActorProbabilistic(
        preprocess_net=Net(state_shape=obs_shape, hidden_sizes=[64, 64]),
        action_shape=act_shape, unbounded=True)
    critic = ContinuousCritic(preprocess_net=Net(state_shape=obs_shape, hidden_sizes=[64, 64]))
    policy = ProbabilisticActorPolicy(
        actor=actor, dist_fn=lambda loc_scale: Independent(Normal(*loc_scale), 1),
        action_space=envs.action_space, action_scaling=False, action_bound_method="clip")
    algorithm = PPO(policy=policy, critic=critic, optim=AdamOptimizerFactory(lr=3e-4))
    collector = Collector(algorithm, envs, VectorReplayBuffer(collect, num_envs))
    collector.reset(gym_reset_kwargs={"seed": 0})

    def run(n_steps: int) -> None:
        algorithm.run_training(OnPolicyTrainerParams(
            training_collector=collector, test_collector=None, max_epochs=1,
            epoch_num_steps=n_steps, collection_step_num_env_steps=collect, batch_size=64,
            update_step_num_repetitions=4, show_progress=False, verbose=False))

    run(collect)  # warm-up: numba compiles the buffer's kernels
    wall, cpu = time.perf_counter(), time.process_time()
    run(steps)
    return {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu,
            "threads": torch.get_num_threads()}


def _spawn(config: str, args: argparse.Namespace) -> dict[str, float]:
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS",
                                                            "MKL_NUM_THREADS")}
    cmd = [sys.executable, __file__, "--worker", config, "--steps", str(args.steps),
           "--collect", str(args.collect), "--num-envs", str(args.num_envs)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        sys.exit(f"bench_threads: the {config} run failed:\n{out.stderr.strip()}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=1600, help="timed env steps per run")
    parser.add_argument("--collect", type=int, default=400,
                        help="env steps per collection (then one PPO update)")
    parser.add_argument("--num-envs", type=int, default=4, help="vector env copies")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each configuration")
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="the time the ratios are of (default: this process's CPU time)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--worker", choices=CONFIGS, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    for flag in ("steps", "collect", "num_envs", "repeats"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')} must be >= 1")
    if args.steps % args.collect:
        parser.error("--steps must be a multiple of --collect")
    if args.worker:
        print(json.dumps(_worker(args.worker, args.steps, args.collect, args.num_envs)))
        return 0
    try:
        import tianshou  # noqa: F401
    except ImportError:
        print("bench_threads: needs tianshou: pip install -e '.[suites]'", file=sys.stderr)
        return 2

    runs: dict[str, list[dict[str, float]]] = {c: [] for c in CONFIGS}
    for _ in range(args.repeats):
        for config in CONFIGS:
            runs[config].append(_spawn(config, args))
    report = {c: {"wall_s": min(r["wall_s"] for r in rs), "cpu_s": min(r["cpu_s"] for r in rs),
                  "threads": rs[0]["threads"], "runs_wall_s": [r["wall_s"] for r in rs],
                  "runs_cpu_s": [r["cpu_s"] for r in rs]}
              for c, rs in runs.items()}
    key = f"{args.clock}_s"
    ratio = report["adapter"][key] / report["one_thread"][key]
    default_ratio = report["torch_default"][key] / report["one_thread"][key]
    summary = {"steps": args.steps, "num_envs": args.num_envs, "repeats": args.repeats,
               "cpus": os.cpu_count(), "load_average_1min": os.getloadavg()[0],
               "clock": args.clock, "configs": report, "adapter_over_one_thread": ratio,
               "torch_default_over_one_thread": default_ratio,
               "target": TARGET_RATIO, "ok": ratio <= TARGET_RATIO}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"Tianshou PPO, {args.steps} env steps on {args.num_envs} copies, best of "
          f"{args.repeats} (load average {summary['load_average_1min']:.1f} on "
          f"{summary['cpus']} CPUs)")
    for config, r in report.items():
        print(f"  {config:14s} {r['threads']} thread(s)  wall {r['wall_s']:7.2f} s  "
              f"cpu {r['cpu_s']:7.2f} s")
    print(f"{args.clock} time, adapter / one_thread: {ratio:.2f}x (target <= {TARGET_RATIO}x: "
          f"{'ok' if summary['ok'] else 'MISSED'}); torch_default / one_thread: "
          f"{default_ratio:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
