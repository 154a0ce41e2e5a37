"""Matplotlib figures of `smg analyze` (PNG, Agg backend, no display needed)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from model.fourier import FUNDAMENTAL_HZ, MOTIONS  # noqa: E402
from model.smg.constraint_wrenches import ACTUATOR_NAMES, JOINT_NAMES  # noqa: E402
from model.smg.constructions import AXES  # noqa: E402

__all__ = ["all_figures", "close", "pareto_png", "objectives_png"]


def close(fig) -> None:
    plt.close(fig)


def _cycle(a):
    t, p = a["t"], a["profile"]
    fig, ax = plt.subplots(3, 3, figsize=(11, 7), sharex=True)
    rows = [("y [m]", p.y, p.dy, p.d2y), ("z − z_ref [m]", -0.025 * p.w, -0.025 * p.dw, -0.025 * p.d2w),
            ("ψ [rad]", p.psi, p.dpsi, p.d2psi)]
    for i, (name, f, df, d2f) in enumerate(rows):
        for j, (v, suffix) in enumerate(((f, ""), (df, "/s"), (d2f, "/s²"))):
            ax[i, j].plot(t, v)
            ax[i, j].set_ylabel(name.replace("]", suffix + "]") if suffix else name)
            ax[i, j].grid(alpha=0.3)
    for j, title in enumerate(("position", "velocity", "acceleration")):
        ax[0, j].set_title(title)
        ax[2, j].set_xlabel("t [s]")
    fig.suptitle("Test cycle (platform angle φ = φ_ref + ψ/ρ)")
    fig.tight_layout()
    return fig


def _torques(a):
    cw = a["wrenches"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, name in enumerate(ACTUATOR_NAMES):
        ax.plot(a["t"], cw.tau[0, :, i], label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("actuator torque [N·m]")
    ax.legend()
    ax.grid(alpha=0.3)
    ax.set_title("Actuator torques along the cycle (rigid model, gravity +Z)")
    fig.tight_layout()
    return fig


def _joint_components(a, which: str):
    cw = a["wrenches"]
    sl, unit, labels = (slice(3, 6), "N", ("f_x", "f_y", "f_z")) if which == "force" else \
        (slice(0, 3), "N·m", ("m_x", "m_y", "m_z"))
    fig, ax = plt.subplots(2, 4, figsize=(14, 6), sharex=True)
    for i, name in enumerate(JOINT_NAMES):
        axi = ax[i // 4, i % 4]
        w = cw.joint_wrench[0, :, i, sl]
        for c in range(3):
            axi.plot(a["t"], w[:, c], label=labels[c])
        axi.set_title(name)
        axi.grid(alpha=0.3)
        if i % 4 == 0:
            axi.set_ylabel(f"{which} [{unit}]")
        if i >= 4:
            axi.set_xlabel("t [s]")
    ax[0, 0].legend(fontsize=8)
    fig.suptitle(f"Joint constraint {which}s (on link i from link i−1, loop order, at the joint point)")
    fig.tight_layout()
    return fig


def efforts(t, tau, names):
    """Actuator efforts along the cycle: t (n,), tau (n, n_actuators), their names."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, name in enumerate(names):
        ax.plot(t, tau[:, i], label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("actuator effort [N·m or N]")
    ax.legend(ncol=3)
    ax.grid(alpha=0.3)
    ax.set_title("Actuator efforts along the cycle (rigid-body inverse dynamics, gravity included)")
    fig.tight_layout()
    return fig


def _stiffness(a):
    s = a["stiffness"]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].plot(a["t"], s.kappa_t[0])
    ax[0].set_ylabel("κ_t [N]")
    ax[1].plot(a["t"], s.kappa_r[0], color="C1")
    ax[1].set_ylabel("κ_r [N·m]")
    for x in ax:
        x.set_xlabel("t [s]")
        x.grid(alpha=0.3)
    fig.suptitle("Stiffness indices along the cycle")
    fig.tight_layout()
    return fig


