"""`smg analyze`: every analysis of one design along its test cycle, written to a folder.

Files: PNG plots (cycle, torques, joint forces and moments, stiffness indices,
frequencies, harmonics, sensitivities), `cycle.csv` and `joints.csv` time histories and
`analysis.json` (summary and the same histories).  The numbers come from `model/`; this
module only gathers them and writes them.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from model import SMGDesign, evaluate_stiffness
from model.cycle import cycle_profile, cycle_times
from model.fourier import MOTIONS, cycle_harmonics, resonance_check
from model.smg.constraint_wrenches import ACTUATOR_NAMES, JOINT_NAMES, constraint_wrench_analysis
from model.smg.constructions import AXES, moving_mass
from model.smg.dynamics import natural_frequencies
from model.smg.sensitivity import stiffness_sensitivity

from .files import json_safe, temporary_name

__all__ = ["analyze", "write_analysis"]

N_FREQ = 6


def analyze(design: SMGDesign, samples: int = 101) -> dict:
    """All analyses of `design` along its cycle, as arrays (see the keys)."""
    t = cycle_times(samples)
    stiff = evaluate_stiffness(design, cycle=samples)
    freq = natural_frequencies(design, cycle=samples)
    bad = ~(np.asarray(stiff.ok[0], dtype=bool) & np.asarray(freq.ok[0], dtype=bool))
    if bad.any():  # the summary's extremes are over the whole cycle
        i = int(np.argmax(bad))
        why = str(stiff.reason[0][i] or freq.reason[0][i] or "a value is not finite")
        raise ValueError(f"design {design.name!r}: the cycle cannot be analysed at t = {t[i]:.4f} s "
                         f"(sample {i + 1} of {samples}): {why}")
    cw = constraint_wrench_analysis(design, samples=samples)
    sens = stiffness_sensitivity(design, cycle=samples)
    harm = cycle_harmonics()
    lowest = float(np.nanmin(freq.frequencies_hz[0, :, 0]))
    res = resonance_check(freq.frequencies_hz[0, :, :N_FREQ], harm)
    return {
        "t": t, "profile": cycle_profile(t), "stiffness": stiff, "frequencies": freq, "wrenches": cw,
        "sensitivity": sens, "harmonics": harm, "resonance": res, "lowest_frequency_hz": lowest,
        "moving_mass": moving_mass(design),
    }


def _summary(design: SMGDesign, a: dict) -> dict:
    s, f, cw, h = a["stiffness"], a["frequencies"], a["wrenches"], a["harmonics"]
    i_kt, i_kr = int(np.nanargmin(s.kappa_t[0])), int(np.nanargmin(s.kappa_r[0]))
    i_f = int(np.nanargmin(f.frequencies_hz[0, :, 0]))
    res = a["resonance"]
    return {
        "design": design.name,
        "samples": len(a["t"]),
        "all_poses_ok": bool(s.ok.all()),
        "kappa_t_min_N": float(s.kappa_t[0, i_kt]), "kappa_t_min_at_s": float(a["t"][i_kt]),
        "kappa_r_min_Nm": float(s.kappa_r[0, i_kr]), "kappa_r_min_at_s": float(a["t"][i_kr]),
        "lowest_frequency_hz": float(f.frequencies_hz[0, i_f, 0]), "lowest_frequency_at_s": float(a["t"][i_f]),
        "singularity_margin_min_deg": float(np.nanmin(s.singularity_margin_deg[0])),
        "max_abs_shear_deg": float(np.nanmax(np.abs(s.shear_deg[0]))),
        "peak_actuator_torque_Nm": dict(zip(ACTUATOR_NAMES, np.max(np.abs(cw.tau[0]), axis=0).tolist())),
        "peak_joint_force_N": dict(zip(JOINT_NAMES, cw.peak_force[0].tolist())),
        "peak_joint_moment_Nm": dict(zip(JOINT_NAMES, cw.peak_moment[0].tolist())),
        "power_balance_max_error_W": float(np.max(np.abs(cw.actuator_power - cw.energy_rate))),
        "harmonics_needed": dict(zip(MOTIONS, h.needed.tolist())), "harmonics_tolerance": h.tol,
        "resonance_at_lowest_frequency": {
            "harmonic": int(res["harmonic"][i_f, 0]),
            **{m: float(res[m][i_f, 0]) for m in MOTIONS},
        },
        "moving_mass_kg": a["moving_mass"],
        "assumptions": "rigid links for the wrenches (isoconstrained RΠΠSRΠΠR: limb I's WB–MP revolute "
                       "replaced by a spherical joint); the platform turns by φ = ψ/ρ through an ideal, "
                       "massless gear stage; massless Π-joint members for the frequencies",
    }


def _histories(a: dict) -> tuple[list[str], np.ndarray, list[str], np.ndarray]:
    s, f, cw, sens = a["stiffness"], a["frequencies"], a["wrenches"], a["sensitivity"]
    cols = ["t", "x", "y", "z", "phi"]
    data = [a["t"], *s.poses[0].T]
    for j, limb in enumerate(("I", "II")):
        for k in range(4):
            cols.append(f"theta_{limb}{k + 1}")
            data.append(s.theta[0, :, j, k])
    cols += list(ACTUATOR_NAMES)
    data += list(cw.tau[0].T)
    cols += ["kappa_t", "kappa_r", "lambda_min_K22", "lambda_min_K11", "singularity_margin_deg"]
    data += [s.kappa_t[0], s.kappa_r[0], s.lambda_min_k22[0], s.lambda_min_k11[0], s.singularity_margin_deg[0]]
    for j, limb in enumerate(("I", "II")):
        for k, joint in enumerate(("proximal", "distal")):
            cols.append(f"shear_{limb}_{joint}_deg")
            data.append(s.shear_deg[0, :, j, k])
    cols += [f"f{i + 1}_hz" for i in range(N_FREQ)]
    data += list(f.frequencies_hz[0, :, :N_FREQ].T)
    for name, arr in (("dkappa_t", sens.dkappa_t), ("dkappa_r", sens.dkappa_r)):
        for j, limb in enumerate(("I", "II")):
            for k, joint in enumerate(("proximal", "distal")):
                for ax_i, ax in enumerate(AXES):
                    cols.append(f"{name}_d{limb}_{joint}_{ax}")
                    data.append(arr[0, :, j, k, ax_i])
    jcols = ["t"]
    jdata = [a["t"]]
    for i, name in enumerate(JOINT_NAMES):
        for c, comp in enumerate(("mx", "my", "mz", "fx", "fy", "fz")):
            jcols.append(f"{name}_{comp}")
            jdata.append(cw.joint_wrench[0, :, i, c])
    return cols, np.column_stack(data), jcols, np.column_stack(jdata)


def _write_csv(path: Path, cols, rows) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{v:.10g}" for v in r])


def write_analysis(design: SMGDesign, out: Path, samples: int = 101) -> dict:
    """Run :func:`analyze` and write the plots, CSV and JSON into `out` (created).

    Files are written under temporary names and renamed at the end, so that a failure
    leaves no half-written result.
    """
    from . import plots

    a = analyze(design, samples)
    out.mkdir(parents=True, exist_ok=True)
    summary = _summary(design, a)
    cols, rows, jcols, jrows = _histories(a)
    written = {}

    def stage(name):  # everything under temporary names first, renamed together at the end
        written[name] = temporary_name(out / name)
        return written[name]

    _write_csv(stage("cycle.csv"), cols, rows)
    _write_csv(stage("joints.csv"), jcols, jrows)
    h = a["harmonics"]
    doc = {"summary": summary, "cycle": dict(zip(cols, rows.T.tolist())), "joints": dict(zip(jcols, jrows.T.tolist())),
           "harmonics": {m: h.amplitude[i, :64].tolist() for i, m in enumerate(MOTIONS)}}
    stage("analysis.json").write_text(json.dumps(json_safe(doc), indent=1), encoding="utf-8")
    for name, fig in plots.all_figures(a).items():
        fig.savefig(stage(name), dpi=110, format="png")
        plots.close(fig)
    for name, tmp in written.items():
        tmp.replace(out / name)
    return summary
