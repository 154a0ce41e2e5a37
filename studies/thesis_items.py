"""The thesis's remaining items, reproduced as studies (docs/thesis-items.md).

``python -m studies.thesis_items [--quick] [--out DIR]`` regenerates every plot and number
of docs/thesis-items.md into ``docs/thesis-items/`` (``--quick``: coarser samples and a
short optimiser run, into ``docs/thesis-items/quick/`` unless ``--out`` is given; a smoke
run, not the documented numbers).  Items, by the letters of docs/thesis-items.md:

(a) the U–U isoconstrained alternative of the WB–MP coupling (Fig. 2.11(b)) and where its
    constraint-wrench system (2.58) is singular;
(b) the eigenvalues λ_i, μ_i of G_f G_fᵀ and G_n G_nᵀ (3.47)–(3.49) along the cycle (Fig. 3.10);
(c) eight-ply distal tubes against the four-ply tubes and the aluminium bars (§6.3);
(d) the layouts of Figs. 6.6 and 6.7 on the optimum geometry (§6.4);
(e) sensitivities (6.1) at the optimum, and the elasticities (k/κ)(∂κ/∂k);
(f) the optimum's workspace (Fig. 5.8) against the Quattro's 0.52 m³;
(g) designs (a), (b), (c) of the Pareto front (Table 5.3) along the cycle (Fig. 5.6).

SI units throughout (m, rad, N, N·m, kg, s, Hz); angles in degrees where a name says so.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from model import evaluate_stiffness, preset, stiffness_indices  # noqa: E402
from model.cycle import cycle_times  # noqa: E402
from model.kinematic_pairs import constraint_matrices, null_screws  # noqa: E402
from model.smg.batch import DesignBatch  # noqa: E402
from model.smg.constraint_wrenches import JOINT_NAMES, constraint_system, cycle_motion  # noqa: E402
from model.smg.constructions import (  # noqa: E402
    AXES,
    clamped_diagonal,
    construction_presets,
    joint_masses,
    moving_mass,
    with_construction,
)
from model.smg.design import SMGDesign, design_from_thesis_vector  # noqa: E402
from model.smg.dynamics import natural_frequencies  # noqa: E402
from model.smg.elasticities import stiffness_elasticities  # noqa: E402
from model.smg.evaluate import pi_joints_at, postures  # noqa: E402
from model.smg.kinematics import E_Z, inverse_kinematics, inverse_kinematics_rates, limb_points  # noqa: E402
from model.smg.stiffness import cartesian_stiffness_from_springs  # noqa: E402
from model.smg.workspace import default_limits, within_limits, workspace_volume  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "thesis-items"
QUATTRO_M3 = 0.52  # thesis §5.4: the Adept Quattro's workspace volume
THESIS_FIG58 = {"a": 1.84, "b": 1.48, "c": 0.64, "volume_m3": 0.62}  # thesis Fig. 5.8 and §5.4


@dataclass(frozen=True)
class Settings:
    """Sample counts of one run: cycle samples for the constraint-wrench and eigenvalue
    histories (n − 1 divisible by 4, so that t = 0.125 s is a sample), for the cycle plots
    of κ and f1, the (y, φ) map's side, the workspace grid spacing (m) and the optimiser's
    population and generations (the thesis's 100 × 1000 in the full run)."""

    cycle_fine: int
    cycle: int
    map_side: int
    grid_m: float
    population: int
    generations: int


FULL = Settings(cycle_fine=1001, cycle=201, map_side=121, grid_m=0.01, population=100, generations=1000)
QUICK = Settings(cycle_fine=101, cycle=41, map_side=31, grid_m=0.04, population=40, generations=40)


def _f(x):
    return None if x is None or not np.isfinite(x) else float(x)


def _write_csv(path: Path, header: list[str], rows) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{v:.9g}" if isinstance(v, (float, np.floating)) else v for v in r])


# --------------------------------------------------------------------------------------
# (a) the U–U isoconstrained version (Fig. 2.11(b)) and the singularity of (2.58)
# --------------------------------------------------------------------------------------

#: The relaxations compared.  "S-R" is the project's (MODEL.md §8, Fig. 2.11(a)).  In the
#: U–U versions both WB–MP revolutes become universal joints with one axis vertical and the
#: other horizontal (Fig. 2.11(b)); the thesis does not say which body carries the
#: horizontal axis, so four readings: carried by each wrist bracket along n_J or u_J (an R
#: "added to each limb", as the thesis words it), or by the platform, along m(φ) for both
#: limbs or along m(φ) and e_z × m(φ).
VARIANTS = ("S-R", "U-U wrist n_J", "U-U wrist u_J", "U-U platform m, m", "U-U platform m, e_z×m")


def constraint_matrix(design: SMGDesign, pose, dpose=None, ddpose=None, variant: str = "S-R"):
    """The square matrix and right-hand side of (2.58) for one relaxation: (A, rhs, reachable);
    see :func:`constraint_problem`."""
    a, rhs, ok, _ = constraint_problem(design, pose, dpose, ddpose, variant)
    return a, rhs, ok


def constraint_problem(design: SMGDesign, pose, dpose=None, ddpose=None, variant: str = "S-R"):
    """The square matrix and right-hand side of (2.58) for one relaxation.

    pose, dpose, ddpose: (..., 4) platform poses and their time derivatives (zero: static).
    Returns (A (..., 52, 52), rhs (..., 52), reachable (...)): A = [[Kᵀ, W_A], [Sᵀ, O]] with
    K (48 × 42) the constraint matrix (2.59), S (48 × 10) the joint screws (2.63), W_A
    (42 × 4) the actuator wrench-shaping matrix (2.68); unknowns [λ (48); τ (4)].  The S–R
    matrices are the project's (`model.smg.constraint_wrenches.constraint_system`); a U–U
    variant replaces the rows of joints 4 (WB_I–MP, at A_I) and 5 (MP–WB_II, at A_II) by a
    U pair's (`model.kinematic_pairs`: ``f fᵀ(ω_i − ω_{i−1}) = 0``, f = e1 × e2, and the
    point velocities equal) and their screw columns by [e1; 0], [e2; 0].
    Unreachable poses are replaced by the design's reference pose (reachable False).
    Returns (A, rhs, reachable, (K (..., 48, 42), joint points (..., 8, 3), COMs (..., 7, 3))).
    """
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    batch = DesignBatch.from_designs(design)
    pose = np.asarray(pose, dtype=float)
    dpose = np.zeros_like(pose) if dpose is None else np.asarray(dpose, dtype=float)
    ddpose = np.zeros_like(pose) if ddpose is None else np.asarray(ddpose, dtype=float)
    g = batch.geometry.map(lambda a: float(np.asarray(a)[0]))
    theta, reach = inverse_kinematics(g, pose)
    ok = reach.all(-1)
    ref = batch.reference_pose[0]
    pose = np.where(ok[..., None], pose, ref)
    dpose = np.where(ok[..., None], dpose, 0.0)
    ddpose = np.where(ok[..., None], ddpose, 0.0)
    motion, _ = inverse_kinematics_rates(g, pose, dpose, ddpose)
    bodies = type(batch.bodies)(*(np.asarray(x)[0] for x in (batch.bodies.mass, batch.bodies.com,
                                                              batch.bodies.inertia)))
    s = constraint_system(g, bodies, motion, pose, dpose, ddpose)
    k, scr = s.K.copy(), s.S.copy()
    if variant != "S-R":
        pts = limb_points(g, motion.theta)
        c = s.bodies.c
        ez = np.broadcast_to(E_Z, pose.shape[:-1] + (3,))
        phi = pose[..., 3]
        m = np.stack([np.cos(phi), np.sin(phi), 0 * phi], -1)
        if variant == "U-U wrist n_J":
            axes = [(pts.n[..., 0, :], ez), (ez, pts.n[..., 1, :])]  # (e1 on link i−1, e2 on link i)
        elif variant == "U-U wrist u_J":
            axes = [(pts.u[..., 0, :], ez), (ez, pts.u[..., 1, :])]
        elif variant == "U-U platform m, m":
            axes = [(ez, m), (m, ez)]
        else:
            axes = [(ez, m), (np.cross(E_Z, m), ez)]
        # joint 4 (index 3): WB_I (body 2) → MP (body 3) at A_I; joint 5: MP → WB_II (body 4) at A_II
        for i, point, (e1, e2) in ((3, pts.a[..., 0, :], axes[0]), (4, pts.a[..., 1, :], axes[1])):
            kp, kt = constraint_matrices("U", point - c[..., i, :], point - c[..., i - 1, :], e=e1, e2=e2)
            rows = slice(6 * i, 6 * i + 6)
            k[..., rows, :] = 0.0
            k[..., rows, 6 * (i - 1): 6 * i] = kp
            k[..., rows, 6 * i: 6 * i + 6] = kt
        scr[..., 18:30, :] = 0.0  # the S (3 columns) and R (1) of the S–R version: columns 3…6
        scr[..., 18:24, 3:5] = null_screws("U", e=axes[0][0], e2=axes[0][1])
        scr[..., 24:30, 5:7] = null_screws("U", e=axes[1][0], e2=axes[1][1])
    top = np.concatenate([np.swapaxes(k, -1, -2), s.WA], -1)
    bot = np.concatenate([np.swapaxes(scr, -1, -2), np.zeros(scr.shape[:-2] + (10, 4))], -1)
    a = np.concatenate([top, bot], -2)
    rhs = np.concatenate([s.eta, np.zeros(s.eta.shape[:-1] + (10,))], -1)
    return a, rhs, ok, (k, s.points, s.bodies.c)


def joint_moments(k, points, coms, lam) -> np.ndarray:
    """|moment| (N·m) of each joint's constraint wrench on link i, referred to the joint's
    point (as `constraint_wrench_analysis` reports it): (..., 8).  k (..., 48, 42), points
    (..., 8, 3), coms (..., 7, 3), lam (..., 48) the multipliers of (2.58)."""
    out = []
    for i in range(8):
        li = lam[..., 6 * i: 6 * i + 6]
        col = min(i, 6)
        w = np.einsum("...ji,...j->...i", k[..., 6 * i: 6 * i + 6, 6 * col: 6 * col + 6], li)
        m = w[..., :3] - np.cross(points[..., i, :] - coms[..., col, :], w[..., 3:])
        out.append(np.linalg.norm(m, axis=-1))
    return np.stack(out, -1)


def relative_smin(a) -> np.ndarray:
    """σ_min/σ_max of matrices (..., n, n): 0 (to rounding, ~1e-17) where singular."""
    sv = np.linalg.svd(a, compute_uv=False)
    return sv[..., -1] / sv[..., 0]


def item_a(design: SMGDesign, st: Settings, out: Path) -> dict:
    batch = DesignBatch.from_designs(design)
    t, pose, dpose, ddpose = cycle_motion(batch.reference_pose, batch.rotation_ratio, st.cycle_fine)
    pose, dpose, ddpose = pose[0], dpose[0], ddpose[0]
    res = {"cycle_samples": st.cycle_fine, "variants": {}}
    rcond = {}
    for v in VARIANTS:
        a, rhs, ok = constraint_matrix(design, pose, dpose, ddpose, v)
        r = relative_smin(a)
        ranks = np.linalg.matrix_rank(a)
        rcond[v] = r
        sing = np.nonzero(ranks < 52)[0]
        res["variants"][v] = {
            "rank_min": int(ranks.min()), "rank_max": int(ranks.max()),
            "singular_t_s": [float(t[i]) for i in sing][:12], "n_singular_samples": int(sing.size),
            "rel_sigma_min_over_cycle": float(r.min()), "t_of_min_s": float(t[np.argmin(r)]),
            "rel_sigma_at_t0": float(r[0]),
        }
    # the U–U (wrist n_J) system at mid-cycle: what its null spaces are
    mid = int(np.argmin(np.abs(t - 0.125)))
    a, rhs, _ = constraint_matrix(design, pose[mid], dpose[mid], ddpose[mid], "U-U wrist n_J")
    u_, sv, vt = np.linalg.svd(a)
    motion = u_[:, -1][:42].reshape(7, 6)  # left null vector: the bodies' twists [ω; ċ]
    mp = motion[3]
    stress = vt[-1]  # right null vector: self-stressed multipliers, with actuator torques
    res["mid_cycle"] = {
        "t_s": float(t[mid]), "pose": [float(x) for x in pose[mid]],
        "sigma_ratio_last_two": [float(sv[-2] / sv[0]), float(sv[-1] / sv[0])],
        "left_null_mp_omega_direction": [float(x) for x in mp[:3] / np.linalg.norm(mp[:3])],
        "left_null_du_twist_norm_over_mp": float(np.linalg.norm(motion[[0, 6]]) / np.linalg.norm(mp)),
        "right_null_tau_share": float(np.linalg.norm(stress[48:]) / np.linalg.norm(stress)),
        "load_component_on_left_null": float(abs(u_[:, -1] @ rhs) / np.linalg.norm(rhs)),
    }
    # the U–U solution along the cycle, away from the singular sample: torques grow near it
    keep = np.abs(t - 0.125) > 1e-9
    keep &= np.abs(t - 0.375) > 1e-9
    sols = {}
    for v in ("S-R", "U-U wrist n_J"):
        a, rhs, _, (k, points, coms) = constraint_problem(design, pose[keep], dpose[keep], ddpose[keep], v)
        x = np.linalg.solve(a, rhs[..., None])[..., 0]
        sols[v] = {"tau": x[:, 48:], "moment": joint_moments(k, points, coms, x[:, :48])}
    tk = t[keep]
    near = np.abs(tk - 0.125) < 0.01
    nearest = np.argmin(np.abs(tk - 0.125))
    res["uu_solution_near_mid"] = {
        "window_s": [0.115, 0.135],
        "max_abs_tau_sr_Nm": float(np.abs(sols["S-R"]["tau"][near]).max()),
        "max_abs_tau_uu_Nm": float(np.abs(sols["U-U wrist n_J"]["tau"][near]).max()),
        "max_tau_difference_over_cycle_Nm": float(np.abs(sols["S-R"]["tau"] - sols["U-U wrist n_J"]["tau"]).max()),
        "max_joint_moment_sr_Nm": float(sols["S-R"]["moment"][near].max()),
        "max_joint_moment_uu_Nm": float(sols["U-U wrist n_J"]["moment"][near].max()),
        "nearest_sample_t_s": float(tk[nearest]),
        "joint_moments_at_nearest_sample_uu_Nm": dict(zip(JOINT_NAMES,
                                                          map(float, sols["U-U wrist n_J"]["moment"][nearest]))),
        "joint_moments_at_nearest_sample_sr_Nm": dict(zip(JOINT_NAMES, map(float, sols["S-R"]["moment"][nearest]))),
    }
    # the (y, φ) map of σ_min/σ_max at x = x_ref, z = z_ref (static)
    ref = batch.reference_pose[0]
    ys = np.linspace(-0.3, 0.3, st.map_side)
    phis = np.radians(np.linspace(-90, 90, st.map_side))
    yy, pp = np.meshgrid(ys, phis, indexing="xy")
    grid = np.stack([np.full(yy.shape, ref[0]), yy, np.full(yy.shape, ref[2]), pp], -1)
    maps = {}
    g1 = batch.geometry.map(lambda a: float(np.asarray(a)[0]))
    th_grid, _ = inverse_kinematics(g1, grid)
    cross = np.sin(th_grid[..., 1, 0] - th_grid[..., 0, 0])  # (u_I × u_II)·e_z
    for v in ("S-R", "U-U wrist n_J"):
        a, _, ok = constraint_matrix(design, grid, variant=v)
        maps[v] = np.where(ok, relative_smin(a), np.nan)
    # plots
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for v in VARIANTS:
        if v == "U-U platform m, m":
            continue  # singular everywhere (about 1e-17): listed in the table
        ax[0].semilogy(t, rcond[v], label=v)
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("σ_min / σ_max of (2.58)")
    ax[0].set_title("constraint-wrench system along the cycle")
    ax[0].legend(fontsize=8)
    ax[1].semilogy(tk, sols["S-R"]["moment"].max(-1), label="S-R: largest joint moment")
    ax[1].semilogy(tk, sols["U-U wrist n_J"]["moment"].max(-1), label="U-U wrist n_J: largest joint moment")
    ax[1].semilogy(tk, np.abs(sols["U-U wrist n_J"]["tau"]).max(-1), "k:", label="max |τ| (both versions)")
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("N·m")
    ax[1].set_title("(2.58) solved; the samples t = 0.125, 0.375 s left out", fontsize=10)
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "uu-cycle.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.4), sharey=True)
    for k, v in enumerate(("S-R", "U-U wrist n_J")):
        im = ax[k].pcolormesh(ys, np.degrees(phis), np.log10(maps[v]), shading="auto", vmin=-8, vmax=-1.5)
        ax[k].plot(pose[:, 1], np.degrees(pose[:, 3]), "w-", lw=1.2, label="test cycle (z varies by 25 mm)")
        if v != "S-R":
            ax[k].contour(ys, np.degrees(phis), cross, levels=[0.0], colors="r", linewidths=0.8)
            ax[k].plot([], [], "r-", lw=0.8, label="u_I ∥ u_II (limb planes parallel)")
        ax[k].set_title(f"{v}: log10 σ_min/σ_max", fontsize=10)
        ax[k].set_xlabel("y (m)")
        ax[k].legend(fontsize=8, loc="lower right")
    ax[0].set_ylabel("φ (deg)")
    fig.suptitle(f"(2.58) at static poses x = {ref[0]:.2f} m, z = {ref[2]:.3f} m (white: unreachable)")
    fig.colorbar(im, ax=ax, shrink=0.9)
    fig.savefig(out / "uu-map.png", dpi=110)
    plt.close(fig)
    _write_csv(out / "uu-cycle.csv", ["t_s"] + [f"rel_sigma_min[{v}]" for v in VARIANTS],
               [[t[i]] + [rcond[v][i] for v in VARIANTS] for i in range(t.size)])
    return res


# --------------------------------------------------------------------------------------
# (b) λ_i and μ_i along the cycle (Fig. 3.10)
# --------------------------------------------------------------------------------------

def lambda_mu(k) -> tuple[np.ndarray, np.ndarray]:
    """The eigenvalues of (3.47)–(3.49), ascending: λ (..., 3) of G_f G_fᵀ = K12ᵀK12 + K22²
    (N²) and μ (..., 3) of G_n G_nᵀ = K11² + K12K12ᵀ (N²·m²), K (..., 6, 6) rotation first;
    κ_t = √λ_1, κ_r = √μ_1 (3.49)."""
    k = np.asarray(k, dtype=float)
    k11, k12, k22 = k[..., :3, :3], k[..., :3, 3:], k[..., 3:, 3:]
    gf = np.swapaxes(k12, -1, -2) @ k12 + k22 @ k22
    gn = k11 @ k11 + k12 @ np.swapaxes(k12, -1, -2)
    return np.linalg.eigvalsh(gf), np.linalg.eigvalsh(gn)


def item_b(design: SMGDesign, st: Settings, out: Path) -> dict:
    res = evaluate_stiffness(design, cycle=st.cycle_fine)
    t = cycle_times(st.cycle_fine)
    lam, mu = lambda_mu(res.K[0])
    sl, sm = np.sqrt(lam), np.sqrt(mu)
    fig, ax = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    for i in range(3):
        ax[0, i].plot(t, sl[:, i])
        ax[0, i].set_ylabel(f"√λ{i + 1} (N)")
        ax[1, i].plot(t, sm[:, i], color="C1")
        ax[1, i].set_ylabel(f"√μ{i + 1} (N·m)")
        ax[1, i].set_xlabel("t (s)")
    fig.suptitle(f"{design.name}: eigenvalues of G_f G_fᵀ and G_n G_nᵀ along the test cycle (thesis Fig. 3.10)")
    fig.tight_layout()
    fig.savefig(out / "lambda-mu.png", dpi=110)
    plt.close(fig)
    _write_csv(out / "lambda-mu.csv", ["t_s", "lambda1_N2", "lambda2_N2", "lambda3_N2", "mu1_N2m2", "mu2_N2m2",
                                       "mu3_N2m2", "kappa_t_N", "kappa_r_Nm"],
               [[t[i], *lam[i], *mu[i], res.kappa_t[0, i], res.kappa_r[0, i]] for i in range(t.size)])
    summary = {"design": design.name, "samples": st.cycle_fine}
    for name, v, unit in (("sqrt_lambda", sl, "N"), ("sqrt_mu", sm, "Nm")):
        for i in range(3):
            summary[f"{name}{i + 1}_{unit}"] = {
                "min": float(v[:, i].min()), "t_min_s": float(t[np.argmin(v[:, i])]),
                "max": float(v[:, i].max()), "t_max_s": float(t[np.argmax(v[:, i])]),
                "mid_cycle": float(v[np.argmin(np.abs(t - 0.125)), i]),
            }
    kt, kr = res.kappa_t[0], res.kappa_r[0]
    summary["max_abs_kappa_t_minus_sqrt_lambda1_rel"] = float(np.max(np.abs(sl[:, 0] - kt) / kt))
    summary["max_abs_kappa_r_minus_sqrt_mu1_rel"] = float(np.max(np.abs(sm[:, 0] - kr) / kr))
    return summary


# --------------------------------------------------------------------------------------
# the front and its designs (a), (b), (c) (Ch. 5)
# --------------------------------------------------------------------------------------

def thesis_front(st: Settings) -> list[dict]:
    """The front of the project's thesis run (NSGA-II, seed 1; `optimizer` preset "thesis")."""
    from optimizer import OptimizationRun, resolve_spec

    spec = resolve_spec({"preset": "thesis",
                         "algorithm": {"population": st.population, "generations": st.generations, "seed": 1}})
    return OptimizationRun(spec).run().rows()


def select_designs(rows: list[dict]) -> dict[str, dict]:
    """Designs (a), (b), (c) of a front, the thesis's way (§5.4): (c) the member of largest
    SII; (a) and (b) two other members of higher κ_t (the thesis chose them "arbitrarily",
    its Fig. 5.4 places them towards the κ_t end): here (a) the largest κ_t and (b) the
    member whose κ_t is nearest the middle of (a)'s and (c)'s.  rows: dicts with
    "kappa_t", "kappa_r", "sii"."""
    kt = np.array([r["kappa_t"] for r in rows])
    sii = np.array([r["sii"] for r in rows])
    c = int(np.argmax(sii))
    a = int(np.argmax(kt))
    others = [i for i in range(len(rows)) if i not in (a, c)]
    b = min(others, key=lambda i: abs(kt[i] - 0.5 * (kt[a] + kt[c]))) if others else a
    return {"a": dict(rows[a], index=a), "b": dict(rows[b], index=b), "c": dict(rows[c], index=c)}


def design_of(row: dict, name: str, base: SMGDesign | None = None) -> SMGDesign:
    """The SMGDesign of a front row (thesis vector (5.10)) on `base` (default the reference)."""
    x = [row["l0"], np.radians(row["theta2_deg"]), np.radians(row["theta3_deg"]), row["w_II"], row["a_II"]]
    d = design_from_thesis_vector(x, base)
    return SMGDesign.model_validate(dict(d.to_interchange(), name=name))


def cycle_histories(designs: list[SMGDesign], samples: int, lumped: bool = False) -> dict:
    """κ_t (N), κ_r (N·m) and f1 (Hz) of each design along its cycle: arrays (n_designs, samples)."""
    s = evaluate_stiffness(designs, cycle=samples)
    f = natural_frequencies(designs, cycle=samples, lumped=lumped)
    return {"t": cycle_times(samples), "kappa_t": s.kappa_t, "kappa_r": s.kappa_r,
            "f1": f.frequencies_hz[..., 0], "ok": s.ok & f.ok}


def item_g(rows: list[dict], st: Settings, out: Path) -> tuple[dict, dict[str, SMGDesign]]:
    sel = select_designs(rows)
    ref = preset()
    designs = {k: design_of(r, f"design ({k})") for k, r in sel.items()}
    names = ["reference", "a", "b", "c"]
    h = cycle_histories([ref] + [designs[k] for k in "abc"], st.cycle)
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for i, n in enumerate(names):
        lab = "current (reference)" if n == "reference" else f"design ({n})"
        for j, key in enumerate(("kappa_t", "kappa_r", "f1")):
            ax[j].plot(h["t"], h[key][i], label=lab)
    for j, lab in enumerate(("κ_t (N)", "κ_r (N·m)", "f1 (Hz), massless members")):
        ax[j].set_xlabel("t (s)")
        ax[j].set_ylabel(lab)
    ax[0].legend(fontsize=8)
    fig.suptitle("designs (a), (b), (c) of the front along the test cycle (thesis Fig. 5.6, and f1)")
    fig.tight_layout()
    fig.savefig(out / "designs-abc-cycle.png", dpi=110)
    plt.close(fig)
    kt = np.array([r["kappa_t"] for r in rows])
    kr = np.array([r["kappa_r"] for r in rows])
    sii = np.array([r["sii"] for r in rows])
    fig, ax = plt.subplots(figsize=(6, 4.5))
    sc = ax.scatter(kt, kr, c=sii, s=14)
    for k, r in sel.items():
        ax.annotate(f"({k})", (r["kappa_t"], r["kappa_r"]), textcoords="offset points", xytext=(6, -10))
    ax.set_xlabel("κ_t (N)")
    ax.set_ylabel("κ_r (N·m)")
    fig.colorbar(sc, label="SII")
    ax.set_title("the front (seed 1) and the designs chosen (thesis Fig. 5.4)")
    fig.tight_layout()
    fig.savefig(out / "front-abc.png", dpi=110)
    plt.close(fig)
    _write_csv(out / "designs-abc-cycle.csv",
               ["t_s"] + [f"{q}[{n}]" for n in names for q in ("kappa_t_N", "kappa_r_Nm", "f1_Hz")],
               [[h["t"][i]] + [h[q][d, i] for d in range(4) for q in ("kappa_t", "kappa_r", "f1")]
                for i in range(h["t"].size)])
    res = {"front_size": len(rows), "sii_range": [float(sii.min()), float(sii.max())],
           "workspace_range_m3": [float(min(r["workspace_m3"] for r in rows)),
                                  float(max(r["workspace_m3"] for r in rows))],
           "designs": {}}
    for i, n in enumerate(names):
        row = {"kappa_t_cycle_min_N": float(h["kappa_t"][i].min()),
               "kappa_r_cycle_min_Nm": float(h["kappa_r"][i].min()),
               "f1_cycle_min_Hz": float(h["f1"][i].min()), "f1_cycle_max_Hz": float(h["f1"][i].max())}
        if i:
            r = sel[n]
            row.update({k: float(r[k]) for k in ("l0", "l2", "l3", "w_II", "a_II", "theta2_deg", "theta3_deg",
                                                 "kappa_t", "kappa_r", "workspace_m3", "sii")})
            for q in ("kappa_t", "kappa_r", "f1"):
                ratio = h[q][i] / h[q][0]
                row[f"{q}_ratio_to_reference_min"] = float(ratio.min())
                row[f"{q}_ratio_to_reference_max"] = float(ratio.max())
        res["designs"][n] = row
    return res, designs


# --------------------------------------------------------------------------------------
# (c), (d) constructions on the optimum geometry (Ch. 6)
# --------------------------------------------------------------------------------------

EIGHT_PLY = [0, 90, 90, 0, 0, 90, 90, 0]  # [0/90/90/0] twice: the thesis's "eight layers"


def eight_ply_distal() -> dict:
    """The distal three-tube construction (Ø 30 mm LTM25) with eight plies [0/90/90/0]₂
    instead of four, everything else as the preset "three-tubes" (an interchange dict)."""
    spec = construction_presets()["distal"]["three-tubes"].model_dump(mode="json")
    for m in spec["members"]:
        m["section"]["layup"] = list(EIGHT_PLY)
    spec["description"] = "three LTM25 tubes of 30 mm outer diameter, [0/90/90/0]2 (eight plies)"
    return spec


def construction_table(base: SMGDesign, combos: list[tuple[str, str, object, object]], st: Settings) -> list[dict]:
    """Whole-robot figures of constructions on one geometry: per (label, description,
    proximal, distal) (preset names or Π-joint dicts): κ_t, κ_r at the reference pose and
    their cycle minima, f1 at the reference pose and its cycle minimum (massless and lumped
    members), the moving mass and one joint's mass."""
    designs = []
    for label, _, prox, dist in combos:
        d = with_construction(with_construction(base, "proximal", prox), "distal", dist)
        designs.append(SMGDesign.model_validate(dict(d.to_interchange(), name=label)))
    s0 = evaluate_stiffness(designs)
    f0 = natural_frequencies(designs)
    f0l = natural_frequencies(designs, lumped=True)
    h = cycle_histories(designs, st.cycle)
    hl = natural_frequencies(designs, cycle=st.cycle, lumped=True).frequencies_hz[..., 0]
    masses = joint_masses(DesignBatch.from_designs(designs))
    rows = []
    for i, (label, desc, _, _) in enumerate(combos):
        mm = moving_mass(designs[i])
        rows.append({
            "label": label, "description": desc,
            "kappa_t_N": float(s0.kappa_t[i, 0]), "kappa_r_Nm": float(s0.kappa_r[i, 0]),
            "kappa_t_cycle_min_N": float(h["kappa_t"][i].min()), "kappa_r_cycle_min_Nm": float(h["kappa_r"][i].min()),
            "f1_ref_Hz": float(f0.frequencies_hz[i, 0, 0]), "f1_ref_lumped_Hz": float(f0l.frequencies_hz[i, 0, 0]),
            "f1_cycle_min_Hz": float(h["f1"][i].min()), "f1_cycle_min_lumped_Hz": float(hl[i].min()),
            "moving_mass_kg": mm["total"], "proximal_joint_kg": float(masses[i, 0]),
            "distal_joint_kg": float(masses[i, 1]),
            "distal_clamped_diagonal": clamped_diagonal(designs[i], "distal"),
            "proximal_clamped_diagonal": clamped_diagonal(designs[i], "proximal"),
        })
    return rows


def item_c(opt: SMGDesign, st: Settings) -> dict:
    eight = eight_ply_distal()
    out = {}
    for geo, base in (("optimum", opt), ("reference", preset())):
        out[geo] = construction_table(base, [
            ("aluminium bars", "four Ø 12 mm aluminium bars (the reference)", "aluminium-frames",
             "four-aluminium-bars"),
            ("tubes, 4 plies", "three Ø 30 mm LTM25 tubes [0/90/90/0]", "aluminium-frames", "three-tubes"),
            ("tubes, 8 plies", "three Ø 30 mm LTM25 tubes [0/90/90/0]2", "aluminium-frames", eight),
        ], st)
    return {"proximal": "aluminium-frames (the simplified model of the optimisation)", "layup_8": EIGHT_PLY,
            "tables": out}


def item_d(opt: SMGDesign, st: Settings, out: Path) -> dict:
    combos = [
        ("simplified model", "aluminium frames + four aluminium bars (Fig. 5.2's model)", "aluminium-frames",
         "four-aluminium-bars"),
        ("Fig. 6.6", "three composite tubes + four aluminium bars", "three-tubes", "four-aluminium-bars"),
        ("Fig. 6.7", "three composite tubes + three composite tubes (4 plies)", "three-tubes", "three-tubes"),
        ("Fig. 6.7, 8-ply distal", "three composite tubes + three 8-ply composite tubes", "three-tubes",
         eight_ply_distal()),
    ]
    rows = construction_table(opt, combos, st)
    designs = []
    for label, _, prox, dist in combos[1:3]:
        d = with_construction(with_construction(opt, "proximal", prox), "distal", dist)
        designs.append(SMGDesign.model_validate(dict(d.to_interchange(), name=label)))
    h = cycle_histories(designs, st.cycle)
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for i, d in enumerate(designs):
        for j, key in enumerate(("kappa_t", "kappa_r", "f1")):
            ax[j].plot(h["t"], h[key][i], label=d.name)
    for j, lab in enumerate(("κ_t (N)", "κ_r (N·m)", "f1 (Hz), massless members")):
        ax[j].set_xlabel("t (s)")
        ax[j].set_ylabel(lab)
    ax[0].legend(fontsize=8)
    fig.suptitle("the layouts of Figs. 6.6 and 6.7 on the optimum geometry, along the test cycle")
    fig.tight_layout()
    fig.savefig(out / "layouts-6-6-6-7.png", dpi=110)
    plt.close(fig)
    return {"rows": rows}


# --------------------------------------------------------------------------------------
# (e) sensitivities and elasticities at the optimum
# --------------------------------------------------------------------------------------

def joint_scaling_elasticities(design: SMGDesign, samples: int, h: float = 1e-4) -> np.ndarray:
    """(1/κ) dκ/ds of κ_t, κ_r when every entry of one kind of Π-joint (proximal or distal,
    both limbs) is scaled by s (a stiffer material: E, G × s), by central differences of the
    evaluator's path: (2 indices, 2 joints, samples), dimensionless.  κ is homogeneous of
    degree 1 in the springs, so the two joints' values sum to 1."""
    post = postures(design, None, samples)
    g = post.sub.geometry.map(lambda a: np.asarray(a)[:, None])
    springs, _ = pi_joints_at(post)
    out = np.zeros((2, 2, samples))
    for jt in range(2):
        vals = []
        for sign in (1, -1):
            sp = list(springs)
            sp[jt] = springs[jt] * (1 + sign * h)
            idx = stiffness_indices(cartesian_stiffness_from_springs(g, post.sub_theta, post.sub_poses, sp))
            vals.append(np.stack([idx.kappa_t[0], idx.kappa_r[0]]))
        base = stiffness_indices(cartesian_stiffness_from_springs(g, post.sub_theta, post.sub_poses, springs))
        out[:, jt] = (vals[0] - vals[1]) / (2 * h * np.stack([base.kappa_t[0], base.kappa_r[0]]))
    return out


def item_e(opt: SMGDesign, st: Settings, out: Path) -> dict:
    r = stiffness_elasticities(opt, cycle=st.cycle)
    scaling = joint_scaling_elasticities(opt, st.cycle)
    t = cycle_times(st.cycle)
    # a construction change acts on both limbs alike: derivatives and elasticities of both limbs summed
    dkt, dkr = r.dkappa_t[0].sum(1), r.dkappa_r[0].sum(1)  # (n, 2 joints, 6)
    et, er = r.elasticity_t[0].sum(1), r.elasticity_r[0].sum(1)
    joints = ("proximal", "distal")
    fig, ax = plt.subplots(2, 4, figsize=(16, 6.5), sharex=True)
    for jt in range(2):
        for q, (dk, idx, unit) in enumerate(((dkt, "t", ("1/m", "m")), (dkr, "r", ("1 (N·m/(N·m/rad))", "m²")))):
            for part in range(2):
                axis = ax[jt, 2 * q + part]
                for a in range(3 * part, 3 * part + 3):
                    axis.plot(t, dk[:, jt, a], label=AXES[a])
                axis.set_title(f"∂κ_{idx}/∂k ({joints[jt]}), {unit[part]}", fontsize=9)
                axis.legend(fontsize=7)
                if jt == 1:
                    axis.set_xlabel("t (s)")
    fig.suptitle("sensitivities (6.1) at the optimum, both limbs' entries changed together (thesis Figs. 6.2, 6.3)")
    fig.tight_layout()
    fig.savefig(out / "sensitivities-optimum.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    for jt in range(2):
        for q, (e, idx) in enumerate(((et, "t"), (er, "r"))):
            for a in range(6):
                ax[jt, q].plot(t, e[:, jt, a], label=AXES[a], ls="-" if a < 3 else "--")
            ax[jt, q].set_title(f"(k/κ_{idx}) ∂κ_{idx}/∂k, {joints[jt]} Π-joints (both limbs)", fontsize=10)
            ax[jt, q].legend(fontsize=7, ncol=2)
            ax[jt, q].axhline(0, color="k", lw=0.5)
    for q in range(2):
        ax[1, q].set_xlabel("t (s)")
    fig.suptitle("elasticities of κ_t and κ_r at the optimum along the test cycle (dimensionless)")
    fig.tight_layout()
    fig.savefig(out / "elasticities-optimum.png", dpi=110)
    plt.close(fig)
    header = ["t_s"] + [f"eps_{i}[{j},{a}]" for i in "tr" for j in joints for a in AXES]
    _write_csv(out / "elasticities-optimum.csv", header,
               [[t[n]] + [e[n, jt, a] for e in (et, er) for jt in range(2) for a in range(6)] for n in range(t.size)])
    header = ["t_s"] + [f"dkappa_{i}[{j},{a}]" for i in "tr" for j in joints for a in AXES]
    _write_csv(out / "sensitivities-optimum.csv", header,
               [[t[n]] + [d[n, jt, a] for d in (dkt, dkr) for jt in range(2) for a in range(6)] for n in range(t.size)])
    table = []
    for i, e in (("t", et), ("r", er)):
        for jt in range(2):
            for a in range(6):
                table.append({"index": f"kappa_{i}", "joint": joints[jt], "entry": AXES[a],
                              "k_at_pick": float(r.k[0, 0, 0, jt, a]),
                              "elasticity_at_pick": float(e[0, jt, a]),
                              "elasticity_mid_cycle": float(e[np.argmin(np.abs(t - 0.125)), jt, a]),
                              "elasticity_max_abs": float(np.abs(e[:, jt, a]).max()),
                              "elasticity_mean": float(e[:, jt, a].mean())})
    sums = {f"sum_diag_elasticities_{i}": [float(e[:, :, :].sum(axis=(1, 2)).min()),
                                           float(e[:, :, :].sum(axis=(1, 2)).max())]
            for i, e in (("t", et), ("r", er))}
    scal = {f"kappa_{i}": {j: {"at_pick": float(scaling[q, jt, 0]),
                                "mid_cycle": float(scaling[q, jt, np.argmin(np.abs(t - 0.125))]),
                                "min": float(scaling[q, jt].min()), "max": float(scaling[q, jt].max())}
                            for jt, j in enumerate(joints)} for q, i in enumerate("tr")}
    scal["max_abs_sum_minus_one"] = float(np.abs(scaling.sum(1) - 1).max())
    return {"design": opt.name, "samples": st.cycle, "table": table, **sums, "whole_joint_scaling": scal}


# --------------------------------------------------------------------------------------
# (f) workspace of the optimum (Fig. 5.8)
# --------------------------------------------------------------------------------------

def workspace_points(design: SMGDesign, spacing: float) -> np.ndarray:
    """Grid points P (m, φ = 0) reached by both limbs within the workspace limits (MODEL.md
    §9, `model.smg.workspace`): (n, 3), cell centres of a cubic grid of the given spacing."""
    g = DesignBatch.from_designs(design).geometry.map(lambda a: float(np.asarray(a)[0]))
    reach = g.l1 + g.w_II + g.l2 + g.l3 + g.a_I + g.a_II
    xs = np.arange(-reach, g.l0 + reach, spacing) + spacing / 2
    ys = np.arange(-reach, reach, spacing) + spacing / 2
    zs = np.arange(g.a1 + g.h, g.a1 + g.h + g.l2 + g.l3, spacing) + spacing / 2
    xx, yy = np.meshgrid(xs, ys, indexing="ij")
    pts = []
    for z in zs:
        pose = np.stack([xx.ravel(), yy.ravel(), np.full(xx.size, z), np.zeros(xx.size)], -1)
        theta, ok = inverse_kinematics(g, pose)
        good = ok.all(-1) & within_limits(g, theta, default_limits()).all(-1)
        pts.append(pose[good, :3])
    return np.concatenate(pts, 0)


def item_f(opt: SMGDesign, st: Settings, out: Path) -> dict:
    res = {}
    for name, d in (("optimum", opt), ("reference", preset())):
        g = DesignBatch.from_designs(d).geometry
        vol = float(workspace_volume(g)[0])
        p = workspace_points(d, st.grid_m)
        ext = p.max(0) - p.min(0) + st.grid_m
        res[name] = {"volume_m3": vol, "grid_volume_m3": float(p.shape[0] * st.grid_m**3), "grid_m": st.grid_m,
                     "extent_x_m": float(ext[0]), "extent_y_m": float(ext[1]), "extent_z_m": float(ext[2]),
                     "z_range_m": [float(p[:, 2].min() - st.grid_m / 2), float(p[:, 2].max() + st.grid_m / 2)],
                     "over_quattro": vol / QUATTRO_M3}
        if name == "optimum":
            fig, ax = plt.subplots(1, 2, figsize=(12, 4.8))
            for k, (j, lab) in enumerate(((1, "Y (m)"), (2, "Z (m, down)"))):
                edges = [np.arange(p[:, c].min() - st.grid_m, p[:, c].max() + 2 * st.grid_m, st.grid_m) for c in (0, j)]
                hist, ex, ey = np.histogram2d(p[:, 0], p[:, j], bins=edges)
                im = ax[k].pcolormesh(ex, ey, np.where(hist > 0, hist * st.grid_m, np.nan).T, shading="auto")
                ax[k].set_xlabel("X (m)")
                ax[k].set_ylabel(lab)
                ax[k].set_aspect("equal")
                fig.colorbar(im, ax=ax[k], shrink=0.8, label="depth of the workspace (m)")
            ax[0].set_title("top view (φ = 0)")
            ax[1].set_title("front view")
            ax[1].invert_yaxis()
            fig.suptitle(f"workspace of the optimum: {vol:.3f} m³, {ext[0]:.2f} × {ext[1]:.2f} × {ext[2]:.2f} m "
                         f"(thesis Fig. 5.8)")
            fig.tight_layout()
            fig.savefig(out / "workspace-optimum.png", dpi=110)
            plt.close(fig)
    res["thesis"] = dict(THESIS_FIG58, quattro_m3=QUATTRO_M3)
    return res


# --------------------------------------------------------------------------------------

def run(st: Settings, out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    ref = preset()
    results = {"settings": st.__dict__, "joint_names": list(JOINT_NAMES)}
    results["a_uu_singularity"] = item_a(ref, st, out)
    results["b_lambda_mu"] = item_b(ref, st, out)
    rows = thesis_front(st)
    _write_csv(out / "front.csv", list(rows[0]), [list(r.values()) for r in rows])
    results["g_designs_abc"], designs = item_g(rows, st, out)
    opt = SMGDesign.model_validate(dict(designs["c"].to_interchange(), name="optimum (design (c))"))
    results["optimum"] = {k: results["g_designs_abc"]["designs"]["c"][k]
                          for k in ("l0", "l2", "l3", "w_II", "a_II", "theta2_deg", "theta3_deg")}
    results["c_distal_variants"] = item_c(opt, st)
    results["d_layouts"] = item_d(opt, st, out)
    results["e_elasticities"] = item_e(opt, st, out)
    results["f_workspace"] = item_f(opt, st, out)
    (out / "optimum-design.json").write_text(json.dumps(opt.to_interchange(), indent=2), encoding="utf-8")
    results["elapsed_s"] = time.perf_counter() - t0
    (out / "results.json").write_text(json.dumps(results, indent=2, default=_f), encoding="utf-8")
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.thesis_items", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse samples and a short optimiser run (a smoke run)")
    ap.add_argument("--out", type=Path, default=None, help="output directory")
    args = ap.parse_args(argv)
    st = QUICK if args.quick else FULL
    out = args.out or (OUT / "quick" if args.quick else OUT)
    res = run(st, out)
    print(f"wrote {out} in {res['elapsed_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
