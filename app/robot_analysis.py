"""`smg analyze` for a Delta or a general robot description: the analyses along the test
cycle (MODEL.md §7; without rotation for a translational platform), written to a folder.

Files: `stiffness.png` (κ_t, κ_r), `frequencies.png` (the six lowest), `torques.png` (the
actuators' efforts by rigid-body inverse dynamics, gravity included), `cycle.png` (the motion
profile), `cycle.csv` (t, pose, joint variables, indices, frequencies, efforts) and `analysis.json`
(summary and the same histories).  The numbers come from `model.robots`; this module only
gathers and writes them, under temporary names renamed together at the end.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from model.cycle import cycle_profile, cycle_times
from model.fourier import MOTIONS, cycle_harmonics, resonance_check
from model.robot.analysis import as_compiled, robot_cycle_trajectory
from model.robot.dynamics import robot_inverse_dynamics
from model.robots import as_description, frequencies, stiffness

from .analysis import _write_csv
from .files import json_safe, temporary_name

__all__ = ["analyze_robot", "write_robot_analysis"]

N_FREQ = 6


def _joint_variables(res) -> tuple[list[str], list[np.ndarray]]:
    if hasattr(res, "theta") and not hasattr(res, "q"):
        return [f"theta_{k + 1}" for k in range(3)], [res.theta[0, :, k] for k in range(3)]
    cols, data = [], []
    for li, q in enumerate(res.q):
        for v in range(q.shape[-1]):
            cols.append(f"q_limb{li + 1}_{v + 1}")
            data.append(q[0, :, v])
    return cols, data


def analyze_robot(design, samples: int = 101) -> dict:
    """Stiffness, frequencies and the resonance check of `design` along its cycle."""
    t = cycle_times(samples)
    s = stiffness(design, cycle=samples)
    f = frequencies(design, cycle=samples)
    harm = cycle_harmonics()
    res = resonance_check(f.frequencies_hz[0, :, :N_FREQ], harm)
    robot = as_compiled(as_description(design))
    dyn = robot_inverse_dynamics(robot, *robot_cycle_trajectory(robot, samples))
    return {"t": t, "profile": cycle_profile(t), "stiffness": s, "frequencies": f, "harmonics": harm,
            "resonance": res, "dynamics": dyn}


def _summary(design, a: dict) -> dict:
    s, f = a["stiffness"], a["frequencies"]
    ok = s.ok[0] & f.ok[0]
    if not ok.any():
        raise ValueError("no pose of the cycle can be evaluated: " + str(s.reason[0, 0]))
    pick = lambda v: int(np.nanargmin(np.where(ok, v, np.nan)))  # noqa: E731
    i_kt, i_kr, i_f = pick(s.kappa_t[0]), pick(s.kappa_r[0]), pick(f.frequencies_hz[0, :, 0])
    out = {"design": design.name, "robot": design.robot, "samples": len(a["t"]), "all_poses_ok": bool(ok.all()),
           "kappa_t_min_N": float(s.kappa_t[0, i_kt]), "kappa_t_min_at_s": float(a["t"][i_kt]),
           "kappa_t_max_N": float(np.nanmax(s.kappa_t[0])),
           "kappa_r_min_Nm": float(s.kappa_r[0, i_kr]), "kappa_r_min_at_s": float(a["t"][i_kr]),
           "kappa_r_max_Nm": float(np.nanmax(s.kappa_r[0])),
           "lowest_frequency_hz": float(f.frequencies_hz[0, i_f, 0]), "lowest_frequency_at_s": float(a["t"][i_f]),
           "resonance_at_lowest_frequency": {"harmonic": int(a["resonance"]["harmonic"][i_f, 0]),
                                             **{m: float(a["resonance"][m][i_f, 0]) for m in MOTIONS}},
           "unreachable": [str(r) for r in s.reason[0] if r][:5],
           "peak_actuator_effort": dict(zip(a["dynamics"].actuators,
                                            np.nanmax(np.abs(a["dynamics"].tau[0]), axis=0).tolist())),
           "actuator_effort_units": "N·m for a revolute, N for a prismatic joint",
           "assumptions": "massless members for the frequencies; the platform's motion type decides whether the "
                          "cycle turns it (3T: no rotation)"}
    if design.robot == "delta":
        from model.delta.analysis import delta_moving_mass

        out["moving_mass_kg"] = delta_moving_mass(design)
    return out


def write_robot_analysis(design, out: Path, samples: int = 101) -> dict:
    """Run :func:`analyze_robot` and write the plots, CSV and JSON into `out` (created)."""
    from . import plots

    a = analyze_robot(design, samples)
    summary = _summary(design, a)
    s, f = a["stiffness"], a["frequencies"]
    keys = list(("x", "y", "z", "phi", "rx", "ry", "rz")[: s.poses.shape[-1]]) if s.poses.shape[-1] != 6 else \
        ["x", "y", "z", "rx", "ry", "rz"]
    jcols, jdata = _joint_variables(s)
    dyn = a["dynamics"]
    cols = ["t", *keys, *jcols, "kappa_t", "kappa_r", "lambda_min_K22", "lambda_min_K11",
            *[f"f{i + 1}_hz" for i in range(N_FREQ)], *[f"tau_{n}" for n in dyn.actuators]]
    data = [a["t"], *s.poses[0].T, *jdata, s.kappa_t[0], s.kappa_r[0], s.lambda_min_k22[0], s.lambda_min_k11[0],
            *f.frequencies_hz[0, :, :N_FREQ].T, *dyn.tau[0].T]
    rows = np.column_stack(data)
    out.mkdir(parents=True, exist_ok=True)
    written = {}

    def stage(name):
        written[name] = temporary_name(out / name)
        return written[name]

    _write_csv(stage("cycle.csv"), cols, rows)
    doc = {"summary": summary, "cycle": dict(zip(cols, rows.T.tolist()))}
    stage("analysis.json").write_text(json.dumps(json_safe(doc), indent=1), encoding="utf-8")
    figures = {"stiffness.png": plots._stiffness(a), "frequencies.png": plots._frequencies(a),
               "torques.png": plots.efforts(a["t"], dyn.tau[0], dyn.actuators), "cycle.png": plots._cycle(a)}
    for name, fig in figures.items():
        fig.savefig(stage(name), dpi=110, format="png")
        plots.close(fig)
    for name, tmp in written.items():
        tmp.replace(out / name)
    return summary
