"""Gymnasium registration of the SlopeTraction ids (run by ``import slope_env``).

Imports nothing but Gymnasium (and skips silently if Gymnasium is missing, so that
``slope_env.model`` stays usable without it). A process that has not imported
``slope_env`` (a spawned worker: Ray, TorchRL, ``AsyncVectorEnv(context="spawn")``)
resolves ``"slope_env:SlopeTraction-v0"``: Gymnasium imports the module before the
lookup (Gymnasium 1.4 loads no plugin entry points, so the bare id is unknown there).

A new task is one entry here (its keywords; a new reward/cost rule goes in
``slope_env.envs._core``) plus its ``reward_threshold``; see docs/architecture.md and
the id versioning rule in CHANGELOG.md.
"""

from __future__ import annotations

__all__ = ["ENV_IDS", "REWARD_THRESHOLDS", "register_envs"]

_ENTRY = "slope_env.envs.slope_traction:SlopeTractionEnv"
_VECTOR_ENTRY = "slope_env.envs.vector:SlopeTractionVectorEnv"

#: The experiments' common base: SlopeTractionStable-v1 with the cost limit replaced by a
#: hinge on the front-load deficit.
_HINGED = {"eccentricity_range": (-0.30, 0.30), "hook_height_range": (0.0, 60.0),
           "front_load_fraction": 0.2, "front_load_tolerance": 0.0,
           "front_load_penalty_slope": 1.0, "terminate_on_infeasible": False}
# anticipation v1's actuators and hinge (below), and the terrain map its preview reads
_SLOW = {**_HINGED, "eccentricity_rate": 1.0 / 600.0, "hook_height_rate": 0.5,
         "front_load_penalty_slope": 5.0}
_PREVIEW = {"preview_distances": (50.0, 100.0, 200.0, 400.0), "preview_noise": 0.002}
# anticipation v3's route: the slip constant through an episode (drawn at reset, read by the
# slip meter), terrain knots 100 cm apart, and the map's slopes every 25 cm to 400 cm ahead
_ROUTE_V3 = {"slip_mode": "constant", "terrain_knot_spacing": 100.0}
_PREVIEW_V3 = {"preview_distances": tuple(25.0 * k for k in range(1, 17)),
               "preview_noise": 0.002}

