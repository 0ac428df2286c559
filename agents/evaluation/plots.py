"""Figures: learning curve, policy map against the optimum, one episode's trace; the
leaderboard's rliable figures (aggregates, performance profiles, probability of
improvement, sample-efficiency curves) and its capability profile.

Units in figures: slope in degrees, T_D in kN and % of the vehicle weight W, H in cm.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from agents.evaluation.policy_map import Acceptance, PolicyMap  # noqa: E402
from agents.evaluation.rollouts import Episode  # noqa: E402


def plot_learning_curves(histories: dict[str, list[dict[str, Any]]], path: Path,
                         title: str = "PPO") -> Path:
    """Held-out normalised score (or mean return) against timesteps, one line per run."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    key = "mean_return"
    for label, history in histories.items():
        if not history:
            continue
        key = "normalized_score" if "normalized_score" in history[0] else "mean_return"
        x = [h["timesteps"] for h in history]
        y = [h.get(key, np.nan) for h in history]
        ax.plot(x, y, marker="o", ms=3, label=label)
    if key == "normalized_score":
        ax.axhline(1.0, color="k", lw=0.8, ls="--", label="greedy oracle (1)")
        ax.axhline(0.0, color="grey", lw=0.8, ls=":", label="untuned (0)")
        ax.axhline(0.95, color="tab:red", lw=0.6, ls="-.", label="target 0.95")
        ax.set_ylabel("normalised score (held-out episodes)")
    else:
        ax.set_ylabel("mean return (held-out episodes)")
    ax.set_xlabel("timesteps")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_policy_map(pm: PolicyMap, path: Path, title: str = "policy map") -> Path:
    """Settled e, H and T_D shortfall over the (slope, slip) grid, beside e_opt, H_opt, T_D_opt."""
    deg = np.degrees(pm.slopes)

    def half(v):  # pixel edges half a cell outside the grid points, so pixels centre on them
        step = (v[-1] - v[0]) / max(len(v) - 1, 1) / 2 if len(v) > 1 else 0.5
        return v[0] - step, v[-1] + step

    extent = [*half(pm.slips), *half(deg)]
    w = pm.weight
    # the paper's box, widened to whatever the policy or the optimum reached (wide tasks)
    e_lims = (min(-1 / 6, np.nanmin(pm.eccentricity), np.nanmin(pm.e_opt)),
              max(1 / 6, np.nanmax(pm.eccentricity), np.nanmax(pm.e_opt)))
    h_lims = (0.0, max(35.0, np.nanmax(pm.hook_height), np.nanmax(pm.H_opt)))
    panels = [
        (pm.eccentricity, "settled e (-)", "viridis", e_lims),
        (pm.hook_height, "settled H (cm)", "viridis", h_lims),
        (100 * (pm.T_D_opt - pm.tractive_effort) / w, "T_D_opt − T_D (% W)", "magma_r", None),
        (pm.e_opt, "e_opt (-)", "viridis", e_lims),
        (pm.H_opt, "H_opt (cm)", "viridis", h_lims),
        (100 * pm.T_D_opt / w, "T_D_opt (% W)", "coolwarm", None),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.6), constrained_layout=True)
    for ax, (data, label, cmap, lims) in zip(axes.ravel(), panels, strict=True):
        kw = {} if lims is None else {"vmin": lims[0], "vmax": lims[1]}
        if label.startswith("T_D_opt (%"):
            m = np.nanmax(np.abs(data)) or 1.0
            kw = {"vmin": -m, "vmax": m}
        im = ax.imshow(data, origin="lower", aspect="auto", extent=extent, cmap=cmap,
                       interpolation="nearest", **kw)
        if np.nanmin(pm.T_D_opt) < 0 < np.nanmax(pm.T_D_opt):
            ax.contour(pm.slips, deg, pm.T_D_opt, levels=[0.0], colors="w", linewidths=1.2)
        ax.set_title(label)
        ax.set_xlabel("slip ratio i (-)")
        ax.set_ylabel("slope β (deg)")
        fig.colorbar(im, ax=ax, shrink=0.85)
    d = Acceptance().judge(pm)
    judged = ("T_D judged only: the optimum is a line" if d["optimum_is_line"] else
              f"e judged at {d['e_judged_points']}, H at {d['H_judged_points']} of "
              f"{d['grid_points']} cells")
    fig.suptitle(
        f"{title}: max |T_D gap| {100 * d['max_td_gap_frac_W']:.3f} % W "
        f"({d['max_td_gap_over_tolerance']:.2f} × its tolerance), max |e − e_opt| "
        f"{d['max_e_dev']:.4f}, max |H − H_opt| {d['max_H_dev_cm']:.2f} cm where judged\n"
        f"({judged}; white line: T_D_opt = 0)", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_episode_trace(episodes: dict[str, Episode], path: Path, weight: float,
                       title: str = "episode trace") -> Path:
    """Slope, slip, e, H and T_D against T_D_opt over one episode, for each agent given."""
    first = next(iter(episodes.values()))
    fig, axes = plt.subplots(5, 1, figsize=(9.5, 10), sharex=True, constrained_layout=True)
    t = np.arange(first.length)
    axes[0].plot(t, np.degrees(first.info["slope"]), "k", label="terrain slope β")
    axes[0].plot(t, np.degrees(first.observations[:, 0]), color="grey", lw=0.7,
                 label="measured (clinometer)")
    axes[0].set_ylabel("slope (deg)")
    axes[1].plot(t, first.info["slip_ratio"], "k", label="slip ratio i")
    axes[1].plot(t, first.observations[:, 1], color="grey", lw=0.7, label="measured")
    axes[1].set_ylabel("slip (-)")
    # a slip constant through the episode (slip_mode="constant") would otherwise be drawn
    # on an axis 1e-10 wide, its float32 reading apart from the float64 slip
    slips = np.concatenate([first.info["slip_ratio"], first.observations[:, 1]])
    middle, half = 0.5 * (slips.min() + slips.max()), 0.5 * (slips.max() - slips.min())
    axes[1].set_ylim(middle - max(half, 0.05) * 1.05, middle + max(half, 0.05) * 1.05)
    axes[1].ticklabel_format(axis="y", useOffset=False)
    axes[2].plot(t, first.info["e_opt"], "k--", lw=1.5, label="e_opt")
    axes[3].plot(t, first.info["H_opt"], "k--", lw=1.5, label="H_opt")
    axes[4].plot(t, first.info["T_D_opt"] / 1000, "k--", lw=1.5, label="T_D_opt")
    for name, ep in episodes.items():
        tt = np.arange(ep.length)
        axes[2].plot(tt, ep.info["eccentricity"], label=name)
        axes[3].plot(tt, ep.info["hook_height"], label=name)
        axes[4].plot(tt, ep.info["tractive_effort"] / 1000, label=name)
    axes[2].set_ylabel("eccentricity e (-)")
    axes[3].set_ylabel("hook height H (cm)")
    axes[4].set_ylabel("T_D (kN)")
    axes[4].set_xlabel("step")
    sec = axes[4].secondary_yaxis("right", functions=(lambda k: 100 * k * 1000 / weight,
                                                      lambda p: p * weight / 100 / 1000))
    sec.set_ylabel("% W")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.08, 0.5), framealpha=0.8)
    fig.suptitle(f"{title} (seed {first.seed})")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


