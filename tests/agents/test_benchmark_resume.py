"""A benchmark trial SIGKILLed mid-training and started again gives the record, and so the
leaderboard, of a trial that ran straight through (the random-soil task: its training
copies' soils are restored mid-episode); a forged ledger record does not show on the
leaderboard."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from agents.sweep.leaderboard import gather, leaderboard_markdown
from agents.sweep.ledger import ledger_path, pending_trials, read_ledger
from agents.sweep.matrix import Matrix
from agents.sweep.trials import run_trial

ROOT = Path(__file__).resolve().parents[2]
TASK = "SlopeTractionRandomSoil-v0"
#: 4 copies x 64 steps a rollout (the task's Zoo entry), checkpoints every 256 steps
MATRIX = Matrix(algorithms=["ppo"], tasks=[TASK], seeds=[0], timesteps={"ppo": 768},
                n_envs={"ppo": 4}, n_episodes=5, n_blocks=5, eval_freq=10**9,
                checkpoint_freq=256, n_eval_episodes=2, quick=True)

#: ``run_trial`` of the learner trial, SIGKILLed by its own training at step 600.
KILLER = """\
import os, signal, sys
sys.path.insert(0, {root!r})
from pathlib import Path
from stable_baselines3.common.callbacks import BaseCallback
import agents.sweep.trials as trials
from agents.sweep.matrix import Matrix

class KillAt(BaseCallback):
    def _on_step(self):
        if self.num_timesteps >= 600:
            os.kill(os.getpid(), signal.SIGKILL)
        return True

original = trials.train
trials.train = lambda cfg, callbacks=None: original(cfg, callbacks=[KillAt()])
matrix = Matrix(**{matrix!r})
trials.run_trial(matrix.trials()[1], matrix, Path({out!r}))
"""

UNTIMED = ("wall_time_s", "train_wall_time_s", "eval_wall_time_s", "run_dir")


def _scores(out: Path) -> dict:
    """The leaderboard's rows and aggregates without wall times."""
    res = gather(MATRIX, out, n_resamples=200)
    rows = {r["agent"]: {k: v for k, v in r.items() if "wall_time" not in k}
            for r in res["tasks"][TASK]}
    for row in rows.values():
        row.get("per_run", {}).pop("train_wall_time_s", None)
    return json.loads(json.dumps({"rows": rows, "aggregates": res["aggregates"]},
                                 default=lambda o: o.tolist()))


