"""Figures of a run (matplotlib, headless), written atomically as PNG and SVG."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lvnav import messages as msg  # noqa: E402
from lvnav.results import atomic_path  # noqa: E402


def save_figure(fig, stem: str | Path) -> list[Path]:
    """Save ``fig`` as ``stem.png`` and ``stem.svg``; return the paths."""
    out = []
    for ext in ("png", "svg"):
        path = Path(f"{stem}.{ext}")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=ext, dpi=110)
        out.append(path)
    plt.close(fig)
    return out


def trajectory_figure(t_s: np.ndarray, truth: np.ndarray, flight: np.ndarray, events, title: str,
                      t_max_s: float | None = None):
    """Altitude, speed, dynamic pressure and mass against time, with the stage events,
    up to ``t_max_s`` when given."""
    fq, ts = msg.FLIGHT_QUANTITIES, msg.TRUTH_STATE
    if t_max_s is not None:
        keep = t_s <= t_max_s
        t_s, truth, flight = t_s[keep], truth[keep], flight[keep]
        events = [e for e in events if e.t_s <= t_max_s]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    speed_I = np.linalg.norm(truth[:, ts.v_IB_I], axis=1)
    panels = [
        (axes[0, 0], flight[:, fq.index("altitude")] / 1e3, "altitude (km)"),
        (axes[0, 1], speed_I, "speed (m/s)"),
        (axes[1, 0], flight[:, fq.index("dynamic_pressure")] / 1e3, "dynamic pressure (kPa)"),
        (axes[1, 1], truth[:, ts.index("mass")] / 1e3, "mass (t)"),
    ]
    for ax, y, label in panels:
        ax.plot(t_s, y, lw=1.2, label="inertial" if "speed" in label else None)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        for ev in events:
            if "separation" in ev.name or ev.name == "fairing_jettison":
                ax.axvline(ev.t_s, color="grey", lw=0.6, ls=":")
    axes[0, 1].plot(t_s, flight[:, fq.index("speed_E")], lw=1.0, label="Earth-relative")
    axes[0, 1].legend(loc="lower right")
    axes[1, 0].set_xlabel("time from lift-off (s)")
    axes[1, 1].set_xlabel("time from lift-off (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


NAVIGATION_ERROR_FIGURES = (
    ("navigation_error_x", "X error in INCS (m)", "dp_L", 0),
    ("navigation_error_y", "Y error in INCS (m)", "dp_L", 1),
    ("navigation_error_z", "Z error in INCS (m)", "dp_L", 2),
    ("navigation_error_radius", "radius-vector error (m)", "radius", None),
)
"""The paper's Fig. 6 to 9: (file stem, axis label, NAVIGATION_ERROR group, component)."""


def navigation_error_figures(errors: np.ndarray, events, title: str, t_max_s: float):
    """The four figures of the seed paper's Fig. 6-9: the X, Y and Z position errors in INCS
    and the radius-vector error against time, up to ``t_max_s`` (the 3rd stage's terminal
    point). Returns [(stem, figure)]."""
    ne = msg.NAVIGATION_ERROR
    t = errors[:, ne.index("t")]
    keep = t <= t_max_s
    out = []
    for stem, label, group, k in NAVIGATION_ERROR_FIGURES:
        s = getattr(ne, group)
        y = errors[keep, s.start + (k or 0)]
        fig, ax = plt.subplots(figsize=(8, 4.5))
        ax.plot(t[keep], y, lw=1.2)
        for ev in events:
            if "separation" in ev.name and ev.t_s <= t_max_s:
                ax.axvline(ev.t_s, color="grey", lw=0.6, ls=":")
        ax.set_xlabel("time from lift-off (s)")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.set_title(f"{title}: {label.split(' (')[0]}")
        fig.tight_layout()
        out.append((stem, fig))
    return out


def gps_visibility_figure(visibility, events, title: str):
    """Visible and tracked satellites and the PDOP against time (the GPS visibility along the
    trajectory: ``lvnav.simulation.gps_visibility``)."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    t = visibility.t_s
    ax1.step(t, visibility.n_visible, where="post", lw=1.2, label="visible")
    ax1.step(t, visibility.n_tracked, where="post", lw=1.2, label="tracked")
    ax1.set_ylabel("satellites")
    ax1.legend(loc="lower left")
    ax2.plot(t, visibility.pdop, lw=1.2)
    ax2.set_ylabel("PDOP (tracked)")
    ax2.set_xlabel("time from lift-off (s)")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        for ev in events:
            if "separation" in ev.name and ev.t_s <= t[-1]:
                ax.axvline(ev.t_s, color="grey", lw=0.6, ls=":")
    fig.suptitle(f"{title}: GPS visibility")
    fig.tight_layout()
    return fig
