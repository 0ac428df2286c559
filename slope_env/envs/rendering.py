"""Side view of the vehicle on its slope (``render_mode="rgb_array"``), drawn with
matplotlib's Agg canvas (no display needed).

World frame in cm, gravity down. The terrain surface rises at β. The wheel centres sit
R − s above the surface (s the computed sinkage), so the axle line O_r O_f is inclined
by θ_t to the terrain (sin θ_t = (s_r − s_f)/D). G sits D/2 − eD ahead of the rear axle
and h_g above the axle line, the hook F sits L − D/2 behind the rear axle and H above
it (Fig. 1). Arrows: the weight W at G (vertical), the drawbar pull T_D at F (along
the slope, backwards when T_D > 0: the towed load's pull on the vehicle).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._setup import Setup

W_ARROW_CM = 35.0  # length of the weight arrow
TD_ARROW_CM_PER_N = 35.0 / 300.0  # T_D arrow scale (300 N -> 35 cm)


class Renderer:
    """Draws frames for one environment configuration."""

    def __init__(self, setup: Setup, width: int = 720, height: int = 480) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.setup = setup
        self.vehicle = setup.model.vehicle
        self.fig = Figure(figsize=(width / 100, height / 100), dpi=100)
        self.canvas = FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((0.0, 0.0, 1.0, 1.0))
        self.size = (height, width)

    def close(self) -> None:
        self.fig.clear()

    def geometry(self, state: dict[str, Any]) -> dict[str, np.ndarray]:
        """Points (cm) of the drawing for ``state`` (used by ``frame``; tested)."""
        v = self.vehicle
        info = state["info"]
        beta = float(info["slope"])
        d, hg, lh = v.wheelbase, v.cg_height, v.hitch_distance
        rr, rf = v.rear_radius, v.front_radius
        sr, sf = float(info["rear_sinkage"]), float(info["front_sinkage"])
        e, hook = float(info["eccentricity"]), float(info["hook_height"])
        t = np.array([math.cos(beta), math.sin(beta)])  # along the slope, uphill
        n = np.array([-math.sin(beta), math.cos(beta)])  # terrain normal
        p_r = (rr - sr) * n
        dn = (rf - sf) - (rr - sr)
        along = math.sqrt(max(d * d - dn * dn, 1e-9))
        p_f = p_r + along * t + dn * n
        u = (p_f - p_r) / d  # axle line
        w = np.array([-u[1], u[0]])  # body normal
        g = p_r + (d / 2 - e * d) * u + hg * w
        hitch = p_r - (lh - d / 2) * u + hook * w
        return {"t": t, "n": n, "rear_axle": p_r, "front_axle": p_f, "u": u, "w": w,
                "cg": g, "hook": hitch, "rear_contact": p_r - rr * n,
                "front_contact": p_f - rf * n}

    def frame(self, state: dict[str, Any]) -> np.ndarray:
        from matplotlib.patches import Circle, FancyArrow, Polygon

        v = self.vehicle
        info = state["info"]
        geo = self.geometry(state)
        t, n, u, w = geo["t"], geo["n"], geo["u"], geo["w"]
        p_r, p_f, g, hook = geo["rear_axle"], geo["front_axle"], geo["cg"], geo["hook"]
        ax = self.ax
        ax.clear()
        centre = 0.5 * (p_r + p_f) - 30.0 * t  # leave room for the towed machine
        half_w = 120.0
        half_h = half_w * self.size[0] / self.size[1]
        ax.set_xlim(centre[0] - half_w, centre[0] + half_w)
        ax.set_ylim(centre[1] - half_h * 0.75, centre[1] + half_h * 1.25)
        ax.set_aspect("equal")
        ax.axis("off")
        # sky background
        ax.add_patch(Polygon([(centre[0] - 300, centre[1] - 300), (centre[0] + 300,
                              centre[1] - 300), (centre[0] + 300, centre[1] + 300),
                              (centre[0] - 300, centre[1] + 300)], closed=True,
                             facecolor="#eef4fb", edgecolor="none", zorder=0))
        # body: a box over the axle line (behind the wheels), and the drawbar with the
        # hook post behind the rear axle
        back, front = p_r - 12.0 * u, p_f + 12.0 * u
        body = [tuple(back + 8 * w), tuple(front + 8 * w), tuple(front + 32 * w),
                tuple(back + 32 * w)]
        ax.add_patch(Polygon(body, closed=True, facecolor="#f2b134", edgecolor="#8a5a00",
                             zorder=2))
        post_base = p_r - (v.hitch_distance - v.wheelbase / 2) * u
        ax.plot(*np.array([p_r + 10 * w, post_base + 10 * w]).T, color="#555", lw=3, zorder=2)
        ax.plot(*np.array([post_base + min(10.0, info["hook_height"]) * w, hook]).T,
                color="#555", lw=3, zorder=2)
        ax.add_patch(Circle(tuple(hook), 2.2, facecolor="black", zorder=7))
        # wheels over the body; the soil, drawn next, covers their sunk part
        for p, r in ((p_r, v.rear_radius), (p_f, v.front_radius)):
            ax.add_patch(Circle(tuple(p), r, facecolor="#3b3b3b", edgecolor="black", zorder=3))
            ax.add_patch(Circle(tuple(p), 0.35 * r, facecolor="#9a9a9a", zorder=3))
        far = 600.0
        a, b = -far * t, far * t
        soil = [tuple(a), tuple(b), tuple(b - far * n), tuple(a - far * n)]
        ax.add_patch(Polygon(soil, closed=True, facecolor="#c8a165", edgecolor="#7a5a2b",
                             alpha=0.85, zorder=4))
        # the towed machine, downslope on the surface, and the tow line to F
        tow_c = (float(p_r @ t) - (v.hitch_distance - v.wheelbase / 2) - 55.0) * t
        tow = [tuple(tow_c - 15 * t), tuple(tow_c + 15 * t), tuple(tow_c + 15 * t + 20 * n),
               tuple(tow_c - 15 * t + 20 * n)]
        ax.add_patch(Polygon(tow, closed=True, facecolor="#a7b7c7", edgecolor="#456",
                             zorder=5))
        ax.plot(*np.array([hook, tow_c + 15 * t + 14 * n]).T, color="#333", lw=1.2,
                ls="--", zorder=6)
        # centre of gravity
        ax.add_patch(Circle(tuple(g), 3.0, facecolor="white", edgecolor="black", zorder=8))
        ax.plot(*np.array([g - 3 * u, g + 3 * u]).T, color="black", lw=1, zorder=9)
        ax.plot(*np.array([g - 3 * w, g + 3 * w]).T, color="black", lw=1, zorder=9)
        # arrows
        ax.add_patch(FancyArrow(g[0], g[1], 0.0, -W_ARROW_CM, width=1.2, head_width=5,
                                head_length=5, color="#1f4e9c", length_includes_head=True,
                                zorder=9))
        ax.text(g[0] + 4, g[1] - W_ARROW_CM, f"W = {v.weight / 1000:.2f} kN",
                color="#1f4e9c", fontsize=9, zorder=10)
        td = float(info["tractive_effort"])
        length = max(abs(td) * TD_ARROW_CM_PER_N, 4.0)
        direction = -t if td >= 0 else t
        colour = "#1a7f37" if td >= 0 else "#c62828"
        ax.add_patch(FancyArrow(hook[0], hook[1], *(length * direction), width=1.2,
                                head_width=5, head_length=5, color=colour,
                                length_includes_head=True, zorder=9))
        tip = hook + length * direction
        ax.text(tip[0] - 2, tip[1] - 10, f"T_D = {td:.0f} N", color=colour, fontsize=9,
                ha="center", zorder=10)
        ax.text(g[0] + 5, g[1] + 3, f"G (e = {info['eccentricity']:+.3f})", fontsize=8,
                zorder=10)
        ax.text(hook[0], hook[1] + 5, f"F (H = {info['hook_height']:.1f} cm)", fontsize=8,
                ha="center", zorder=10)
        for p, s, name in ((p_r, info["rear_sinkage"], "s_r"),
                           (p_f, info["front_sinkage"], "s_f")):
            ax.text(p[0], p[1] - v.rear_radius - 9, f"{name} = {s:.2f} cm", fontsize=8,
                    ha="center", zorder=10)
        # readout
        lines = [
            f"slope β = {info['slope']:.4f} rad ({math.degrees(info['slope']):.1f}°)",
            f"clinometer = {state['measured_slope']:.4f} rad",
            f"slip i_rd = {info['slip_ratio']:.3f}",
            f"T_D = {td:.1f} N   T_D_opt = {info['T_D_opt']:.1f} N",
            f"e_opt = {info['e_opt']:+.3f}   H_opt = {info['H_opt']:.1f} cm",
            f"W_f = {info['front_load']:.0f} N   W_r = {info['rear_load']:.0f} N",
            f"front skid i_f0 = {100 * info['front_skid']:.1f} %",
            f"cost = {info['cost']:.0f}",
        ]
        ax.text(0.015, 0.98, "\n".join(lines), transform=ax.transAxes, va="top", fontsize=9,
                family="monospace", bbox={"facecolor": "white", "alpha": 0.85,
                                          "edgecolor": "#999"}, zorder=11)
        self.canvas.draw()
        buf = np.asarray(self.canvas.buffer_rgba())
        return np.ascontiguousarray(buf[..., :3])