def _frequencies(a):
    f = a["frequencies"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i in range(6):
        ax.plot(a["t"], f.frequencies_hz[0, :, i], label=f"f{i + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.legend(ncol=3)
    ax.grid(alpha=0.3)
    ax.set_title("The six lowest natural frequencies along the cycle (motors locked)")
    fig.tight_layout()
    return fig


def _harmonics(a):
    h = a["harmonics"]
    k = np.arange(1, 65)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for i, m in enumerate(MOTIONS):
        amp = h.amplitude[i, 1:65] / h.amplitude[i, 1:].max()
        keep = amp > 1e-12  # the symmetric cycle has no even (y, ψ) or odd (z) harmonics
        ax.semilogy(k[keep] * FUNDAMENTAL_HZ, amp[keep], "o", ms=4, label=f"{m} ({h.needed[i]} needed)")
    f1 = a["lowest_frequency_hz"]
    ax.axvline(f1, color="k", ls="--", lw=1, label=f"lowest natural frequency {f1:.1f} Hz")
    ax.set_ylim(1e-8, 2)
    ax.set_xlabel("frequency [Hz] (harmonic k × 2 Hz)")
    ax.set_ylabel("normalised amplitude")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    ax.set_title("Harmonic content of the cycle")
    fig.tight_layout()
    return fig


def _sensitivities(a):
    sens = a["sensitivity"]
    fig, ax = plt.subplots(2, 4, figsize=(15, 6.5), sharex=True)
    for r, (arr, name) in enumerate(((sens.dkappa_t, "dκ_t/dk"), (sens.dkappa_r, "dκ_r/dk"))):
        for j, limb in enumerate(("I", "II")):
            for k, joint in enumerate(("proximal", "distal")):
                axi = ax[r, 2 * j + k]
                for c, axis in enumerate(AXES):
                    axi.plot(a["t"], arr[0, :, j, k, c], label=axis)
                axi.set_title(f"{joint} Π, limb {limb}")
                axi.grid(alpha=0.3)
                if 2 * j + k == 0:
                    axi.set_ylabel(name)
                if r == 1:
                    axi.set_xlabel("t [s]")
    ax[0, 0].legend(fontsize=7, ncol=2)
    fig.suptitle("Sensitivity of the indices to each Π-joint's clamped diagonal stiffness (joint frame)")
    fig.tight_layout()
    return fig


def all_figures(a) -> dict:
    """{file name: figure} for every plot of the analysis `a` (from `app.analysis.analyze`)."""
    return {
        "cycle.png": _cycle(a),
        "torques.png": _torques(a),
        "joint_forces.png": _joint_components(a, "force"),
        "joint_moments.png": _joint_components(a, "moment"),
        "stiffness.png": _stiffness(a),
        "frequencies.png": _frequencies(a),
        "harmonics.png": _harmonics(a),
        "sensitivities.png": _sensitivities(a),
    }


def pareto_png(rows: list[dict], reference: tuple[float, float], title: str | None = None) -> bytes:
    """κ_t against κ_r (at the reference pose) of front rows, SII as colour, the reference
    design (κ_t0, κ_r0) marked: PNG bytes."""
    import io

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    pts = [r for r in rows if r.get("kappa_t_pose") is not None and r.get("kappa_r_pose") is not None]
    if pts:
        sc = ax.scatter([r["kappa_t_pose"] for r in pts], [r["kappa_r_pose"] for r in pts],
                        c=[r.get("sii") or 0.0 for r in pts], cmap="viridis", s=28, label="Pareto front")
        fig.colorbar(sc, ax=ax, label="SII (against the reference design)")
    ax.scatter([reference[0]], [reference[1]], marker="*", s=220, c="red", label="reference design")
    ax.set_xlabel("κ_t at the reference pose [N]")
    ax.set_ylabel("κ_r at the reference pose [N·m]")
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def objectives_png(rows: list[dict], x: tuple[str, str], y: tuple[str, str], reference: tuple[float, float],
                   title: str | None = None) -> bytes:
    """The front's first two objectives (column, unit) against each other, the base design marked:
    PNG bytes."""
    import io

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    pts = [r for r in rows if r.get(x[0]) is not None and r.get(y[0]) is not None]
    if pts:
        ax.scatter([r[x[0]] for r in pts], [r[y[0]] for r in pts], s=28, label="Pareto front")
    ax.scatter([reference[0]], [reference[1]], marker="*", s=220, c="red", label="base design")
    ax.set_xlabel(f"{x[0]} [{x[1]}]")
    ax.set_ylabel(f"{y[0]} [{y[1]}]")
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()