# ---------------------------------------------------------------------------- rliable figures
_AGG_METRICS = (("iqm", "IQM"), ("mean", "Mean"), ("optimality_gap", "Optimality gap"))


def _bounds(point: float, ci: list[float] | None) -> tuple[float, float]:
    """An interval, or the point where none was computed (fewer than 3 runs)."""
    return (point, point) if ci is None else (ci[0], ci[1])


def _interval_arrays(aggs: dict[str, dict[str, Any]]):
    points = {k: np.array([a[m] for m, _ in _AGG_METRICS]) for k, a in aggs.items()}
    cis = {k: np.array([_bounds(a[m], a[f"{m}_ci95"]) for m, _ in _AGG_METRICS]).T
           for k, a in aggs.items()}
    return points, cis


_NO_INTERVAL_NOTE = "no interval where fewer than 3 runs"


def plot_aggregates(aggregates: dict[str, dict[str, dict[str, Any]]], folder: Path
                    ) -> list[Path]:
    """rliable's interval-estimate plots of IQM, mean and optimality gap (95 % stratified
    bootstrap CIs): ``aggregates_normalized_score.png`` for every row and
    ``aggregates_gain_over_paper_rule.png`` for the rows near the optimum (untuned and random
    lie far off that scale)."""
    from rliable import plot_utils

    names = [m for _, m in _AGG_METRICS]
    paths = []
    for key, label, drop in (("normalized_score", "normalised score (untuned 0, the bound 1)", ()),
                             ("gain_over_paper_rule", "gain over the paper's rule (paper's rule "
                              "0, the bound 1)", ("untuned", "random"))):
        aggs = {k: v for k, v in aggregates[key].items() if k not in drop}
        if not aggs:
            continue
        points, cis = _interval_arrays(aggs)
        if any(a[f"{m}_ci95"] is None for a in aggs.values() for m, _ in _AGG_METRICS):
            label += f" — {_NO_INTERVAL_NOTE}"
        fig, _ = plot_utils.plot_interval_estimates(
            points, cis, metric_names=names, algorithms=list(aggs), xlabel=label,
            xlabel_y_coordinate=-0.3 if len(aggs) < 4 else -0.16, row_height=0.6,
            subfigure_width=4.2, wspace=0.25)
        path = Path(folder) / f"aggregates_{key}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        paths.append(path)
    return paths