#: id -> constructor keywords.
ENV_IDS: dict[str, dict] = {
    "SlopeTraction-v0": {},
    # Table 2's mechanism range; leaving the safety box is penalised (0.1 per step) and
    # flagged by info["cost"], not terminated.
    "SlopeTractionWide-v0": {"eccentricity_range": (-0.30, 0.30),
                             "hook_height_range": (0.0, 60.0), "safety_penalty": 0.1},
    "SlopeTractionRandomSoil-v0": {"random_soil": True},
    # The constrained task: the wide mechanism range, the paper's safety box
    # replaced by the physical limit W_f >= f W (f = 0.2 =
    # slope_env.model.constrained.DEFAULT_FRONT_LOAD_FRACTION, docs/constrained.md);
    # info["cost"] = 1 where W_f < (f - 0.002) W, at most cost_limit per 200-step episode.
    "SlopeTractionStable-v0": {"eccentricity_range": (-0.30, 0.30),
                               "hook_height_range": (0.0, 60.0), "front_load_fraction": 0.2,
                               "cost_limit": 2.0},
    # v1 of the wide task: outside the safety box a hinge of the distance (W = 5880 N per
    # unit of e, 20 N per cm of H: each steeper than T_D gains there, 2405 N per unit e and
    # 6.7 N/cm at most on the table), so a step 1e-5 outside costs 0.06 N, not 588 N (within
    # the float32 tolerance of a limit the mechanism is still placed on it, at no cost); a
    # step where the vehicle cannot run earns infeasible_reward and the episode goes on
    # (ending it is never a way out of a steep stretch).
    "SlopeTractionWide-v1": {"eccentricity_range": (-0.30, 0.30),
                             "hook_height_range": (0.0, 60.0),
                             "safety_penalty_slope": (5880.0, 20.0),
                             "terminate_on_infeasible": False},
    # v1 of the constrained task: the cost counts at the constraint itself (W_f < f W; a
    # controller's margin is its own), and a step where the vehicle cannot run does not
    # end the episode.
    "SlopeTractionStable-v1": {"eccentricity_range": (-0.30, 0.30),
                               "hook_height_range": (0.0, 60.0), "front_load_fraction": 0.2,
                               "cost_limit": 2.0, "front_load_tolerance": 0.0,
                               "terminate_on_infeasible": False},
    # The experiments (docs/experiments.md): each isolates one capability on the
    # constrained task, its front-load limit priced by a hinge (reward − 1 N per N of W_f
    # below f W; info["cost"] still flags W_f < f W), so the return is the whole score.
    # anticipation: a ballast ten times slower (e at 1/600 per step: G moves 0.083 cm/s)
    # and the terrain map's slopes 50, 100, 200 and 400 cm ahead in the observation.
    "SlopeTractionAnticipation-v0": {**_HINGED, "eccentricity_rate": 1.0 / 600.0,
                                     "preview_distances": (50.0, 100.0, 200.0, 400.0),
                                     "preview_noise": 0.002},
    # the anticipation experiment's control: the same task without the terrain map (what
    # the preview is worth to a learner is the difference of the two)
    "SlopeTractionAnticipationNoMap-v0": {**_HINGED, "eccentricity_rate": 1.0 / 600.0},
    # anticipation v1: the hook slow too (0.5 cm per step, a seventh of its 3.5: H crosses
    # its 60 cm in 120 s) and the hinge five times steeper (5 N of reward per N of W_f short
    # of f W), so a mechanism that follows the slope it stands on can neither catch up with
    # the terrain nor compensate the slow ballast with the hook, and arriving late at the
    # limit costs (docs/experiments.md, "Anticipation": the search that chose them).
    "SlopeTractionAnticipation-v1": {**_SLOW, **_PREVIEW},
    "SlopeTractionAnticipationNoMap-v1": {**_SLOW},
    # anticipation v2: v1 with actions as position targets (action_mode="target": an action
    # names where the mechanism heads at its rates, not the move), so a policy's exploration
    # noise no longer integrates into the position; the same reachable positions, rewards
    # and bound as v1 (docs/experiments.md, "Actions as position targets": PPO learns the
    # slow mechanism about four times faster).
    "SlopeTractionAnticipation-v2": {**_SLOW, **_PREVIEW, "action_mode": "target"},
    "SlopeTractionAnticipationNoMap-v2": {**_SLOW, "action_mode": "target"},
    # anticipation v3: v2 on a route whose future only the map tells (docs/experiments.md,
    # "What the map carries, and anticipation v3"): the slip constant through an episode, so
    # that what is ahead is the terrain alone (on v2 the OU slip's future, which no sensor
    # reads, held most of the headroom under the bound); knots 100 cm apart (the slope
    # changes every ~18 s, faster than the slow ballast can follow it); the map every 25 cm
    # to 400 cm.
    "SlopeTractionAnticipation-v3": {**_SLOW, **_ROUTE_V3, **_PREVIEW_V3,
                                     "action_mode": "target"},
    "SlopeTractionAnticipationNoMap-v3": {**_SLOW, **_ROUTE_V3, "action_mode": "target"},
    # estimation: no slip meter (wheel- and ground-speed readings, 0.2 and 0.5 cm/s of
    # noise) and a clinometer fifteen times noisier (0.03 rad).
    "SlopeTractionEstimation-v0": {**_HINGED, "clinometer_noise": 0.03,
                                   "slip_sensor": "speeds", "wheel_speed_noise": 0.2,
                                   "ground_speed_noise": 0.5},
    # energy: moving the centre of gravity and the hook costs energy, paid out of the
    # drawbar work (reward T_D (1 − i)/W − hinge − E_move/(W s_0)); the ballast on sliding
    # guides (μ_b = 0.15) behind a lead-screw drive of overall efficiency 0.3 (chosen by
    # the search of docs/experiments.md).
    "SlopeTractionEnergy-v0": {**_HINGED, "mechanism_drive": {"ballast_friction": 0.15,
                                                              "efficiency": 0.3}},
    # v1 of energy: the same drive, the ballast and the hook indexed on detents (1/120 of
    # e: G in steps of 0.42 cm; 0.5 cm of H; two and seven per full-rate step). A command
    # of less than half a detent leaves the mechanism where it is, and the hindsight bound
    # is exact (every position the mechanism can take is a node of its search).
    "SlopeTractionEnergy-v1": {**_HINGED, "mechanism_drive": {"ballast_friction": 0.15,
                                                              "efficiency": 0.3},
                               "mechanism_detents": (1.0 / 120.0, 0.5)},
    # generalisation: the random-soil task on a second pool of eight soils (pool seed 1),
    # drawn like the first; learners train on the first (pool seed 0, the training
    # keywords of agents.environments) and are scored on these.
    "SlopeTractionHeldOutSoil-v0": {"random_soil": True, "soil_pool_seed": 1},
}

