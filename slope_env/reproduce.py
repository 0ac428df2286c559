"""Reproduce the paper's Figures 3–10 and check its claims P1–P9.

    python -m slope_env.reproduce --out docs/reproduction

writes ``fig03.png`` … ``fig10.png`` (the quantities, axes and curve families of the
paper's captions; calibrated default solid, uncalibrated literal variant dashed),
``claims.json`` (a list of objects with at least ``id``, ``paper``, ``model``,
``tolerance``, ``ok``) and ``claims.md`` (the same as a table, the P3/P7 consistency
analysis, and which claims pull against each other in the option space).
Every number is computed here from the model; nothing is typed in.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from .model import LITERAL, TractionModel, max_tractive_effort
from .model.calibration import KNOB_BOUNDS, misses
from .model.claims import PI18, PI36, evaluate_claims

__all__ = ["make_figures", "claims_report", "main"]

KN = 1e-3  # N → kN, at the edge


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _variants():
    return {"calibrated": TractionModel(), "literal": TractionModel(options=LITERAL)}


def make_figures(out: Path, models: dict[str, TractionModel]) -> list[Path]:
    """Figures 3–10 of the paper as PNGs in ``out``; returns the paths."""
    plt = _plt()
    styles = {"calibrated": "-", "literal": "--"}
    slips = np.linspace(0.02, 0.8, 40)
    paths = []

    def save(fig, name):
        fig.tight_layout()
        p = out / name
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

    def legend_variants(ax):
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], color="k", ls=styles[k], label=k) for k in models]
        return ax.legend(handles=handles, loc="lower left", fontsize=8, title="model")

    # Fig. 3: Q_rd/R_r and T_D against i_rd (β = π/36, H = 35 cm, e = 1/6)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for name, m in models.items():
        s = m.solve(PI36, 1 / 6, 35.0, slips, on_infeasible="flag")
        ax.plot(slips * 100, s.driving_force * KN, "C0" + styles[name])
        ax.plot(slips * 100, s.tractive_effort * KN, "C3" + styles[name])
    ax.plot([], [], "C0", label="$Q_{rd}/R_r$")
    ax.plot([], [], "C3", label="$T_D$")
    ax.axhline(0.145, color="k", ls=":", lw=1, label="paper: $T_{Dmax}$ = 0.145 kN")
    ax.axhline(0, color="0.6", lw=0.8)
    first = ax.legend(loc="upper right", fontsize=8)
    legend_variants(ax)
    ax.add_artist(first)
    ax.set(xlabel="slip ratio $i_{rd}$ (%)", ylabel="force (kN)",
           title="Fig. 3  $Q_{rd}/R_r$ and $T_D$ vs slip ($\\beta=\\pi/36$, H = 35 cm, e = 1/6)")
    save(fig, "fig03.png")

    # Fig. 4: sinkages s_f, s_r, s against i_rd
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for name, m in models.items():
        s = m.solve(PI36, 1 / 6, 35.0, slips, on_infeasible="flag")
        ax.plot(slips * 100, s.front_sinkage, "C2" + styles[name])
        ax.plot(slips * 100, s.rear_sinkage, "C1" + styles[name])
        ax.plot(slips * 100, s.vehicle_sinkage, "C4" + styles[name])
    for c, lab in (("C2", "$s_f$ front"), ("C1", "$s_r$ rear"), ("C4", "$s$ vehicle (at G)")):
        ax.plot([], [], c, label=lab)
    first = ax.legend(loc="upper left", fontsize=8)
    legend_variants(ax).set_loc("lower right")
    ax.add_artist(first)
    ax.set(xlabel="slip ratio $i_{rd}$ (%)", ylabel="sinkage (cm)",
           title="Fig. 4  sinkages vs slip ($\\beta=\\pi/36$, H = 35 cm, e = 1/6)")
    save(fig, "fig04.png")

    # Fig. 5: T_D(i) for e = −0.15 … 0.15 (β = π/36, H = 35 cm)
    es = np.array([-0.15, -0.10, -0.05, 0.0, 0.05, 0.10, 0.15])
    fig, ax = plt.subplots(figsize=(6, 4.2))
    cmap = plt.get_cmap("viridis")
    for name, m in models.items():
        s = m.solve(PI36, es[:, None], 35.0, slips[None, :], on_infeasible="flag")
        for k, e in enumerate(es):
            ax.plot(slips * 100, s.tractive_effort[k] * KN, styles[name],
                    color=cmap(k / (es.size - 1)), label=f"e = {e:+.2f}" if name ==
                    "calibrated" else None)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.legend(fontsize=7, ncol=2, loc="lower left")
    ax.set(xlabel="slip ratio $i_{rd}$ (%)", ylabel="$T_D$ (kN)",
           title="Fig. 5  $T_D$ vs slip for e ($\\beta=\\pi/36$, H = 35 cm; literal dashed)")
    save(fig, "fig05.png")

    # Fig. 6: T_Dmax and T_rd vs e (β = π/36, H = 35 cm); Fig. 7: vs H (e = 1/6)
    e_grid = np.linspace(-0.3, 0.3, 25)
    h_grid = np.linspace(0.0, 60.0, 25)
    for fig_no, xs, xlabel, args, paper_x in (
        (6, e_grid, "eccentricity e", lambda x: (PI36, x, 35.0), 1 / 6),
        (7, h_grid, "application height H (cm)", lambda x: (PI36, 1 / 6, x), 35.0),
    ):
        fig, ax = plt.subplots(figsize=(6, 4.2))
        for name, m in models.items():
            p = max_tractive_effort(m, *args(xs), xtol=1e-3)
            ax.plot(xs, p.tractive_effort * KN, "C3" + styles[name])
            ax.plot(xs, p.rear_thrust * KN, "C0" + styles[name])
        ax.plot([], [], "C3", label="$T_{Dmax}$")
        ax.plot([], [], "C0", label="$T_{rd}$ at the peak")
        ax.plot(paper_x, 0.145, "k*", ms=10, label="paper: 0.145 kN")
        box = (-1 / 6, 1 / 6) if fig_no == 6 else (0.0, 35.0)
        ax.axvspan(*box, color="0.92", zorder=0, label="safety box")
        ax.axhline(0, color="0.6", lw=0.8)
        first = ax.legend(fontsize=8, loc="upper left")
        legend_variants(ax).set_loc("lower right")
        ax.add_artist(first)
        cond = "H = 35 cm" if fig_no == 6 else "e = 1/6"
        ax.set(xlabel=xlabel, ylabel="force (kN)",
               title=f"Fig. {fig_no}  $T_{{Dmax}}$, $T_{{rd}}$ vs {xlabel.split(' (')[0]} "
                     f"($\\beta=\\pi/36$, {cond})")
        save(fig, f"fig{fig_no:02d}.png")

    # Fig. 8: T_D(i) for several β (e = 1/6, H = 15 cm)
    bs = np.array([0.0, np.pi / 72, PI36, np.pi / 24, PI18])
    labels = ["0", "π/72", "π/36", "π/24", "π/18"]
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for name, m in models.items():
        s = m.solve(bs[:, None], 1 / 6, 15.0, slips[None, :], on_infeasible="flag")
        for k in range(bs.size):
            ax.plot(slips * 100, s.tractive_effort[k] * KN, styles[name], color=f"C{k}",
                    label=f"β = {labels[k]}" if name == "calibrated" else None)
    ax.axvspan(15, 20, color="0.9", zorder=0, label="paper: peak at 15–20 %")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.legend(fontsize=7, loc="lower left")
    ax.set(xlabel="slip ratio $i_{rd}$ (%)", ylabel="$T_D$ (kN)",
           title="Fig. 8  $T_D$ vs slip for β (e = 1/6, H = 15 cm; literal dashed)")
    save(fig, "fig08.png")

    # Figs. 9, 10: T_Dmax and T_rd vs β for three e (H = 35) and three H (e = 1/6)
    b_grid = np.linspace(0.0, 0.25, 21)
    for fig_no, family, lab, mk in (
        (9, [-1 / 6, 0.0, 1 / 6], "e", lambda v: (b_grid[None, :], v, 35.0)),
        (10, [0.0, 15.0, 35.0], "H", lambda v: (b_grid[None, :], 1 / 6, v)),
    ):
        fam = np.asarray(family)[:, None]
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
        for name, m in models.items():
            p = max_tractive_effort(m, *mk(fam), xtol=1e-3)
            for k, v in enumerate(family):
                txt = (f"e = {v:+.3f}" if lab == "e" else f"H = {v:g} cm")
                axes[0].plot(b_grid, p.tractive_effort[k] * KN, styles[name], color=f"C{k}",
                             label=txt if name == "calibrated" else None)
                axes[1].plot(b_grid, p.rear_thrust[k] * KN, styles[name], color=f"C{k}")
        for ax, ylab in zip(axes, ("$T_{Dmax}$ (kN)", "$T_{rd}$ at the peak (kN)"),
                            strict=True):
            ax.axhline(0, color="0.6", lw=0.8)
            ax.axvline(PI18, color="0.7", ls=":", lw=1)
            ax.set(xlabel="slope angle β (rad)", ylabel=ylab)
        axes[0].plot(0.146, 0.0, "kx", ms=9, mew=2, label="paper: β_max ≈ 0.146 rad")
        axes[0].plot(PI36, 0.145, "k*", ms=10, label="paper: 0.145 kN")
        axes[0].legend(fontsize=8)
        cond = "H = 35 cm" if lab == "e" else "e = 1/6"
        fig.suptitle(f"Fig. {fig_no}  $T_{{Dmax}}$ and $T_{{rd}}$ vs slope for three {lab} "
                     f"({cond}; literal dashed; dotted: π/18)")
        save(fig, f"fig{fig_no:02d}.png")
    return paths


def _sensitivities(model: TractionModel) -> dict:
    """d(miss)/d(knob) at the calibrated point (forward differences, tolerance units)."""
    base = misses(model)
    out = {}
    for knob in KNOB_BOUNDS:
        v = getattr(model.options, knob)
        h = 0.05 * max(abs(v), 1.0)
        m2 = TractionModel(model.vehicle, model.front_soil, model.rear_soil,
                           dataclasses.replace(model.options, **{knob: v + h}))
        d = misses(m2)
        out[knob] = {k: (d[k] - base[k]) / h for k in ("P3", "P4", "P5", "P6")}
    return {"misses": {k: base[k] for k in ("P3", "P4", "P5", "P6")}, "gradients": out}


def _tensions(sens: dict) -> list[str]:
    """Pairs of P3–P6 whose misses move in opposite directions along some knob."""
    lines = []
    m = sens["misses"]
    for knob, g in sens["gradients"].items():
        # the direction that reduces each claim's |miss|: −sign(miss)·sign(gradient)
        want = {k: -np.sign(m[k]) * np.sign(g[k]) for k in g if abs(m[k]) > 1e-9}
        ups = [k for k, w in want.items() if w > 0]
        downs = [k for k, w in want.items() if w < 0]
        if ups and downs:
            lines.append(f"`{knob}`: raising it helps {', '.join(ups)} and hurts "
                         f"{', '.join(downs)}")
    return lines


def claims_report(out: Path, models: dict[str, TractionModel]) -> list[dict]:
    """claims.json and claims.md in ``out``; returns the claims as dicts."""
    results = {name: evaluate_claims(m) for name, m in models.items()}
    cal, lit = results["calibrated"], results["literal"]
    rows = []
    for c, c_lit in zip(cal, lit, strict=True):
        d = c.to_dict()
        d["model_literal"] = c_lit.to_dict()["model"]
        d["ok_literal"] = bool(c_lit.ok)
        d["details_literal"] = c_lit.to_dict()["details"]
        rows.append(d)
    sens = _sensitivities(models["calibrated"])
    p7 = next(r for r in rows if r["id"] == "P7")["details"]
    opts = dataclasses.asdict(models["calibrated"].options)
    doc = {"claims": rows, "calibrated_options": opts, "sensitivities": sens,
           "tensions": _tensions(sens)}
    (out / "claims.json").write_text(json.dumps(rows, indent=1) + "\n")
    (out / "analysis.json").write_text(json.dumps(
        {k: v for k, v in doc.items() if k != "claims"}, indent=1, default=float) + "\n")

    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, list):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        if isinstance(v, dict):
            return ", ".join(f"{k}: {fmt(x)}" for k, x in v.items())
        return str(v)

    md = ["# Claims of the paper against the model", "",
          "Generated by `python -m slope_env.reproduce`; every model value is computed.",
          "Calibrated default: " + ", ".join(f"`{k}={v}`" for k, v in opts.items()
                                             if k != "name") + ".", "",
          "| id | claim | paper | calibrated | ok | literal | ok | tolerance |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['id']} | {r['claim']} | {fmt(r['paper'])} | {fmt(r['model'])} | "
                  f"{'yes' if r['ok'] else 'no'} | {fmt(r['model_literal'])} | "
                  f"{'yes' if r['ok_literal'] else 'no'} | {r['tolerance']} |")
    md += ["", "## P3 and P7 cannot both hold", "",
           f"- dT_Dmax/dβ at β = π/36 (model): **{p7['dTDmax_dbeta_N_per_rad']:.0f} N/rad**.",
           f"- P3 and P7 together imply {p7['implied_by_P3_and_P7_N_per_rad']:.0f} N/rad; "
           f"the slope resistance alone changes at {p7['gravity_alone_N_per_rad']:.0f} N/rad.",
           f"- With the model's slope, T_Dmax = 145 N at π/36 reaches zero at "
           f"β ≈ {p7['beta_max_predicted_from_P3_rad']:.3f} rad; reaching zero at 0.146 rad "
           f"would need T_Dmax ≈ {p7['T_Dmax_needed_for_P7_N']:.0f} N at π/36.",
           "- The calibration honours P3 (the paper's headline number) and reports P7 "
           "with this reason.", "",
           "## Which claims pull against each other", "",
           "Misses of P3–P6 at the calibrated point, in units of each tolerance (0 = inside "
           "the paper's band): " + ", ".join(f"{k} {v:+.2f}" for k, v in
                                             sens["misses"].items()) + ".", "",
           "| knob | dP3 | dP4 | dP5 | dP6 |", "|---|---|---|---|---|"]
    for knob, g in sens["gradients"].items():
        md.append(f"| `{knob}` | " + " | ".join(f"{g[k]:+.2f}" for k in
                                                ("P3", "P4", "P5", "P6")) + " |")
    by_id = {r["id"]: r for r in rows}
    missed = [k for k in ("P4", "P5", "P6") if not by_id[k]["ok"]]
    p4, p5 = by_id["P4"]["model"], by_id["P5"]["model"]
    why = {
        "P4": f"P4 (peak slip {min(p4):.0%}–{max(p4):.0%} against 15–20 %)",
        "P5": f"P5 (front skid {min(p5):.1%} … {max(p5):.1%} against −7.5 … −5.2 %)",
        "P6": f"P6 (T_Dmax(e) crosses zero at e = {by_id['P6']['model']:+.3f})",
    }
    held = [k for k in ("P1", "P2", "P3") if by_id[k]["ok"]]
    md += [""] + [f"- {line}" for line in _tensions(sens)] + [
        "", f"Held at the calibrated default: {', '.join(held)}. Given up to keep P3: "
        + ("; ".join(why[k] for k in missed) if missed else "nothing") + ".", ""]
    (out / "claims.md").write_text("\n".join(md))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Reproduce Figures 3–10 and claims P1–P9.")
    ap.add_argument("--out", type=Path, default=Path("docs/reproduction"),
                    help="output folder (created if missing)")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    models = _variants()
    figs = make_figures(args.out, models)
    rows = claims_report(args.out, models)
    for r in rows:
        print(f"{r['id']}: {'ok ' if r['ok'] else 'NO '} model={r['model']}  paper={r['paper']}"
              if not isinstance(r["model"], dict) else
              f"{r['id']}: {'ok ' if r['ok'] else 'NO '} {r['model']}")
    print(f"wrote {len(figs)} figures, claims.json, claims.md to {args.out} "
          f"in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