def plot_performance_profiles(profiles: dict[str, Any], path: Path) -> Path:
    """rliable's performance profiles: the fraction of (run, task-block) scores above τ."""
    from rliable import plot_utils

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4), constrained_layout=True)
    tau = np.asarray(profiles["tau"])
    for ax, (lo, hi), title in ((axes[0], (tau[0], tau[-1]), "whole range"),
                                (axes[1], (0.8, tau[-1]), "near the optimum")):
        keep = (tau >= lo - 1e-12) & (tau <= hi + 1e-12)
        plot_utils.plot_performance_profiles(
            {k: np.asarray(v)[keep] for k, v in profiles["profiles"].items()}, tau[keep],
            performance_profile_cis={k: np.asarray(v)[:, keep]
                                     for k, v in profiles["cis"].items()}, ax=ax,
            xlabel=r"normalised score $\tau$ (untuned 0, the bound 1)",
            ylabel=r"fraction of runs × blocks with score $> \tau$", labelsize="large",
            ticklabelsize="large")
        ax.set_title(f"Performance profiles, {title} (95 % stratified-bootstrap bands)",
                     fontsize=10)
    axes[0].legend(loc="lower left", fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_poi(poi: dict[str, dict[str, Any]], path: Path) -> Path:
    """rliable's probability-of-improvement plot, P(X > Y) with 95 % CIs (a point where
    none was computed), one row per pair."""
    from rliable import plot_utils

    points = {k: v["probability"] for k, v in poi.items()}
    cis = {k: np.array(_bounds(v["probability"], v["ci95"])) for k, v in poi.items()}
    fig, ax = plt.subplots(figsize=(5.5, 0.6 * len(poi) + 1.6), constrained_layout=True)
    plot_utils.plot_probability_of_improvement(points, cis, ax=ax, xticks=[0, 0.25, 0.5, 0.75,
                                                                          1.0])
    missing = any(v["ci95"] is None for v in poi.values())
    # above rliable's "Algorithm X / Y" column headers
    ax.set_title("Probability of improvement, each pair once"
                 + (f"\n({_NO_INTERVAL_NOTE})" if missing else ""), fontsize=11, pad=30)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_sample_efficiency(tables: dict[str, dict[str, Any]], path: Path) -> Path:
    """rliable's sample-efficiency curves, one panel per task: each learner's IQM gain over
    the paper's rule (runs × suite blocks) against env steps (log scale), with its 95 %
    stratified-bootstrap band; the baselines' gains (no training) as grey lines; on a
    constrained task a red cross where a run was over the cost limit at that budget."""
    import seaborn as sns
    from rliable import plot_utils

    names = list(dict.fromkeys(n for t in tables.values() for n in t["rows"]))
    colors = dict(zip(names, sns.color_palette("colorblind", n_colors=len(names)), strict=True))
    n = len(tables)
    cols = min(n, 2)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.2 * cols, 4.6 * rows), squeeze=False,
                             constrained_layout=True)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax, (task, table) in zip(axes.flat, tables.items(), strict=False):
        flagged = False
        for name, row in table["rows"].items():
            ci = np.asarray(row["iqm_ci95"], dtype=np.float64).T  # (2, budgets)
            plot_utils.plot_sample_efficiency_curve(
                np.asarray(row["budgets"]), {name: np.asarray(row["iqm"])}, {name: ci},
                algorithms=[name], colors=colors, ax=ax, xlabel="env steps",
                ylabel="IQM gain over the paper's rule", labelsize="large",
                ticklabelsize="medium")
            if "feasible_runs" in row:
                bad = np.asarray(row["feasible_runs"]) < row["n_runs"]
                if bad.any():
                    ax.plot(np.asarray(row["budgets"])[bad], np.asarray(row["iqm"])[bad], "x",
                            color="red", markersize=11, markeredgewidth=2,
                            label=None if flagged else "a run over the cost limit")
                    flagged = True
        for k, (base, gain) in enumerate((table.get("baselines") or {}).items()):
            ax.axhline(gain, color="0.4", linestyle=("--", ":")[k % 2], linewidth=1,
                       label=f"{base} (no training)")
        ax.axhline(0.0, color="0.7", linewidth=0.8)
        ax.set_xscale("log")
        ax.set_xticks(table["budgets"], [_steps_label(b) for b in table["budgets"]])
        ax.minorticks_off()
        ax.set_title(f"{task}\npaper's rule 0, hindsight bound 1 (95 % CIs)", fontsize=10)
    # one legend for every panel (each panel's own covered its curves): in the grid's first
    # empty cell, else below the panels
    handles: dict[str, Any] = {}
    for ax in axes.flat[:n]:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    if n < rows * cols:
        spare = axes.flat[n]
        spare.set_visible(True)
        spare.axis("off")
        spare.legend(list(handles.values()), list(handles), loc="center", fontsize=11,
                     frameon=False)
    else:
        fig.legend(list(handles.values()), list(handles), loc="outside lower center",
                   ncols=min(len(handles), 4), fontsize=10, frameon=False)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def _steps_label(steps: int) -> str:
    """10 000 -> "10k", 1 000 000 -> "1M"."""
    if steps >= 1_000_000:
        return f"{steps / 1e6:g}M"
    return f"{steps / 1e3:g}k" if steps >= 1_000 else str(steps)