#: capability -> the id of the experiment that isolates it (docs/experiments.md).
EXPERIMENTS: dict[str, str] = {
    "anticipation": "SlopeTractionAnticipation-v3",
    "estimation": "SlopeTractionEstimation-v0",
    "energy": "SlopeTractionEnergy-v1",
    "generalisation": "SlopeTractionHeldOutSoil-v0",
}

#: id -> ``reward_threshold`` of the spec: the mean episode return of a normalised score
#: of 0.99 (untuned vehicle = 0, oracle = 1) on the seeded 100-episode benchmark suite of
#: ``evaluate.py`` (measured 2026-12-16: oracle 3.006 / untuned -8.013 on the default and
#: the wide task, 4.296 / -7.285 with randomised soil). The paper's rule stays below it
#: (2.437, 3.820); the PPO of docs/results.md reaches it. SlopeTractionStable-v0: oracle 6.931 /
#: untuned -8.013 (its threshold 6.78); the paper's rule 2.437, the front-load tracker
#: 6.775 (0.9896) stay below it.
REWARD_THRESHOLDS: dict[str, float] = {
    "SlopeTraction-v0": 2.90,
    "SlopeTractionWide-v0": 2.90,
    "SlopeTractionRandomSoil-v0": 4.18,
    "SlopeTractionStable-v0": 6.78,
    # v1: 0.99 of the way from the untuned vehicle to the hindsight bound (the best return any
    # controller can reach, slope_env.hindsight; its lower value 303.215 and 713.071 in sum,
    # measured 2026-12-20 by benchmarks/bench_bound.py); the greedy oracle stays below it on both.
    "SlopeTractionWide-v1": 2.92,
    "SlopeTractionStable-v1": 6.98,
    # the sequential experiments: 0.99 of the way from the untuned vehicle (-8.013) to the hindsight
    # search's replayed lower value on the 100-episode suite (2.657 and 7.096 mean
    # returns, benchmarks/bench_bound.py, measured 2026-12-20; docs/bound.md), rounded down
    "SlopeTractionAnticipation-v0": 2.55,
    "SlopeTractionEstimation-v0": 6.94,
    "SlopeTractionAnticipationNoMap-v0": 2.55,  # the same episodes and rewards as with it
    # anticipation v1: the same rule (untuned -8.0133, the search's replayed lower value
    # 2.1721 mean returns on the 100-episode suite: slope_env.hindsight.suite_bound, as
    # evaluate.py computes it, 2026-12-21); the greedy oracle (1.597) and reachable_greedy
    # (1.808) stay below it
    "SlopeTractionAnticipation-v1": 2.07,
    "SlopeTractionAnticipationNoMap-v1": 2.07,
    # v2: v1's episodes, rewards and bound (only what an action names differs)
    "SlopeTractionAnticipation-v2": 2.07,
    "SlopeTractionAnticipationNoMap-v2": 2.07,
    # anticipation v3: 0.99 of the way from the untuned vehicle (-9.0030 mean return) to the
    # search's replayed lower value (0.6194: slope_env.hindsight.suite_bound on the
    # 100-episode suite, 2026-12-22), rounded down; its control has the same episodes
    "SlopeTractionAnticipation-v3": 0.52,
    "SlopeTractionAnticipationNoMap-v3": 0.52,
    # energy: 0.99 of the way from the untuned vehicle (-6.418: its reward carries the
    # (1 − i) of the drawbar work) to the replayed lower value (4.7096 mean return; python
    # -m agents.evaluation.experiment_search --episodes 100 --candidates energy, measured
    # 2026-12-20); the greedy oracle (4.159) and its dead-band variant (4.465) stay below.
    "SlopeTractionEnergy-v0": 4.60,
    # energy on detents: 0.99 of the way from the untuned vehicle (-6.418) to the exact bound
    # (4.6588 mean return; python -m agents.evaluation.experiment_search --episodes 100
    # --candidates energy_detents, measured 2026-12-21), rounded down; the greedy oracle
    # (4.042) and its dead-band variant (4.391) stay below.
    "SlopeTractionEnergy-v1": 4.54,
    # generalisation: 0.99 of the way to the hindsight bound on its held-out soils (lower
    # 3.0266, upper 3.0269, untuned -8.054 mean returns, benchmarks/bench_bound.py, 2026-12-20)
    "SlopeTractionHeldOutSoil-v0": 2.92,
}


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` (idempotent)."""
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - the model is usable without Gymnasium
        return
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point=_ENTRY, vector_entry_point=_VECTOR_ENTRY,
                           max_episode_steps=200, reward_threshold=REWARD_THRESHOLDS[env_id],
                           kwargs=dict(kwargs))
