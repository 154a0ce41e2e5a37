"""`smg stiffness` and `smg frequencies` for a Delta design: the same documented rows as
for the SMG (`results[].K`, `kappa_t`, `kappa_r`, `reachable`, `reason`, the joint angles)."""

from __future__ import annotations

import math

import numpy as np

from model.delta import DeltaDesign, delta_frequencies, delta_stiffness
from model.test_cycle import cycle_times

__all__ = ["delta_stiffness_rows", "delta_frequency_rows", "delta_table"]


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