#: The profile's baselines, drawn as markers beside the learners' bars: name -> (marker, colour).
_PROFILE_MARKERS = {"greedy_oracle": ("D", "black"), "fitted_rule": ("X", "0.45")}


def profile_floor(experiments: list[dict[str, Any]]) -> float:
    """The capability profile's axis bottom: 0.1 below the lowest of 0, every learner's
    IQM and every baseline's gain and the low ends of their CIs (so that an interval is
    drawn whole), but never below a gain of −1."""
    values = [0.0]
    for e in experiments:
        for g in e["learners"].values():
            values += [g["iqm"], *(g["iqm_ci95"] or [])[:1]]
        for g in e["baselines"].values():
            if g["gain"] is not None:
                values += [g["gain"], *(g.get("ci95") or [])[:1]]
    return max(-1.0, min(values) - 0.1)


def plot_capability_profile(profile: dict[str, Any], path: Path) -> Path:
    """The capability profile (bsuite's report, as grouped bars): per experiment of
    ``slope_env.EXPERIMENTS`` (and an experiment's control), one bar per algorithm, its IQM
    gain over the paper's rule over runs × suite blocks with its 95 % stratified-bootstrap
    CI; the greedy oracle and the fitted rule as markers with their CIs over the suite's
    episodes; the hindsight bound (1) and the paper's rule (0) as lines. The axis takes in
    every interval (:func:`profile_floor`) but stops at a gain of −1: a bar or marker below
    it is cut there and labelled with its value."""
    import seaborn as sns

    experiments = profile["experiments"]
    algos = profile["algorithms"]
    bases = [b for b in _PROFILE_MARKERS if any(b in e["baselines"] for e in experiments)]
    colors = dict(zip(algos, sns.color_palette("colorblind", n_colors=max(len(algos), 1)),
                      strict=False))
    slots = max(len(algos) + len(bases), 1)
    width = 0.8 / slots
    # a group wide enough for its bars and for its two-line tick label (the env id)
    group_inches = max(2.2, 0.3 * slots)
    # at least as wide as the title and the legend need with one experiment
    fig, ax = plt.subplots(figsize=(max(7.5, 2.8 + group_inches * len(experiments)), 4.6),
                           constrained_layout=True)
    bottom = profile_floor(experiments)
    labelled: set[str] = set()

    def label(name: str) -> str | None:
        if name in labelled:
            return None
        labelled.add(name)
        return name if name in algos else f"{name} (no training)"

    def cut(pos: float, value: float, above: float = 3) -> None:
        ax.annotate(f"{value:.2f}", (pos, bottom), xytext=(0, above),
                    textcoords="offset points", ha="center", va="bottom", fontsize=7,
                    rotation=90)

    def errors(value: float, ci: list[float] | None):
        return None if not ci else [[max(0.0, value - ci[0])], [max(0.0, ci[1] - value)]]

    no_ci = False
    for x, e in enumerate(experiments):
        for k, algo in enumerate(algos):
            g = e["learners"].get(algo)
            if g is None:
                continue
            pos = x - 0.4 + width * (k + 0.5)
            no_ci |= g["iqm_ci95"] is None
            below = g["iqm"] < bottom
            ax.bar(pos, max(g["iqm"], bottom) if below else g["iqm"], width * 0.9,
                   color=colors[algo], label=label(algo),
                   yerr=None if below else errors(g["iqm"], g["iqm_ci95"]), capsize=3)
            if below:
                cut(pos, g["iqm"])
        for k, name in enumerate(bases):
            g = e["baselines"].get(name)
            if g is None or g["gain"] is None:
                continue
            pos = x - 0.4 + width * (len(algos) + k + 0.5)
            marker, color = _PROFILE_MARKERS[name]
            below = g["gain"] < bottom
            ax.errorbar(pos, bottom if below else g["gain"], fmt=marker, color=color,
                        yerr=None if below else errors(g["gain"], g["ci95"]),
                        markersize=7, capsize=3, label=label(name))
            if below:
                cut(pos, g["gain"], above=7)  # above the marker
    ax.axhline(1.0, color="k", linestyle="--", linewidth=1, label="hindsight bound (1)")
    ax.axhline(0.0, color="0.5", linewidth=1, label="paper's rule (0)")
    ax.set_xticks(range(len(experiments)),
                  [f"{e['label']}\n{e['task']}" for e in experiments], fontsize=8)
    ax.set_xlim(-0.5, len(experiments) - 0.5)
    ax.set_ylim(bottom, 1.12)
    ax.set_ylabel("gain over the paper's rule\n(paper's rule 0, hindsight bound 1)")
    title = "Capability profile: IQM over runs × suite blocks, 95 % CIs"
    if no_ci:
        title += f"\n({_NO_INTERVAL_NOTE})"
    left_out = {**(profile.get("missing") or {}), **(profile.get("unscored") or {})}
    if left_out:
        title += "\nnot in the profile: " + ", ".join(left_out)
    ax.set_title(title, fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
