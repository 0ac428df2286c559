"""Figures of the constrained optimum W_f >= f W (docs/constrained.md).

``python -m slope_env.constrained_figure`` writes

* ``docs/constrained_optimum.png`` — e_opt, H_opt with the ridge, T_D_opt, the paper's
  loss and where the paper's design (1/6, 35 cm) violates the constraint, over
  slope × slip; and the ridge itself in the (e, H) plane at three points;
* ``docs/constrained/td_vs_front_load.png`` — T_D over the whole (e, H) box against W_f:
  one curve per (slope, slip), the reason the ridge is exact.

Forces in kN and slopes in degrees at this edge only; the model works in N, cm, rad.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy.optimize import elementwise

from .atomic import atomic_write
from .model import TractionModel
from .model.constrained import (
    DEFAULT_FRONT_LOAD_FRACTION,
    PAPER_DESIGN,
    constrained_optimum,
    constrained_optimum_grid,
)

__all__ = ["make_figures", "main"]

DEG = 180.0 / math.pi
# three (slope rad, slip) points and the best (e, H) of a 37 × 31 grid there
# (docs/constrained.md: grid nodes on the flat ridge, not optima)
GRID_POINTS = ((0.0, 0.08, (0.267, 20.0)), (5 / DEG, 0.20, (0.250, 12.0)),
                (10 / DEG, 0.20, (0.267, 50.0)))


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path, plt) -> Path:
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110))
    plt.close(fig)
    return path


def _ridge_line(model, slope, slip, f, hooks):
    """e on W_f = f W at each hook height (NaN where the line leaves the box)."""
    W = model.vehicle.weight
    lo, hi = 0.0, model.vehicle.eccentricity_range[1]  # e < 0 leaves steady states at high H

    def gap(e, h):
        return model.solve(slope, e, h, slip, on_infeasible="flag").front_load / W - f

    res = elementwise.find_root(gap, (np.full(hooks.shape, lo), np.full(hooks.shape, hi)),
                                args=(hooks,), tolerances={"xatol": 1e-10})
    return np.where(res.success, res.x, np.nan)


def make_figures(out_dir: Path = Path("docs"), model: TractionModel | None = None,
                 f: float = DEFAULT_FRONT_LOAD_FRACTION, n_slope: int = 21,
                 n_slip: int = 22) -> list[Path]:
    """Write the two figures under ``out_dir``; returns their paths."""
    plt = _plt()
    from matplotlib.colors import TwoSlopeNorm

    model = TractionModel() if model is None else model
    W = model.vehicle.weight
    slopes = np.linspace(0.0, math.pi / 18.0, n_slope)
    slips = np.linspace(0.05, 0.40, n_slip)
    opt = constrained_optimum_grid(model, slopes, slips, f)
    bg, sg = np.meshgrid(slopes, slips, indexing="ij")
    paper = model.solve(bg, *PAPER_DESIGN, sg, on_infeasible="flag")
    x, y = slips * 100, slopes * DEG          # slip %, slope °: imshow extent
    ext = (x[0], x[-1], y[0], y[-1])

    fig, axes = plt.subplots(2, 3, figsize=(15, 8.6))

    def panel(ax, z, title, cmap, label, fmt="%.3f", levels=8, norm=None):
        im = ax.imshow(z, origin="lower", aspect="auto", extent=ext, cmap=cmap, norm=norm)
        cs = ax.contour(x, y, z, levels=levels, colors="k", linewidths=0.5)
        ax.clabel(cs, fontsize=7, fmt=fmt)
        fig.colorbar(im, ax=ax, label=label)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("rear slip ratio i_rd (%)")
        ax.set_ylabel("slope β (°)")
        return ax

    panel(axes[0, 0], opt.eccentricity,
          f"e_opt under W_f ≥ {f:g} W (span {np.ptp(opt.eccentricity):.3f})",
          "viridis", "e_opt (-)")
    ax = panel(axes[0, 1], opt.ridge_hook_height_max,
               "H_opt = 0 cm everywhere (lowest hook on the ridge);\n"
               "colour: highest H still on the ridge (within 0.1 % W)",
               "magma", "top of the ridge (cm)", fmt="%.0f", levels=[10, 20, 30, 40, 50])
    panel(axes[0, 2], opt.tractive_effort / 1e3, "T_D_opt under the constraint",
          "RdYlGn", "T_D_opt (kN)", fmt="%.2f", levels=[-0.6, -0.4, -0.2, 0.0, 0.2, 0.4],
          norm=TwoSlopeNorm(0.0))
    loss = opt.tractive_effort - paper.tractive_effort
    panel(axes[1, 0], loss, "T_D_opt − T_D at the paper's (1/6, 35 cm)", "Blues",
          "loss (N)", fmt="%.0f", levels=[50, 100, 150, 200, 250])
    ax = panel(axes[1, 1], paper.front_load / W,
               f"W_f / W at the paper's (1/6, 35 cm): ≥ {np.nanmin(paper.front_load) / W:.3f};"
               f"\nviolates f = {f:g} nowhere; hatched: violates f = 0.25",
               "cividis", "W_f / W (-)", fmt="%.2f", levels=[0.25, 0.27, 0.29, 0.31, 0.33])
    viol = (paper.front_load < 0.25 * W).astype(float)
    if viol.any():
        ax.contourf(x, y, viol, levels=[0.5, 1.5], colors="none", hatches=["xxx"])
        ax.contour(x, y, viol, levels=[0.5], colors="r", linewidths=1.5)

    # the ridge in the (e, H) plane
    ax = axes[1, 2]
    hooks = np.linspace(0.0, 60.0, 61)
    for c, (b, s, grid_pt) in zip(("C0", "C1", "C2"), GRID_POINTS, strict=True):
        e_line = _ridge_line(model, b, s, f, hooks)
        o = constrained_optimum(model, b, s, f)
        ax.plot(e_line, hooks, c, label=f"β = {b * DEG:.0f}°, i = {s:.2f}: "
                f"T_D_opt = {float(o.tractive_effort):.0f} N")
        ax.plot(*grid_pt, "x", color=c, ms=8)
        ax.plot(float(o.eccentricity), float(o.hook_height), "o", color=c, ms=7)
    ax.plot(*PAPER_DESIGN, "k*", ms=12, label="paper (1/6, 35 cm)")
    ax.plot([], [], "kx", label="the issue's 37 × 31 grid 'optimum'")
    ax.plot([], [], "ko", label="e_opt, H_opt (lowest hook)")
    ax.set_xlim(0.15, model.vehicle.eccentricity_range[1] + 0.005)
    ax.set_ylim(*model.vehicle.hook_height_range)
    ax.set_xlabel("eccentricity e (-)")
    ax.set_ylabel("hook height H (cm)")
    ax.set_title(f"the ridge W_f = {f:g} W: T_D constant along each line\n"
                 "(spread < 1e-6 N); e_opt, H_opt are any point of it", fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    paths = [_save(fig, Path(out_dir) / "constrained_optimum.png", plt)]

    # T_D against W_f over the whole box
    fig, ax = plt.subplots(figsize=(7, 4.6))
    e = np.linspace(*model.vehicle.eccentricity_range, 37)[:, None]
    h = np.linspace(*model.vehicle.hook_height_range, 31)[None, :]
    for c, (b, s, _) in zip(("C0", "C1", "C2"), GRID_POINTS, strict=True):
        st = model.solve(b, e, h, s, on_infeasible="flag")
        ok = st.feasible
        ax.scatter(st.front_load[ok] / W, st.tractive_effort[ok], s=3, color=c,
                   label=f"β = {b * DEG:.0f}°, i = {s:.2f}: {ok.sum()} (e, H) of 37 × 31")
    ax.axvline(f, color="k", ls="--", lw=1)
    ax.text(f + 0.005, ax.get_ylim()[0] * 0.9, f"f = {f:g}", fontsize=8)
    ax.set_xlabel("front axle load W_f / W (-)")
    ax.set_ylabel("T_D (N)")
    ax.set_title("T_D depends on (e, H) only through W_f (eq 7 → W_f; eqs 3–5, 8–18)",
                 fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(_save(fig, Path(out_dir) / "constrained" / "td_vs_front_load.png", plt))
    return paths


def main(argv=None) -> None:
    p = argparse.ArgumentParser(prog="python -m slope_env.constrained_figure",
                                description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs"))
    p.add_argument("--front-load-fraction", type=float, default=DEFAULT_FRONT_LOAD_FRACTION)
    args = p.parse_args(argv)
    for path in make_figures(args.out, f=args.front_load_fraction):
        print(path)


if __name__ == "__main__":
    main()
