"""Figures: learning curve, policy map against the optimum, one episode's trace.

Units in figures: slope in degrees, T_D in kN and % of the vehicle weight W, H in cm.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from agents.evaluation import Episode, PolicyMap  # noqa: E402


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
        ax.axhline(1.0, color="k", lw=0.8, ls="--", label="oracle (1)")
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
    panels = [
        (pm.eccentricity, "settled e (-)", "viridis", (-1 / 6, 1 / 6)),
        (pm.hook_height, "settled H (cm)", "viridis", (0, 35)),
        (100 * (pm.T_D_opt - pm.tractive_effort) / w, "T_D_opt − T_D (% W)", "magma_r", None),
        (pm.e_opt, "e_opt (-)", "viridis", (-1 / 6, 1 / 6)),
        (pm.H_opt, "H_opt (cm)", "viridis", (0, 35)),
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
    d = pm.deviations()
    fig.suptitle(
        f"{title}: max |T_D gap| {100 * d['max_td_gap_frac_W']:.3f} % W, max |e − e_opt| "
        f"{d['max_e_dev']:.4f}, max |H − H_opt| {d['max_H_dev_cm']:.2f} cm "
        f"(e, H judged where |T_D_opt| > 1 % W; white line: T_D_opt = 0)", fontsize=10)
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
