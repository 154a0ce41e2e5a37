"""`smg stiffness` and `smg frequencies` for a Delta design or a general robot description:
the same documented rows as for the SMG (`results[].K`, `kappa_t`, `kappa_r`, `reachable`,
`reason`, the joint variables: a Delta's `theta`, a description's `q` per limb)."""

from __future__ import annotations

import math

import numpy as np

from model.cycle import cycle_times
from model.delta import DeltaDesign, delta_frequencies, delta_stiffness
from model.robot import RobotDescription, robot_frequencies, robot_stiffness

__all__ = ["delta_stiffness_rows", "delta_frequency_rows", "delta_table", "stiffness_rows", "frequency_rows",
           "table", "pose_keys"]


def pose_keys(design) -> tuple[str, ...]:
    if isinstance(design, RobotDescription):
        return {"3T": ("x", "y", "z"), "3T1R": ("x", "y", "z", "phi"),
                "6": ("x", "y", "z", "rx", "ry", "rz")}[design.platform.motion]
    return ("x", "y", "z")


def stiffness_rows(design, poses, cycle: int | None) -> list[dict]:
    """Rows for a Delta (its closed-form path) or a general description."""
    if isinstance(design, DeltaDesign):
        return delta_stiffness_rows(design, poses, cycle)
    res = robot_stiffness(design, np.array(poses) if poses else None, cycle=cycle)
    times = cycle_times(cycle) if cycle is not None else None
    keys = pose_keys(design)
    rows = []
    for i in range(res.poses.shape[1]):
        ok = bool(res.ok[0, i])
        row = {"pose": dict(zip(keys, map(float, res.poses[0, i]))), "reachable": ok,
               "K": res.K[0, i].tolist() if ok else None,
               "kappa_t": _num(res.kappa_t[0, i]), "kappa_r": _num(res.kappa_r[0, i]),
               "lambda_min_K22": _num(res.lambda_min_k22[0, i]), "lambda_min_K11": _num(res.lambda_min_k11[0, i]),
               "q": [[_num(v) for v in q[0, i]] for q in res.q],
               "reason": str(res.reason[0, i]) or None}
        if times is not None:
            row = {"t": float(times[i]), **row}
        rows.append(row)
    return rows


def frequency_rows(design, poses, lumped: bool) -> list[dict]:
    if isinstance(design, DeltaDesign):
        return delta_frequency_rows(design, poses, lumped)
    res = robot_frequencies(design, np.array(poses) if poses else None, lumped=lumped)
    keys = pose_keys(design)
    return [{"pose": dict(zip(keys, map(float, res.poses[0, i]))), "reachable": bool(res.ok[0, i]),
             "frequencies_hz": [_num(f) for f in res.frequencies_hz[0, i]] if res.ok[0, i] else None,
             "coordinates": res.coordinates, "reason": str(res.reason[0, i]) or None}
            for i in range(res.poses.shape[1])]


def table(rows: list[dict]) -> str:
    """The text table of `smg stiffness` for a Delta or a description."""
    if rows and "theta_deg" in rows[0]:
        return delta_table(rows)
    lines = [f"{'t[s]':>6} {'pose':<30} {'κ_t [N]':>12} {'κ_r [N·m]':>12}  note"]
    for r in rows:
        t = f"{r['t']:6.3f}" if "t" in r else f"{'':6}"
        pose = ", ".join(f"{v:.4f}" for v in r["pose"].values())
        if r["reachable"]:
            lines.append(f"{t} {pose:<30} {r['kappa_t']:12.6g} {r['kappa_r']:12.6g}")
        else:
            lines.append(f"{t} {pose:<30} {'':12} {'':12}  {r['reason']}")
    return "\n".join(lines)


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def delta_stiffness_rows(design: DeltaDesign, poses, cycle: int | None) -> list[dict]:
    """Result rows at `poses` ((x, y, z) or (x, y, z, 0)) or along `cycle` samples."""
    res = delta_stiffness(design, np.array(poses) if poses else None, cycle=cycle)
    times = cycle_times(cycle) if cycle is not None else None
    rows = []
    for i in range(res.poses.shape[1]):
        ok = bool(res.ok[0, i])
        row = {
            "pose": dict(zip(("x", "y", "z"), map(float, res.poses[0, i]))),
            "reachable": ok,
            "K": res.K[0, i].tolist() if ok else None,
            "kappa_t": _num(res.kappa_t[0, i]),
            "kappa_r": _num(res.kappa_r[0, i]),
            "lambda_min_K22": _num(res.lambda_min_k22[0, i]),
            "lambda_min_K11": _num(res.lambda_min_k11[0, i]),
            "theta": [_num(v) for v in res.theta[0, i]],
            "theta_deg": [_num(math.degrees(v)) if math.isfinite(v) else None for v in res.theta[0, i]],
            "reason": str(res.reason[0, i]) or None,
        }
        if times is not None:
            row = {"t": float(times[i]), **row}
        rows.append(row)
    return rows


def delta_frequency_rows(design: DeltaDesign, poses, lumped: bool) -> list[dict]:
    res = delta_frequencies(design, np.array(poses) if poses else None, lumped=lumped)
    return [{"pose": dict(zip(("x", "y", "z"), map(float, res.poses[0, i]))), "reachable": bool(res.ok[0, i]),
             "frequencies_hz": [float(f) for f in res.frequencies_hz[0, i]] if res.ok[0, i] else None,
             "reason": str(res.reason[0, i]) or None} for i in range(res.poses.shape[1])]


def delta_table(rows: list[dict]) -> str:
    head = f"{'t[s]':>6} {'x':>7} {'y':>7} {'z':>7} {'κ_t [N]':>12} {'κ_r [N·m]':>12} " \
           f"{'θ1[°]':>7} {'θ2[°]':>7} {'θ3[°]':>7}  note"
    lines = [head]
    for r in rows:
        p = r["pose"]
        t = f"{r['t']:6.3f}" if "t" in r else f"{'':6}"
        if r["reachable"]:
            th = " ".join(f"{v:7.2f}" for v in r["theta_deg"])
            lines.append(f"{t} {p['x']:7.4f} {p['y']:7.4f} {p['z']:7.4f} {r['kappa_t']:12.6g} {r['kappa_r']:12.6g} "
                         f"{th}")
        else:
            lines.append(f"{t} {p['x']:7.4f} {p['y']:7.4f} {p['z']:7.4f} {'':12} {'':12} {'':23}  {r['reason']}")
    return "\n".join(lines)
