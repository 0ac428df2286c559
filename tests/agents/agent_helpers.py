"""Helpers shared by the agents tests (importable: ``from agent_helpers import ...``; a
module of its own so that it never clashes with another folder's ``conftest``)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback

PENDULUM_YAML = """\
Pendulum-v1:
  n_envs: 4
  n_timesteps: 2048
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 2
  learning_rate: lin_1e-3
  policy_kwargs: "dict(net_arch=[32, 32])"
"""


def pendulum_config(output: Path, hyperparams: Path, **kw):
    from agents.training.train_config import TrainConfig

    defaults = dict(env_id="Pendulum-v1", output_dir=output, hyperparams_file=hyperparams,
                    eval_freq=1024, n_eval_episodes=2, checkpoint_freq=1024,
                    progress_bar=False, tensorboard=False)
    defaults.update(kw)
    return TrainConfig(**defaults)


def policy_parameters(run_dir: Path, algo_class: str | None = None) -> dict:
    """The policy's parameters of ``run_dir/model.zip``, loaded as data with the run's
    config.yml (``algo_class``: the class name the loader must have rebuilt)."""
    from agents.runs.loading import load_model
    from agents.runs.run_config import find_run_config, read_run_config

    path = Path(run_dir) / "model.zip"
    model = load_model(path, read_run_config(find_run_config(path)))
    if algo_class is not None:
        assert type(model).__name__ == algo_class
    return {k: v.detach().clone() for k, v in model.policy.state_dict().items()}


def max_difference(a: dict, b: dict) -> float:
    """max |a − b| over every parameter tensor (the key sets must match)."""
    assert a.keys() == b.keys()
    return max(float((a[k] - b[k]).abs().max()) for k in a)


class StopAt(BaseCallback):
    """Stops learning once ``at`` steps are done: a stand-in for a kill or an interruption."""

    def __init__(self, at: int):
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        return self.num_timesteps < self.at


def session_pids(sid: int) -> list[int]:
    """Every live process of session ``sid`` (a ``start_new_session=True`` child's pid)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if os.getsid(int(entry.name)) == sid:
                    pids.append(int(entry.name))
            except (ProcessLookupError, PermissionError):
                pass
    return pids


def kill_session(sid: int, grace_s: float = 30.0) -> None:
    """Wait up to ``grace_s`` for session ``sid`` to end by itself (Ray's workers exit when
    their raylet dies), then SIGKILL whatever of it is left."""
    deadline = time.monotonic() + grace_s
    while session_pids(sid) and time.monotonic() < deadline:
        time.sleep(0.2)
    for pid in session_pids(sid):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
