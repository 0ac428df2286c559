"""``train.py`` SIGKILLed mid-run and rerun with ``--resume`` ends bit for bit where an
uninterrupted ``train.py`` ends, on ids that between them use every keyword of every id
``slope_env`` registers (each keyword brings its own state: a noise stream, a soil pool,
a mechanism, a wrapper), the default task among them.

The killed process is a real ``train.py`` (its ``main``) that SIGKILLs itself at a chosen
step, mid-rollout and mid-episode (no exit path, no ``finally`` runs): the kill lands at
the same point on every run, which a kill from outside could not promise on a run this short.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from agent_helpers import policy_parameters

import train as train_cli
from agents.sweep.matrix import registered_tasks
from slope_env.envs.registration import ENV_IDS

ROOT = Path(__file__).resolve().parents[2]

#: 4 copies x 32 steps a rollout, 768 steps: a checkpoint at 256 and 512, the kill at 600.
BUDGET, KILL_AT = 768, 600
HYPERPARAMS = {
    "n_envs": 4, "n_timesteps": BUDGET, "policy": "MlpPolicy",
    "normalize": "dict(norm_obs=True, norm_reward=True)", "n_steps": 32, "batch_size": 64,
    "n_epochs": 2, "gamma": 0.2, "learning_rate": "lin_1e-3",
    "policy_kwargs": "dict(net_arch=dict(pi=[16], vf=[16]))",
}

#: ``train.py``'s ``main`` with a callback that SIGKILLs the process at step ``argv[1]``.
KILLER = """\
import os, signal, sys
sys.path.insert(0, {root!r})
from stable_baselines3.common.callbacks import BaseCallback
import agents.training.trainer as trainer
import train

class KillAt(BaseCallback):
    def _on_step(self):
        if self.num_timesteps >= {at}:
            os.kill(os.getpid(), signal.SIGKILL)
        return True

original = trainer.train
train.train = lambda cfg, callbacks=None: original(cfg, callbacks=[KillAt()])
raise SystemExit(train.main(sys.argv[1:]))
"""


def _train_cmd(env_id: str, out: Path, hp: Path) -> list[str]:
    return ["--env", env_id, "--output", str(out), "--hyperparams", str(hp),
            "--eval-freq", "512", "--eval-episodes", "2", "--checkpoint-freq", "256",
            "--no-progress", "--no-tensorboard"]


def run_killed_and_straight(env_id: str, tmp: Path) -> tuple[Path, Path]:
    """(uninterrupted run, killed-and-resumed run) of ``train.py`` on ``env_id``."""
    hp = tmp / "ppo.yml"
    hp.write_text(yaml.safe_dump({env_id: HYPERPARAMS}))
    killed = subprocess.run(
        [sys.executable, "-c", KILLER.format(root=str(ROOT), at=KILL_AT),
         *_train_cmd(env_id, tmp / "b", hp)],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert killed.returncode == -signal.SIGKILL, killed.stdout + killed.stderr
    run_b = tmp / "b" / "ppo" / env_id / "seed_0"
    assert not (run_b / "model.zip").exists()
    assert json.loads((run_b / "checkpoints" / "latest.json").read_text())["timesteps"] == 512
    resumed = subprocess.run([sys.executable, "train.py", *_train_cmd(env_id, tmp / "b", hp),
                              "--resume"], cwd=ROOT, capture_output=True, text=True,
                             timeout=300)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert train_cli.main(_train_cmd(env_id, tmp / "a", hp)) == 0  # in this process
    return tmp / "a" / "ppo" / env_id / "seed_0", run_b


def assert_same_run(a: Path, b: Path) -> None:
    """The final model, statistics and held-out evaluations of two runs agree bit for bit."""
    pa, pb = policy_parameters(a), policy_parameters(b)
    assert pa.keys() == pb.keys()
    for key in pa:
        assert torch.equal(pa[key], pb[key]), key
    assert json.loads((a / "vecnormalize.json").read_text()) == json.loads(
        (b / "vecnormalize.json").read_text())
    evaluations = [json.loads((r / "evaluations.json").read_text()) for r in (a, b)]
    for entries in evaluations:
        for entry in entries:
            entry.pop("wall_time_s")  # when it ran
    assert evaluations[0] == evaluations[1]
    state = [np.load(r / "checkpoints" / f"ckpt_{BUDGET}_state.npz") for r in (a, b)]
    assert state[0].files == state[1].files
    for key in state[0].files:
        if key != "meta":
            np.testing.assert_array_equal(state[0][key], state[1][key], err_msg=key)
    assert _untimed(state[0]["meta"]) == _untimed(state[1]["meta"])


def _untimed(meta: np.ndarray) -> dict:
    """A state file's metadata without its clock readings (VecMonitor's start, the
    episodes' ``t``)."""
    out = json.loads(str(meta))
    for key in [k for k in out["env_values"] if k.endswith(":t_start")]:
        del out["env_values"][key]
    for info in out["ep_info_buffer"]:
        info.pop("t")
    return out


def covering_ids() -> list[str]:
    """The default task and, taken greedily (most keywords first), the registered ids that
    add a keyword none before them used: together they use every keyword of every id."""
    chosen, seen = ["SlopeTraction-v0"], set()
    for env_id in sorted(ENV_IDS, key=lambda i: (-len(ENV_IDS[i]), i)):
        if set(ENV_IDS[env_id]) - seen:
            chosen.append(env_id)
            seen |= set(ENV_IDS[env_id])
    return chosen


def test_the_killed_ids_cover_every_registered_keyword():
    assert set(ENV_IDS) == set(registered_tasks())
    used = set().union(*(set(ENV_IDS[i]) for i in covering_ids()))
    assert used == set().union(*(set(k) for k in ENV_IDS.values()))
    assert len(covering_ids()) < len(ENV_IDS)


@pytest.mark.parametrize("env_id", covering_ids())
def test_a_sigkilled_train_py_resumes_bit_for_bit(env_id, tmp_path):
    assert_same_run(*run_killed_and_straight(env_id, tmp_path))
