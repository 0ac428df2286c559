"""PPO training with checkpoints, held-out evaluation and exact resume of the timestep count.

A run lives in ``<output_dir>/ppo/<env_id>/seed_<seed>/``::

    config.yml              what was run (env id, seed, timesteps, Zoo-format hyperparameters)
    model.zip               the final model            (written when training completes)
    vecnormalize.pkl        its normalisation statistics
    evaluations.json        held-out evaluation history (normalised score vs timesteps)
    learning_curve.png      that history, plotted
    checkpoints/            ckpt_<steps>.zip + ckpt_<steps>_vecnormalize.pkl + latest.json
    tb/                     TensorBoard logs (``tensorboard --logdir runs``)

Checkpoints are taken at the start of a rollout (every parameter update done so far is in
them), so ``resume=True`` continues from the last one, losing at most one checkpoint
interval, with the timestep count, the learning-rate schedule, the optimiser state, the
normalisation statistics and the evaluation history as they were.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from agents.baselines import make_baseline
from agents.envs import (
    DEFAULT_ENV_ID,
    HELDOUT_SEED_BASE,
    check_training_seed,
    make_training_env,
    training_env_kwargs,
)
from agents.evaluation import EnvPool, normalized_score, suite_seeds
from agents.hyperparams import Hyperparams, load_hyperparams, parse_hyperparams
from agents.loading import (
    CONFIG_FILE,
    MODEL_FILE,
    VECNORMALIZE_FILE,
    ModelLoadError,
    TrainedAgent,
    check_model_file,
)

CHECKPOINT_DIR = "checkpoints"
LATEST_FILE = "latest.json"
EVALUATIONS_FILE = "evaluations.json"
LEARNING_CURVE_FILE = "learning_curve.png"


class RunExistsError(RuntimeError):
    """The run folder already holds a run and neither ``resume`` nor ``overwrite`` was asked."""


@dataclass
class TrainConfig:
    """Everything one training run depends on (the CLI flags of ``train.py``)."""

    env_id: str = DEFAULT_ENV_ID
    seed: int = 0
    total_timesteps: int | None = None  # None: the hyperparameter file's n_timesteps
    n_envs: int | None = None  # None: the hyperparameter file's n_envs
    output_dir: Path = Path("runs")
    hyperparams_file: Path | None = None  # None: agents/hyperparams/ppo.yml
    # keyword arguments of the *training* env only (its training distribution); None: the
    # env id's default (agents.envs.TRAINING_ENV_KWARGS), {}: the env as registered.
    # Held-out evaluation and the benchmark suite always run the env as registered.
    env_kwargs: dict[str, Any] | None = None
    eval_freq: int = 20_000  # env steps between held-out evaluations
    n_eval_episodes: int = 16  # held-out episodes per evaluation (seeds 500 000 + k)
    checkpoint_freq: int = 50_000  # env steps between checkpoints
    keep_checkpoints: int = 2  # older checkpoints are deleted
    torch_threads: int = 1  # small MLPs on a shared 2-core CPU: 1 thread is fastest
    progress_bar: bool = True
    tensorboard: bool = True
    resume: bool = False
    overwrite: bool = False
    device: str = "cpu"

    def run_dir(self) -> Path:
        return Path(self.output_dir) / "ppo" / self.env_id / f"seed_{self.seed}"


# ---------------------------------------------------------------------------- callbacks
class HeldOutEvalCallback(BaseCallback):
    """Every ``eval_freq`` steps: deterministic episodes on held-out seeds, scored against the
    oracle and untuned baselines on the same episodes (the learning curve's y-axis)."""

    def __init__(self, env_id: str, env_kwargs: dict, eval_freq: int, n_episodes: int,
                 history: list[dict[str, Any]] | None = None):
        super().__init__()
        self.eval_freq = eval_freq
        self.seeds = suite_seeds(n_episodes, HELDOUT_SEED_BASE)
        self.pool = EnvPool(env_id, n_episodes, env_kwargs)
        self.history: list[dict[str, Any]] = list(history or [])
        self.references: dict[str, float] | None = None
        try:
            refs = {}
            for name in ("oracle", "untuned"):
                agent = make_baseline(name, self.pool.envs[0])
                refs[name] = sum(ep.total_reward for ep in self.pool.run(agent, self.seeds))
            self.references = refs
        except TypeError:  # not a SlopeTraction env: no optimum, plot the raw return
            self.references = None
        self._last_eval = None if not self.history else self.history[-1]["timesteps"]

    def evaluate_now(self) -> dict[str, Any]:
        normalizer = self.model.get_vec_normalize_env()
        agent = TrainedAgent(self.model, normalizer)
        episodes = self.pool.run(agent, self.seeds)
        total = sum(ep.total_reward for ep in episodes)
        entry: dict[str, Any] = {
            "timesteps": int(self.model.num_timesteps),
            "mean_return": total / len(episodes),
            "wall_time_s": time.time(),
        }
        regrets = [ep.info["regret"].mean() for ep in episodes if "regret" in ep.info]
        if regrets:
            entry["mean_regret_N"] = float(np.mean(regrets))
        if self.references is not None:
            entry["normalized_score"] = normalized_score(
                total, self.references["oracle"], self.references["untuned"]
            )
        self.history.append(entry)
        for key in ("normalized_score", "mean_return", "mean_regret_N"):
            if key in entry:
                self.logger.record(f"eval/{key}", entry[key])
        return entry

    def _on_rollout_start(self) -> None:
        if self._last_eval is None or self.num_timesteps - self._last_eval >= self.eval_freq:
            self._last_eval = self.num_timesteps
            self.evaluate_now()

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        if not self.history or self.history[-1]["timesteps"] != self.model.num_timesteps:
            self.evaluate_now()


class ResumableCheckpointCallback(BaseCallback):
    """Every ``save_freq`` steps, at a rollout boundary: model, VecNormalize, eval history."""

    def __init__(self, run_dir: Path, save_freq: int, keep: int, evaluator: HeldOutEvalCallback,
                 last_saved: int | None = None):
        super().__init__()
        self.dir = run_dir / CHECKPOINT_DIR
        self.save_freq = save_freq
        self.keep = keep
        self.evaluator = evaluator
        self._last_saved = last_saved

    def save(self) -> None:
        steps = int(self.model.num_timesteps)
        self.dir.mkdir(parents=True, exist_ok=True)
        model_path = self.dir / f"ckpt_{steps}.zip"
        _atomic(model_path, lambda tmp: self.model.save(tmp))
        normalizer = self.model.get_vec_normalize_env()
        if normalizer is not None:
            _atomic(self.dir / f"ckpt_{steps}_vecnormalize.pkl", normalizer.save)
        history = [h for h in self.evaluator.history if h["timesteps"] <= steps]
        state = {"timesteps": steps, "model": model_path.name, "evaluations": history}
        _atomic(self.dir / LATEST_FILE, lambda tmp: Path(tmp).write_text(json.dumps(state)))
        self._last_saved = steps
        self._prune()

    def _prune(self) -> None:
        ckpts = sorted(self.dir.glob("ckpt_*[0-9].zip"), key=lambda p: int(p.stem.split("_")[1]))
        for old in ckpts[: -self.keep]:
            old.unlink(missing_ok=True)
            old.with_name(old.stem + "_vecnormalize.pkl").unlink(missing_ok=True)

    def _on_rollout_start(self) -> None:
        if self._last_saved is None or self.num_timesteps - self._last_saved >= self.save_freq:
            self.save()

    def _on_step(self) -> bool:
        return True


class TqdmCallback(BaseCallback):
    """A progress bar over the *whole* run (a resumed run starts where it stopped)."""

    def __init__(self, total: int, evaluator: HeldOutEvalCallback | None = None):
        super().__init__()
        self.total = total
        self.evaluator = evaluator

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        self.bar = tqdm(total=self.total, initial=self.model.num_timesteps, unit="step",
                        dynamic_ncols=True, desc="PPO")

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_rollout_start(self) -> None:
        if self.evaluator is not None and self.evaluator.history:
            last = self.evaluator.history[-1]
            score = last.get("normalized_score", last["mean_return"])
            self.bar.set_postfix(score=f"{score:.3f}", refresh=False)

    def _on_training_end(self) -> None:
        self.bar.close()


# ---------------------------------------------------------------------------- helpers
def _atomic(path: Path, write) -> None:
    """Write through a temporary name and rename, so an interruption never leaves half a file."""
    tmp = path.with_name(path.name + ".tmp" + path.suffix)
    write(str(tmp))
    os.replace(tmp, path)


def latest_checkpoint(run_dir: Path) -> dict[str, Any] | None:
    """The state saved with the newest checkpoint of ``run_dir`` (None if there is none)."""
    latest = run_dir / CHECKPOINT_DIR / LATEST_FILE
    if not latest.is_file():
        return None
    try:
        state = json.loads(latest.read_text())
    except ValueError as exc:
        raise ModelLoadError(f"{latest} is damaged ({exc}); cannot resume") from exc
    state["model_path"] = run_dir / CHECKPOINT_DIR / state["model"]
    return state


def _effective_hyperparams(cfg: TrainConfig) -> Hyperparams:
    hp = load_hyperparams(cfg.env_id, cfg.hyperparams_file)
    raw = dict(hp.raw)
    if cfg.n_envs is not None:
        raw["n_envs"] = int(cfg.n_envs)
    if cfg.total_timesteps is not None:
        raw["n_timesteps"] = int(cfg.total_timesteps)
    return parse_hyperparams(cfg.env_id, raw)


def _config_record(cfg: TrainConfig, hp: Hyperparams) -> dict[str, Any]:
    import gymnasium
    import stable_baselines3
    import torch

    raw = {k: (float(v) if k == "n_timesteps" else v) for k, v in hp.raw.items()}
    return {
        "algo": "ppo",
        "env_id": cfg.env_id,
        "seed": cfg.seed,
        "n_envs": hp.n_envs,
        "n_timesteps": hp.n_timesteps,
        "normalize": hp.normalize,
        "env_kwargs": dict(cfg.env_kwargs),
        "hyperparams_file": str(cfg.hyperparams_file or "agents/hyperparams/ppo.yml"),
        "hyperparams": {cfg.env_id: raw},  # Zoo format: reusable as a hyperparameter file
        "train_config": {k: (str(v) if isinstance(v, Path) else v)
                         for k, v in asdict(cfg).items()},
        "versions": {"stable_baselines3": str(stable_baselines3.__version__),
                     "gymnasium": str(gymnasium.__version__), "torch": str(torch.__version__)},
    }


def _prepare_run_dir(cfg: TrainConfig, run_dir: Path) -> dict[str, Any] | None:
    """Decide between fresh start, resume and refusal; return the checkpoint state to resume."""
    has_run = (run_dir / MODEL_FILE).exists() or (run_dir / CHECKPOINT_DIR).exists()
    if cfg.resume:
        state = latest_checkpoint(run_dir)
        if state is None:
            raise ModelLoadError(
                f"nothing to resume in {run_dir}: no {CHECKPOINT_DIR}/{LATEST_FILE} "
                "(start without --resume)"
            )
        check_model_file(state["model_path"])  # truncated/foreign: fail before touching anything
        return state
    if has_run:
        if not cfg.overwrite:
            raise RunExistsError(
                f"{run_dir} already holds a run; pass --resume to continue it, --overwrite to "
                "start over, or another --seed/--output"
            )
        for name in (CHECKPOINT_DIR, "tb"):
            shutil.rmtree(run_dir / name, ignore_errors=True)
        for name in (MODEL_FILE, VECNORMALIZE_FILE, EVALUATIONS_FILE, LEARNING_CURVE_FILE):
            (run_dir / name).unlink(missing_ok=True)
    return None


def build_model(cfg: TrainConfig, hp: Hyperparams, venv: VecEnv, run_dir: Path) -> PPO:
    tb = str(run_dir / "tb") if cfg.tensorboard else None
    return PPO(hp.policy, venv, seed=cfg.seed, tensorboard_log=tb, device=cfg.device, verbose=0,
               **hp.ppo_kwargs)


# ---------------------------------------------------------------------------- train
def train(cfg: TrainConfig, callbacks: list[BaseCallback] | None = None) -> Path:
    """Train (or resume) one run; return its folder. ``callbacks`` are added to SB3's list."""
    import torch

    run_dir = cfg.run_dir()
    state = _prepare_run_dir(cfg, run_dir)
    if state is not None:  # resume with the hyperparameters the run started with
        saved = yaml.safe_load((run_dir / CONFIG_FILE).read_text())
        raw = dict(saved["hyperparams"][cfg.env_id])
        if cfg.total_timesteps is not None:
            raw["n_timesteps"] = int(cfg.total_timesteps)
        hp = parse_hyperparams(cfg.env_id, raw)
        cfg.env_kwargs = dict(saved.get("env_kwargs") or {})
    else:
        hp = _effective_hyperparams(cfg)
        if cfg.env_kwargs is None:
            cfg.env_kwargs = training_env_kwargs(cfg.env_id)
    check_training_seed(cfg.seed, hp.n_envs)
    torch.set_num_threads(max(1, int(cfg.torch_threads)))
    set_random_seed(cfg.seed)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / CONFIG_FILE).write_text(yaml.safe_dump(_config_record(cfg, hp), sort_keys=False))

    venv = make_training_env(cfg.env_id, hp.n_envs, cfg.seed, cfg.env_kwargs,
                             normalize=hp.normalize, normalize_kwargs=hp.normalize_kwargs)
    if state is not None:
        if hp.normalize:
            norm_path = state["model_path"].with_name(state["model_path"].stem
                                                      + "_vecnormalize.pkl")
            venv = VecNormalize.load(str(norm_path), venv.venv)
        model = PPO.load(state["model_path"], env=venv, device=cfg.device,
                         tensorboard_log=str(run_dir / "tb") if cfg.tensorboard else None)
        history, last_saved = state["evaluations"], int(state["timesteps"])
    else:
        model = build_model(cfg, hp, venv, run_dir)
        history, last_saved = [], None

    evaluator = HeldOutEvalCallback(cfg.env_id, {}, cfg.eval_freq, cfg.n_eval_episodes, history)
    checkpointer = ResumableCheckpointCallback(run_dir, cfg.checkpoint_freq,
                                               cfg.keep_checkpoints, evaluator, last_saved)
    cbs: list[BaseCallback] = [evaluator, checkpointer]
    if cfg.progress_bar:
        cbs.append(TqdmCallback(hp.n_timesteps, evaluator))
    cbs.extend(callbacks or [])

    remaining = max(0, hp.n_timesteps - model.num_timesteps)
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=CallbackList(cbs),
                    reset_num_timesteps=state is None, tb_log_name="PPO")
    if model.num_timesteps < hp.n_timesteps:
        # stopped early by a callback, like an interrupt: the last checkpoint (at a rollout
        # boundary) stays the resume point; a mid-rollout save would count untrained steps
        venv.close()
        return run_dir
    _save_final(model, evaluator, run_dir, cfg.env_id)
    checkpointer.save()
    venv.close()
    evaluator.pool.close()
    return run_dir


def _save_final(model: PPO, evaluator: HeldOutEvalCallback, run_dir: Path, env_id: str) -> None:
    from agents.plots import plot_learning_curves

    if not evaluator.history or evaluator.history[-1]["timesteps"] != model.num_timesteps:
        evaluator.evaluate_now()
    _atomic(run_dir / MODEL_FILE, lambda tmp: model.save(tmp))
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        _atomic(run_dir / VECNORMALIZE_FILE, normalizer.save)
    (run_dir / EVALUATIONS_FILE).write_text(json.dumps(evaluator.history, indent=1))
    plot_learning_curves({run_dir.name: evaluator.history}, run_dir / LEARNING_CURVE_FILE,
                         title=f"PPO on {env_id}")


def load_history(run_dir: Path) -> list[dict[str, Any]]:
    path = Path(run_dir) / EVALUATIONS_FILE
    return json.loads(path.read_text()) if path.is_file() else []