def test_a_sigkilled_trial_restarted_scores_as_one_run_straight(tmp_path):
    straight, killed = tmp_path / "a", tmp_path / "b"
    baselines, learner = MATRIX.trials()
    run_trial(baselines, MATRIX, straight)
    killed.mkdir()
    (killed / "trials").mkdir()
    shutil.copy(ledger_path(straight, baselines["key"]), ledger_path(killed, baselines["key"]))
    proc = subprocess.run([sys.executable, "-c", KILLER.format(
        root=str(ROOT), matrix=MATRIX.to_dict(), out=str(killed))],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stdout + proc.stderr
    assert read_ledger(killed, learner["key"]) is None  # killed mid-training
    run_dir = killed / "runs" / "ppo" / TASK / "seed_0"
    assert json.loads((run_dir / "checkpoints" / "latest.json").read_text())["timesteps"] == 512
    resumed = run_trial(learner, MATRIX, killed)
    whole = run_trial(learner, MATRIX, straight)
    for record in (resumed, whole):
        for key in UNTIMED:
            record.pop(key)
    assert resumed == whole
    assert _scores(killed) == _scores(straight)


def test_a_trial_killed_after_its_training_is_scored_not_trained_again(tmp_path):
    """Killed between the end of training and its ledger record: the restart scores the
    finished run (``--resume`` of it has nothing to do) instead of training it again."""
    learner = MATRIX.trials()[1]
    first = run_trial(learner, MATRIX, tmp_path)
    model = Path(first["run_dir"]) / "model.zip"
    written = model.stat().st_mtime_ns
    ledger_path(tmp_path, learner["key"]).unlink()  # as if killed before the record
    again = run_trial(learner, MATRIX, tmp_path)
    assert model.stat().st_mtime_ns == written
    assert again["agents"] == first["agents"]


# ---------------------------------------------------------------------------- forged records
FORGE = Matrix(algorithms=["ppo"], tasks=["SlopeTraction-v0"], seeds=[0],
               timesteps={"ppo": 2048}, n_episodes=5, n_blocks=5)


@pytest.fixture(scope="module")
def baselines_done(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("forge")
    run_trial(FORGE.trials()[0], FORGE, out)
    return out


def _write(out: Path, record: dict) -> None:
    ledger_path(out, record["key"]).write_text(json.dumps(record))


def test_a_forged_learner_record_does_not_show_on_the_leaderboard(baselines_done, tmp_path):
    out = tmp_path / "sweep"
    shutil.copytree(baselines_done, out)
    baselines, learner = FORGE.trials()
    oracle = read_ledger(out, baselines["key"])["agents"]["greedy_oracle"]
    # "done", the oracle's numbers as ppo's, and no model behind them
    _write(out, {**learner, "n_episodes": 5, "status": "done", "agents": {"ppo": oracle}})
    res = gather(FORGE, out, n_resamples=100)
    assert "ppo" not in {r["agent"] for r in res["tasks"]["SlopeTraction-v0"]}
    assert "does not load" in res["rejected_trials"][learner["key"]]
    # a ledger kept without its run folders, vouched for: shown, listed as unchecked
    vouched = gather(FORGE, out, n_resamples=100, trust_ledger=True)
    assert "ppo" in {r["agent"] for r in vouched["tasks"]["SlopeTraction-v0"]}
    assert vouched["unchecked_trials"] == [learner["key"]]
    assert vouched["rejected_trials"] == {}
    # "done" and nothing else: not a finished trial at all (the sweep runs it)
    _write(out, {**learner, "status": "done"})
    assert read_ledger(out, learner["key"], FORGE) is None
    assert [t["key"] for t in pending_trials(FORGE, out)] == [learner["key"]]
    # a record of another suite size, or of other agents
    _write(out, {**learner, "n_episodes": 5, "status": "done", "agents": {"sac": oracle}})
    assert read_ledger(out, learner["key"], FORGE) is None


def test_forged_baseline_numbers_do_not_show_on_the_leaderboard(baselines_done, tmp_path):
    out = tmp_path / "sweep"
    shutil.copytree(baselines_done, out)
    key = FORGE.trials()[0]["key"]
    genuine = gather(FORGE, out, n_resamples=100)
    assert genuine["rejected_trials"] == {}  # the genuine record checks
    assert {r["agent"] for r in genuine["tasks"]["SlopeTraction-v0"]} >= {"paper_rule"}
    record = read_ledger(out, key)
    record["agents"]["paper_rule"]["returns"] = [
        r + 3.0 for r in record["agents"]["paper_rule"]["returns"]]
    _write(out, record)
    res = gather(FORGE, out, n_resamples=100)
    assert res["tasks"]["SlopeTraction-v0"] == []
    assert "paper_rule's suite episode" in res["rejected_trials"][key]
    board = leaderboard_markdown(res, [])
    assert "does not check" in board and key in board


def test_a_record_is_replayed_in_the_pool_the_trial_ran_it_in(tmp_path, monkeypatch):
    """An agent's actions may depend on the batch its observations come in (a float32
    policy's matmul rounds differently by batch size; on a slow mechanism the difference
    grew to 3e-2 of a return, SAC and TD3 on anticipation v3, 2026-12-22, and genuine
    records were rejected): the check replays the episode's whole pool as the trial ran
    it, so a genuine record of such an agent checks, and a forged one still does not."""
    import numpy as np

    import agents.sweep.trials as trials

    class BatchMean:  # each action depends on every observation of its batch
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.tanh(obs[:, :2] - obs[:, :2].mean(axis=0)).astype(np.float32), state

    monkeypatch.setattr(trials, "make_baseline", lambda name, env: BatchMean())
    record = run_trial(FORGE.trials()[0], FORGE, tmp_path)
    returns = record["agents"]["paper_rule"]["returns"]
    assert len(set(returns)) > 1
    for seed in range(3):
        assert trials.replay_problem(record, FORGE, tmp_path,
                                     np.random.default_rng(seed)) is None
    record["agents"]["paper_rule"]["returns"] = [r + 1e-3 for r in returns]
    assert "paper_rule's suite episode" in trials.replay_problem(record, FORGE, tmp_path)
