"""Fidelity study: which assumption moves which result, against the thesis (Taghvaeipour 2012).

``python -m studies.fidelity [--quick] [--row ID] [--out DIR]`` regenerates every plot and
number of ``docs/fidelity.md`` and prints its tables (``--row ID`` prints one row of the
comparison table only; ``--quick`` uses fewer cycle samples and a short optimiser run).

Three results of the model run against the thesis's (Ch. 3 Fig. 3.11, Ch. 4 §4.6, Ch. 6):
where along the test cycle κ_t and the first natural frequency f1 are lowest, whether the
composite distal tubes lose to the aluminium bars, and which distal Π-joint entries the
indices are sensitive to.  Each assumption of MODEL.md that the thesis does not fix (the
platform's gear stage ρ, the reconstructed geometry a1, w_II, a_II, θ2, θ3, the sections, the
masses, the hinge locking, the short-side angle α) is swept here over a plausible range; for
every swept design the minima of κ_t (N, (3.49)), κ_r (N·m) and f1 (Hz, (4.64)) over the first
half of the cycle (t ∈ [0, 0.25] s; the second half is its mirror) are located.  t = 0.125 s
is mid-cycle, where the two limbs are coplanar.

Everything goes through the project's public functions (model.*, model.smg.*, optimizer.*);
nothing here changes the model.  Units: SI throughout (m, rad, N, kg, s, Hz); times in s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from model import SMGDesign, cycle_times, evaluate_stiffness, preset
from model.cycle import PERIOD
from model.fourier import cycle_harmonics
from model.smg.constructions import AXES, clamped_diagonal, moving_mass, with_construction
from model.smg.design import design_from_thesis_vector, thesis_link_lengths
from model.smg.dynamics import natural_frequencies
from model.smg.sensitivity import stiffness_sensitivity
from model.stiffness_indices import stiffness_improvement_index

__all__ = ["HALF", "MID", "Traces", "cycle_traces", "cycle_minima", "variant", "rebuilt", "Sweep", "SWEEPS",
           "run_sweep", "harmonics_counts", "construction_study", "sensitivity_study", "optimizer_study",
           "VARIANT_NAME", "clamped_distal_variant", "PROTOTYPE_VARIANT_NAME", "prototype_clamped_variant",
           "tube_break_even_diameter", "OPTIMUM_X", "main"]

HALF = PERIOD / 2  # s: end of the first half of the cycle (the place point)
MID = PERIOD / 4  # s: mid-cycle, limbs coplanar
#: a minimum within this distance of MID (s) counts as "at mid-cycle" (5 % of the half cycle)
MID_TOL = 0.0125
SAMPLES_FULL = 201  # (n − 1) divisible by 4, so that t = 0.125 s is sampled
SAMPLES_QUICK = 41
ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "fidelity"
#: the named variant design offered by the study (docs/fidelity/<name>.json)
VARIANT_NAME = "variant-clamped-distal"
#: the highest-SII design of the project's thesis run (README, "The thesis's optimisation"):
#: [l0 (m), θ2 (rad), θ3 (rad), w_II (m), a_II (m)], the "optimum geometry" of Ch. 6's comparison
OPTIMUM_X = (0.500, math.radians(93.76), math.radians(69.99), 0.100, 0.050)
#: per-variable mutation probability equivalent to "5 % of the children mutate" with 5 variables
PER_CHILD_AS_PER_VARIABLE = 1 - 0.95 ** (1 / 5)


# ---------------------------------------------------------------------------------------
# cycle traces and their minima
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Traces:
    """Along the cycle, for a batch of designs: t (n,) s; kappa_t (nd, n) N; kappa_r (nd, n) N·m;
    f1 (nd, n) Hz (NaN when not computed); margin (nd, n) deg from the parallel singularity;
    shear (nd, n) deg, the largest |shear| of the four Π-joints; ok (nd, n)."""

    t: np.ndarray
    kappa_t: np.ndarray
    kappa_r: np.ndarray
    f1: np.ndarray
    margin: np.ndarray
    shear: np.ndarray
    ok: np.ndarray


def cycle_traces(designs, samples: int = SAMPLES_QUICK, frequencies: bool = True, lumped: bool = False) -> Traces:
    """κ_t, κ_r (3.49), f1 (4.64) and the singularity margin of every design along its test cycle.

    designs: an SMGDesign or a list; samples: cycle instants t_i = 0.5 i/(n − 1) (n − 1 divisible
    by 4 puts a sample at mid-cycle); lumped: half of each member's mass on its end bodies.
    """
    if (samples - 1) % 4:
        raise ValueError("samples − 1 must be divisible by 4 (mid-cycle sampled)")
    designs = [designs] if isinstance(designs, SMGDesign) else list(designs)
    r = evaluate_stiffness(designs, cycle=samples)
    f1 = np.full(r.kappa_t.shape, np.nan)
    if frequencies:
        f1 = natural_frequencies(designs, cycle=samples, lumped=lumped).frequencies_hz[..., 0]
    shear = np.nanmax(np.abs(r.shear_deg.reshape(r.shear_deg.shape[:2] + (-1,))), axis=-1)
    return Traces(cycle_times(samples), r.kappa_t, r.kappa_r, f1, r.singularity_margin_deg, shear, r.ok)


def _minimum(t, v):
    """(t_min, v_min, v_mid) of one trace over the first half of the cycle (NaN if all NaN)."""
    half = t <= HALF + 1e-12
    tt, vv = t[half], v[half]
    if not np.any(np.isfinite(vv)):
        return math.nan, math.nan, math.nan
    i = int(np.nanargmin(vv))
    mid = int(np.argmin(np.abs(tt - MID)))
    return float(tt[i]), float(vv[i]), float(vv[mid])


def cycle_minima(tr: Traces) -> list[dict]:
    """Per design: where (t, s) and how low κ_t (N), κ_r (N·m), f1 (Hz) fall on the first half
    cycle, their values at mid-cycle, and whether the minimum is at mid-cycle (within MID_TOL);
    also the least singularity margin (deg) and the share of reachable samples."""
    out = []
    for i in range(tr.kappa_t.shape[0]):
        row = {}
        for key in ("kappa_t", "kappa_r", "f1"):
            tm, vm, vmid = _minimum(tr.t, getattr(tr, key)[i])
            row[key] = {"t_min": tm, "min": vm, "mid": vmid,
                        "mid_over_min": vmid / vm if vm and np.isfinite(vm) else math.nan,
                        "at_mid": bool(np.isfinite(tm) and abs(tm - MID) <= MID_TOL)}
        row["margin_min_deg"] = float(np.nanmin(tr.margin[i])) if np.any(tr.ok[i]) else math.nan
        row["reachable_fraction"] = float(np.mean(tr.ok[i]))
        out.append(row)
    return out


# ---------------------------------------------------------------------------------------
# variants of the reference design
# ---------------------------------------------------------------------------------------
def variant(base: SMGDesign | None = None, **changes) -> SMGDesign:
    """`base` (default: the reference) with interchange fields changed; keys are paths with
    "__" between levels, e.g. ``variant(distal__locked_hinges="all")``,
    ``variant(geometry__rotation_ratio=4.0)``.  Validated as any design file."""
    d = (base or preset()).to_interchange()
    for path, value in changes.items():
        keys = path.split("__")
        node = d
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        node[keys[-1]] = value
    return SMGDesign.model_validate(d)


def _reference_angles(design: SMGDesign) -> tuple[float, float]:
    """(θ2, θ3) (rad) of limb I at the design's reference pose."""
    th = evaluate_stiffness(design).theta[0, 0, 0]
    return float(th[1]), float(th[2])


def rebuilt(base: SMGDesign | None = None, theta2=None, theta3=None, **geometry) -> SMGDesign:
    """A design with geometry fields changed (a1, h, l1, w_II, a_II, l0) and l2, l3 rebuilt by
    (5.8–5.9) so that the reference pose (l0/2, 0, Z_P, 0) keeps Z_P and the link angles θ2,
    θ3 (rad; default: the base's, 95.41° and 45.00° for the reference); a_I = w_II + a_II (5.6)."""
    base = base or preset()
    t2, t3 = _reference_angles(base)
    t2 = t2 if theta2 is None else theta2
    t3 = t3 if theta3 is None else theta3
    d = base.to_interchange()
    g = d["geometry"]
    g.update(geometry)
    g["a_I"] = g["w_II"] + g["a_II"]
    l2, l3 = thesis_link_lengths(g["l0"], t2, t3, g["w_II"], g["a_II"], g["l1"], g["a1"], g["h"],
                                 d["reference_pose"]["z"])
    g["l2"], g["l3"] = float(l2), float(l3)
    d["reference_pose"].update(x=g["l0"] / 2, y=0.0, phi=0.0)
    return SMGDesign.model_validate(d)


def _scaled_material(base: SMGDesign, joint: str, scale: float) -> SMGDesign:
    """The joint's isotropic members made of aluminium with E and G times `scale` (ρ kept)."""
    d = base.to_interchange()
    mat = dict(d["materials"]["al6061"])
    mat.update(E=mat["E"] * scale, G=mat["G"] * scale)
    d["materials"][f"al-{joint}-scaled"] = mat
    for m in d[joint]["members"]:
        m["section"]["material"] = f"al-{joint}-scaled"
    return SMGDesign.model_validate(d)


def _distal_diameter(base: SMGDesign, dia: float) -> SMGDesign:
    d = base.to_interchange()
    for m in d["distal"]["members"]:
        m["section"]["diameter"] = dia
    return SMGDesign.model_validate(d)


def _distal_offset(base: SMGDesign, b: float) -> SMGDesign:
    d = base.to_interchange()
    for m in d["distal"]["members"]:
        m["offset"] = math.copysign(b, m["offset"])
    return SMGDesign.model_validate(d)


def _masses(base: SMGDesign, scale: float, which=("drive_unit", "elbow_bracket", "wrist_bracket", "platform")):
    """Masses and inertias of the named bodies times `scale`."""
    d = base.to_interchange()
    for name in which:
        b = d["bodies"][name]
        b["mass"] *= scale
        b["inertia_diag"] = [v * scale for v in b["inertia_diag"]]
    return SMGDesign.model_validate(d)


def clamped_distal_variant(base: SMGDesign | None = None) -> SMGDesign:
    """The study's named variant: the reference design with the distal Π-joints' eight hinges
    locked, i.e. each distal rod a beam clamped in both brackets (the reading of Ch. 3's "the
    stiffness of the equivalent single spring can then be obtained by means of the beam stiffness
    matrix, eq. (3.14)").  Everything else is the reference design of MODEL.md."""
    d = variant(base, distal__locked_hinges="all").to_interchange()
    d["name"] = VARIANT_NAME
    d["description"] = (
        "Fidelity-study variant (docs/fidelity.md), not the reference: MODEL.md's reference design with the "
        "distal Pi-joints' hinges all locked (each Al rod a beam clamped in both brackets, thesis Sec. 3.5: "
        "'the stiffness of the equivalent single spring can then be obtained by means of the beam stiffness "
        "matrix, eq. (3.14)'). With it kappa_t, kappa_r and f1 are all lowest at mid-cycle, as in the thesis.")
    return SMGDesign.model_validate(d)


PROTOTYPE_VARIANT_NAME = "variant-prototype-clamped-distal"


def prototype_clamped_variant(base: SMGDesign | None = None) -> SMGDesign:
    """The clamped-distal variant with the prototype's proximal Π-joints of Ch. 3–4 (two composite
    boxes, the ``two-boxes`` preset, instead of Ch. 5's simplified aluminium frames)."""
    d = with_construction(clamped_distal_variant(base), "proximal", "two-boxes").to_interchange()
    d["name"] = PROTOTYPE_VARIANT_NAME
    d["description"] = (
        "Fidelity-study variant (docs/fidelity.md), not the reference: the clamped-distal variant with the "
        "prototype's proximal Pi-joints of thesis Ch. 3-4 (two LTM25 boxes [0/90/0], the 'two-boxes' preset, "
        "assumed 60 x 30 mm) instead of Ch. 5's simplified aluminium frames. kappa_t, kappa_r and f1 lowest at "
        "mid-cycle, f1 there about 16 Hz (thesis: about 13 Hz).")
    return SMGDesign.model_validate(d)


def tube_break_even_diameter(locked: str = "none", lo: float = 0.012, hi: float = 0.03) -> float:
    """Outer diameter (m) of the three [0/90/90/0] distal tubes at which the reference design with
    them has SII = 1 against the four Ø12 mm bars (same locking), by bisection."""
    from model.smg.constructions import construction_presets

    base = variant(distal__locked_hinges=locked)
    r0 = evaluate_stiffness(base)

    def sii(dia):
        spec = construction_presets()["distal"]["three-tubes"].model_dump(mode="json")
        spec["locked_hinges"] = locked
        for m in spec["members"]:
            m["section"]["diameter"] = dia
        r = evaluate_stiffness(with_construction(base, "distal", spec))
        return stiffness_improvement_index(r.kappa_t[0, 0], r.kappa_r[0, 0], r0.kappa_t[0, 0], r0.kappa_r[0, 0])

    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sii(mid) < 1 else (lo, mid)
    return float(0.5 * (lo + hi))


# ---------------------------------------------------------------------------------------
# the sweeps
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Sweep:
    """One assumption swept: name (file stem), title, the assumption's label, values, their
    labels, the reference's index, a builder value -> design, and the plausible range's why."""

    name: str
    title: str
    label: str
    values: tuple
    labels: tuple
    ref: int
    build: object
    why: str
    lumped: bool = False
    frequencies: bool = True


def _sweeps() -> list[Sweep]:
    ref = preset()
    t2r, t3r = _reference_angles(ref)
    a_d = math.degrees(t3r) - 90.0  # default distal α (rectangle at the reference pose)
    a_p = math.degrees(t2r) - 90.0
    big = 1e9  # ρ → ∞: the platform does not turn (φ ≡ 0)
    locks = ("none", "body1", "body2", "all")
    return [
        Sweep("rotation-ratio", "platform gear stage ρ (φ = ψ/ρ)", "ρ", (1.3, 1.5, 2.0, 3.0, 4.0, big),
              ("1.3", "1.5", "2 (ref)", "3", "4", "∞ (φ≡0)"), 2,
              lambda v: variant(ref, geometry__rotation_ratio=v),
              "ρ = 1 (the platform itself turning ±90°, the thesis's literal trajectory) meets the parallel "
              "singularity at φ ≈ ±80°; 1.3 is the lowest ratio that keeps some margin; ∞ removes the rotation"),
        Sweep("a1", "vertical offset a1 of the proximal pivots (l2, l3 rebuilt, θ2, θ3 kept)", "a1 [m]",
              (-0.06, 0.0, 0.06, 0.1188, 0.18), ("−0.06", "0", "0.06", "0.1188 (ref)", "0.18"), 3,
              lambda v: rebuilt(ref, a1=v), "a1 is derived from Z_P in MODEL.md; ±0.12 m around it"),
        Sweep("w-II", "wrist-bracket arm w_II (a_I = w_II + a_II, l2, l3 rebuilt)", "w_II [m]",
              (0.01, 0.03, 0.0621, 0.08, 0.10), ("0.01", "0.03", "0.0621 (ref)", "0.08", "0.10"), 2,
              lambda v: rebuilt(ref, w_II=v), "the thesis's bounds on its two arm symbols (MODEL.md §4)"),
        Sweep("a-II", "platform arm a_II (a_I = w_II + a_II, l2, l3 rebuilt)", "a_II [m]",
              (0.01, 0.0254, 0.05), ("0.01", "0.0254 (ref)", "0.05"), 1,
              lambda v: rebuilt(ref, a_II=v), "the thesis's bounds"),
        Sweep("theta3", "distal link angle θ3 at the reference pose (l2, l3 rebuilt)", "θ3 [deg]",
              (30.0, 37.5, 45.0, 55.0, 65.0), ("30", "37.5", "45 (ref)", "55", "65"), 2,
              lambda v: rebuilt(ref, theta3=math.radians(v)), "the optimisation's assumed bounds 20°–70°"),
        Sweep("theta2", "proximal link angle θ2 at the reference pose (l2, l3 rebuilt)", "θ2 [deg]",
              (90.0, math.degrees(t2r), 105.0, 115.0), ("90", "95.41 (ref)", "105", "115"), 1,
              lambda v: rebuilt(ref, theta2=math.radians(v)), "the optimisation's assumed bounds 90°–120°"),
        Sweep("distal-diameter", "distal bar diameter (four Al bars)", "Ø [mm]", (8.0, 10.0, 12.0, 16.0, 20.0),
              ("8", "10", "12 (ref)", "16", "20"), 2, lambda v: _distal_diameter(ref, v / 1000),
              "the thesis gives no diameter; 8–20 mm bars of 0.3 m"),
        Sweep("distal-offset", "distal bars' offset b along the hinge axis", "b [m]",
              (0.01, 0.02, 0.04, 0.06, 0.08), ("0.01", "0.02", "0.04 (ref)", "0.06", "0.08"), 2,
              lambda v: _distal_offset(ref, v), "the bracket width is unknown"),
        Sweep("proximal-stiffness", "proximal frames' E and G scaled", "× E, G", (0.1, 0.3, 1.0, 3.0, 10.0),
              ("0.1", "0.3", "1 (ref)", "3", "10"), 2, lambda v: _scaled_material(ref, "proximal", v),
              "the thesis's proximal composite boxes (FE) are 0.2–0.5 × our frames (reference/thesis-comparison)"),
        Sweep("distal-stiffness", "distal bars' E and G scaled", "× E, G", (0.1, 0.3, 1.0, 3.0, 10.0),
              ("0.1", "0.3", "1 (ref)", "3", "10"), 2, lambda v: _scaled_material(ref, "distal", v),
              "the proximal/distal stiffness ratio over two decades"),
        Sweep("platform-mass", "platform mass and inertia scaled", "× m_MP", (0.5, 1.0, 2.0, 4.0),
              ("0.5", "1 (ref)", "2", "4"), 1, lambda v: _masses(ref, v, ("platform",)),
              "gripper and payload unknown (f1 only)"),
        Sweep("bracket-masses", "elbow and wrist brackets' masses and inertias scaled", "× m_EB, m_WB",
              (0.25, 0.5, 1.0, 2.0, 4.0), ("0.25", "0.5", "1 (ref)", "2", "4"), 2,
              lambda v: _masses(ref, v, ("elbow_bracket", "wrist_bracket")), "assumed masses (f1 only)"),
        Sweep("lumped-members", "member masses lumped on the brackets", "members", (False, True),
              ("massless (ref)", "lumped"), 0, lambda v: ref, "MODEL.md §6's option", lumped=True),
        Sweep("distal-locking", "distal Π-joint hinge locking", "locked", locks,
              ("none (ref)", "body1 (EB)", "body2 (WB)", "all"), 0,
              lambda v: variant(ref, distal__locked_hinges=v), "every locking the format allows"),
        Sweep("proximal-locking", "proximal Π-joint hinge locking", "locked", ("body1", "body2", "all"),
              ("body1 (ref)", "body2", "all"), 0, lambda v: variant(ref, proximal__locked_hinges=v),
              "'none' is a mechanism (motors not holding the joint)"),
        Sweep("alpha-distal", "distal short-side angle α (rectangle away from the reference pose)", "α_D [deg]",
              tuple(a_d + x for x in (-30.0, -15.0, 0.0, 15.0, 30.0)),
              tuple(f"{a_d + x:.1f}" + (" (ref)" if x == 0 else "") for x in (-30.0, -15.0, 0.0, 15.0, 30.0)), 2,
              lambda v: variant(ref, distal__short_side_angle_deg=v), "±30° of shear at the reference pose"),
        Sweep("alpha-proximal", "proximal short-side angle α", "α_P [deg]",
              tuple(a_p + x for x in (-30.0, -15.0, 0.0, 15.0, 30.0)),
              tuple(f"{a_p + x:.1f}" + (" (ref)" if x == 0 else "") for x in (-30.0, -15.0, 0.0, 15.0, 30.0)), 2,
              lambda v: variant(ref, proximal__short_side_angle_deg=v), "±30° of shear at the reference pose"),
        Sweep("readings", "readings of the thesis's model", "model", ("ref", "clamped", "boxes", "boxes+clamped"),
              ("reference (MODEL.md)", VARIANT_NAME, "two-boxes proximal", PROTOTYPE_VARIANT_NAME), 0,
              lambda v: {"ref": ref, "clamped": clamped_distal_variant(ref),
                         "boxes": with_construction(ref, "proximal", "two-boxes"),
                         "boxes+clamped": prototype_clamped_variant(ref)}[v],
              "Ch. 5's simplified model (Al frames) or Ch. 3–4's prototype (composite boxes); distal rods "
              "hinged or clamped"),
        Sweep("variant-rotation-ratio", "the clamped-distal variant under the gear stage ρ", "ρ",
              (1.3, 2.0, 4.0, big), ("1.3", "2", "4", "∞ (φ≡0)"), 1,
              lambda v: variant(clamped_distal_variant(ref), geometry__rotation_ratio=v),
              "is the variant's trend robust to the unknown gear stage?"),
        Sweep("variant-theta3", "the clamped-distal variant under θ3", "θ3 [deg]", (30.0, 45.0, 65.0),
              ("30", "45", "65"), 1, lambda v: rebuilt(clamped_distal_variant(ref), theta3=math.radians(v)),
              "is it robust to the limb shape?"),
    ]


SWEEPS: dict[str, Sweep] = {}


def sweeps() -> dict[str, Sweep]:
    """The registry of sweeps (built on first use)."""
    if not SWEEPS:
        SWEEPS.update({s.name: s for s in _sweeps()})
    return SWEEPS


@dataclass
class SweepResult:
    sweep: Sweep
    traces: Traces
    minima: list[dict] = field(default_factory=list)


def run_sweep(name: str, samples: int = SAMPLES_QUICK, values=None) -> SweepResult:
    """Evaluate one sweep (all its designs in one batch): traces and minima.  values: a subset
    of the sweep's values (default: all)."""
    s = sweeps()[name]
    if values is not None:
        idx = [s.values.index(v) for v in values]
        s = Sweep(s.name, s.title, s.label, tuple(s.values[i] for i in idx), tuple(s.labels[i] for i in idx),
                  idx.index(s.ref) if s.ref in idx else 0, s.build, s.why, s.lumped, s.frequencies)
    designs = [s.build(v) for v in s.values]
    if s.lumped:  # the value is the lumping flag itself
        parts = [cycle_traces([d], samples, lumped=bool(v)) for d, v in zip(designs, s.values)]
        tr = Traces(parts[0].t, *(np.concatenate([getattr(p, k) for p in parts])
                                  for k in ("kappa_t", "kappa_r", "f1", "margin", "shear", "ok")))
    else:
        tr = cycle_traces(designs, samples, frequencies=s.frequencies)
    return SweepResult(s, tr, cycle_minima(tr))


# ---------------------------------------------------------------------------------------
# the other comparisons
# ---------------------------------------------------------------------------------------
def harmonics_counts(tol: float = 1e-3) -> dict:
    """Harmonics needed for y, z, ψ under four readings of the error of (4.68)–(4.69):
    ours (rms of the remainder / the motion's rms about its mean), the thesis's literal rms
    (4.69), i.e. including the mean, as a relative bound, the literal (4.68) mean-square remainder
    as an absolute bound in SI units (m², rad²), and the rms remainder absolute (m, rad).
    Also z's normalised harmonic amplitudes at its own harmonics 3 and 5 (period T/2)."""
    h = cycle_harmonics(4096, tol)
    abs_rms = h.remainder * h.rms[:, None]  # (3, K+1) rms of what H harmonics leave (m, rad)
    rms_incl_mean = np.sqrt(h.rms**2 + h.mean**2)

    def first(mask):
        return [int(np.argmax(m)) if m.any() else None for m in mask]

    amp_z = h.amplitude[1, 1:]
    own = amp_z[1::2]  # z's own harmonics (its period is T/2): our even harmonics
    return {
        "ours_relative_to_rms_about_mean": [int(v) for v in h.needed],
        "literal_rms_with_mean_relative": first(abs_rms / rms_incl_mean[:, None] < tol),
        "literal_mean_square_absolute": first(abs_rms**2 < tol),
        "rms_absolute": first(abs_rms < tol),
        "thesis": 20,
        "z_own_harmonic_3_over_max": float(own[2] / own.max()),
        "z_own_harmonic_5_over_max": float(own[4] / own.max()),
        "motions": ["y", "z", "psi"],
    }


def _eight_ply_tubes():
    from model.smg.constructions import construction_presets

    spec = construction_presets()["distal"]["three-tubes"].model_dump(mode="json")
    for m in spec["members"]:
        m["section"]["layup"] = [0, 90, 90, 0, 0, 90, 90, 0]
    spec["description"] = "three tubes, eight plies [0/90/90/0]s"
    return spec


def construction_study(geometry: SMGDesign | None = None, samples: int = SAMPLES_QUICK, distal_locked=None) -> dict:
    """Ch. 6's comparisons on a geometry (default: the reference): every proximal × distal
    preset (and eight-ply distal tubes): κ_t (N), κ_r (N·m) at the reference pose, their cycle
    minima, SII against (aluminium frames, four bars) on the same geometry and locking, moving
    mass (kg), and the distal clamped diagonal.  distal_locked: override the distal locking."""
    geometry = geometry or preset()
    combos = [(p, dd) for p in ("aluminium-frames", "three-tubes") for dd in ("four-aluminium-bars", "three-tubes",
                                                                               "three-tubes-8-plies")]
    designs = []
    for p, dd in combos:
        d = with_construction(geometry, "proximal", p)
        d = with_construction(d, "distal", _eight_ply_tubes() if dd == "three-tubes-8-plies" else dd)
        if distal_locked is not None:
            d = variant(d, distal__locked_hinges=distal_locked)
        designs.append(d)
    at_ref = evaluate_stiffness(designs)
    tr = cycle_traces(designs, samples, frequencies=True)
    kt0, kr0 = at_ref.kappa_t[0, 0], at_ref.kappa_r[0, 0]
    rows = []
    for i, ((p, dd), d) in enumerate(zip(combos, designs)):
        kt, kr = float(at_ref.kappa_t[i, 0]), float(at_ref.kappa_r[i, 0])
        rows.append({"proximal": p, "distal": dd, "kappa_t": kt, "kappa_r": kr,
                     "kappa_t_cycle_min": float(np.nanmin(tr.kappa_t[i])),
                     "kappa_r_cycle_min": float(np.nanmin(tr.kappa_r[i])),
                     "f1_cycle_min": float(np.nanmin(tr.f1[i])),
                     "sii": float(stiffness_improvement_index(kt, kr, kt0, kr0)),
                     "mass_kg": moving_mass(d)["total"],
                     "distal_diagonal": clamped_diagonal(d, "distal")})
    return {"rows": rows}


def sensitivity_study(design: SMGDesign | None = None, samples: int = SAMPLES_QUICK) -> dict:
    """Largest |dκ_t/dk_a| and |dκ_r/dk_a| over the cycle and both limbs for each Π-joint's six
    clamped diagonal entries k_a (AXES; thesis (6.1)): units N/(N·m/rad) or N/(N/m), etc.; and the
    elasticities max (k_a/κ)|dκ/dk_a| (dimensionless), k_a at the rectangle."""
    design = design or preset()
    s = stiffness_sensitivity(design, cycle=samples)
    out = {}
    for j, joint in enumerate(("proximal", "distal")):
        diag = clamped_diagonal(design, joint)
        k = np.array([diag[a] for a in AXES])
        for name, dk, kap in (("kappa_t", s.dkappa_t, s.kappa_t), ("kappa_r", s.dkappa_r, s.kappa_r)):
            raw = np.nanmax(np.abs(dk[0, :, :, j, :]), axis=(0, 1))
            el = np.nanmax(np.abs(dk[0, :, :, j, :]) * k / kap[0, :, None, None], axis=(0, 1))
            out[f"{joint}.{name}"] = {"max_abs": dict(zip(AXES, map(float, raw))),
                                      "elasticity": dict(zip(AXES, map(float, el)))}
    return out


def optimizer_study(quick: bool = False) -> dict:
    """The thesis's run (NSGA-II, MODEL.md §9) with the mutation probability read per variable
    (ours, 0.05) and per child (the thesis's "5 % of the children", 1 − 0.95^(1/5) per variable):
    the fronts' SII range, workspace volumes (m³) and best design.  quick: population 40, 40
    generations instead of 100 × 1000."""
    from optimizer import OptimizationRun, resolve_spec

    algo = {"population": 40, "generations": 40} if quick else {"population": 100, "generations": 1000}
    out = {"algorithm": algo}
    for label, p in (("per_variable", 0.05), ("per_child", PER_CHILD_AS_PER_VARIABLE)):
        spec = resolve_spec({"preset": "thesis", "algorithm": {**algo, "mutation_prob": p, "seed": 1}})
        rows = OptimizationRun(spec).run().rows()
        sii = [r["sii"] for r in rows]
        ws = [r["workspace_m3"] for r in rows]
        best = max(rows, key=lambda r: r["sii"])
        out[label] = {"mutation_prob_per_variable": p, "front_size": len(rows), "sii_min": min(sii),
                      "sii_max": max(sii), "workspace_min": min(ws), "workspace_max": max(ws),
                      "best": {k: best[k] for k in ("l0", "theta2_deg", "theta3_deg", "w_II", "a_II", "kappa_t",
                                                      "kappa_r", "sii")}}
    return out


# ---------------------------------------------------------------------------------------
# plots
# ---------------------------------------------------------------------------------------
def plot_sweep(res: SweepResult, path: Path) -> None:
    """κ_t, κ_r, f1 along the first half cycle, one line per swept value; minima marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, tr = res.sweep, res.traces
    half = tr.t <= HALF + 1e-12
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    keys = (("kappa_t", "κ_t [kN]", 1e-3), ("kappa_r", "κ_r [kN·m]", 1e-3), ("f1", "f1 [Hz]", 1.0))
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(s.values)))
    for ax, (key, ylabel, scale) in zip(axes, keys):
        for i, lab in enumerate(s.labels):
            y = getattr(tr, key)[i, half] * scale
            lw = 2.4 if i == s.ref else 1.3
            ax.plot(tr.t[half], y, color=colors[i], lw=lw, label=lab)
            m = res.minima[i][key]
            if np.isfinite(m["t_min"]):
                ax.plot(m["t_min"], m["min"] * scale, "o", color=colors[i], ms=5)
        ax.axvline(MID, color="0.5", ls="--", lw=0.8)
        ax.set_xlabel("t [s]   (dashed: mid-cycle, limbs coplanar)")
        ax.set_ylabel(ylabel)
        ax.set_xlim(0, HALF)
    axes[0].legend(title=s.label, fontsize=7, title_fontsize=8)
    fig.suptitle(s.title + "  (dots: minima)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_summary(results: list[SweepResult], path: Path) -> None:
    """Where the minima of κ_t (circle) and f1 (triangle) lie for every swept value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [(r.sweep, i) for r in results for i in range(len(r.sweep.values))]
    fig, ax = plt.subplots(figsize=(9, 0.2 * len(rows) + 1.2))
    ylabels = []
    for k, (res, (s, i)) in enumerate(zip([r for r in results for _ in r.sweep.values], rows)):
        m = res.minima[i]
        ax.plot(m["kappa_t"]["t_min"], k, "o", color="tab:blue", ms=5)
        if np.isfinite(m["f1"]["t_min"]):
            ax.plot(m["f1"]["t_min"], k, "^", color="tab:red", ms=5, mfc="none")
        ylabels.append(f"{s.name}: {s.labels[i]}")
    ax.axvspan(MID - MID_TOL, MID + MID_TOL, color="0.85")
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels(ylabels, fontsize=6.5)
    ax.invert_yaxis()
    ax.set_xlim(-0.005, HALF + 0.005)
    ax.set_xlabel("t of the minimum [s]  (grey band: mid-cycle, where the thesis finds both minima)")
    ax.plot([], [], "o", color="tab:blue", label="κ_t")
    ax.plot([], [], "^", color="tab:red", mfc="none", label="f1")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
# the comparison table
# ---------------------------------------------------------------------------------------
CMD = "python -m studies.fidelity --row"


def _fmt(v, nd=4):
    return "–" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.{nd}g}"


def comparison_rows(ctx: dict) -> list[dict]:
    """The table of docs/fidelity.md from the computed context: id, thesis, ours, reason."""
    sw = ctx["sweeps"]
    ref = sw["distal-locking"]["minima"][0]
    clamp = sw["distal-locking"]["minima"][3]
    proto = ctx["proto_minima"]
    phi0 = sw["rotation-ratio"]["minima"][-1]
    rho = ctx["rho1"]
    kt, f1 = ref["kappa_t"], ref["f1"]
    h = ctx["harmonics"]
    cs, csl = ctx["constructions_ref"]["rows"], ctx["constructions_ref_clamped"]["rows"]
    co, col = ctx["constructions_opt"]["rows"], ctx["constructions_opt_clamped"]["rows"]
    sens, sensl = ctx["sensitivity_opt"], ctx["sensitivity_opt_clamped"]
    opt = ctx["optimizer"]

    def pick(rows, p, d):
        return next(r for r in rows if r["proximal"] == p and r["distal"] == d)

    def top(d, n=2):
        return ", ".join(f"{a} {v:.2g}" for a, v in sorted(d.items(), key=lambda kv: -kv[1])[:n])

    a66 = pick(co, "three-tubes", "four-aluminium-bars")
    a67 = pick(co, "three-tubes", "three-tubes")
    l66 = pick(col, "three-tubes", "four-aluminium-bars")
    l67 = pick(col, "three-tubes", "three-tubes")
    al_ct = pick(cs, "aluminium-frames", "three-tubes")
    al_ct_l = pick(csl, "aluminium-frames", "three-tubes")
    al_8 = pick(csl, "aluminium-frames", "three-tubes-8-plies")
    dd = sens["distal.kappa_t"]["max_abs"]
    ddl = sensl["distal.kappa_t"]["max_abs"]
    rows = [
        {"id": "kt-trend", "claim": "κ_t lowest where the limbs are coplanar (mid-cycle), Fig. 3.11",
         "ours": f"lowest at t = {kt['t_min']:.3f} s, {kt['min']:.0f} N; {kt['mid']:.0f} N at mid-cycle "
                 f"(φ ≡ 0: {phi0['kappa_t']['min']:.0f} N at t = {phi0['kappa_t']['t_min']:.3f} s)",
         "reason": "the distal hinges are all passive: each limb leaves the in-plane direction ⟂ its distal bars "
                   "free, so away from the coplanar posture the weakest direction loses the out-of-plane bending "
                   "of both limbs; no swept geometry, section, mass, α or ρ moves the minimum to mid-cycle; "
                   f"clamped distal rods (variant) do: t = {clamp['kappa_t']['t_min']:.3f} s, "
                   f"{clamp['kappa_t']['min']:.0f} N"},
        {"id": "kr-trend", "claim": "κ_r lowest at mid-cycle",
         "ours": f"lowest at t = {ref['kappa_r']['t_min']:.3f} s, {ref['kappa_r']['min']:.1f} N·m: agrees",
         "reason": "measured agreement, for every swept assumption"},
        {"id": "f1-trend", "claim": "f1 lowest at mid-cycle, about 13 Hz (§4.6)",
         "ours": f"lowest at t = {f1['t_min']:.3f} s, {f1['min']:.2f} Hz; {f1['mid']:.2f} Hz at mid-cycle",
         "reason": "the first mode is the weakest translation with the platform and brackets' masses: it follows "
                   f"κ_t; clamped distal rods: lowest at t = {clamp['f1']['t_min']:.3f} s, "
                   f"{clamp['f1']['min']:.2f} Hz"},
        {"id": "f1-level", "claim": "f1 ≈ 13 Hz at mid-cycle",
         "ours": f"{f1['mid']:.2f} Hz (reference), {clamp['f1']['mid']:.2f} Hz ({VARIANT_NAME}), "
                 f"{proto['f1']['mid']:.2f} Hz ({PROTOTYPE_VARIANT_NAME}, its minimum, at "
                 f"t = {proto['f1']['t_min']:.3f} s)",
         "reason": "assumed masses and sections; Ch. 3–4 analysed the prototype with composite proximal boxes, "
                   f"Ch. 5 the aluminium-frame model; 13 Hz at mid-cycle needs the body masses × "
                   f"{ctx['mass_scale_13hz']:.1f} on {VARIANT_NAME} or × {ctx['mass_scale_13hz_proto']:.2f} on "
                   f"{PROTOTYPE_VARIANT_NAME}"},
        {"id": "rho", "claim": "the platform turns ±90° (φ from −π/2 to π/2, §4.5)",
         "ours": f"ρ = 1: the cycle runs into the parallel singularity (least margin {rho['margin_min_deg']:.2f}° on "
                 f"{ctx['samples']} samples): f1 falls to {rho['f1']['min']:.2f} Hz at t = {rho['f1']['t_min']:.3f} s; "
                 f"κ_t min {rho['kappa_t']['min']:.3g} N at t = {rho['kappa_t']['t_min']:.3f} s",
         "reason": "with the reconstructed geometry the singularity lies at φ ≈ ±80°, hence the assumed gear stage "
                   "ρ = 2; ρ from 1.3 to ∞ (φ ≡ 0) leaves κ_t's and f1's minima near the pick and place points: "
                   "the gear stage does not explain the trend"},
        {"id": "distal-composite", "claim": "Al distal bars stiffer; composite tubes 'much lower' even with 8 plies "
                                            "(Table 6.3)",
         "ours": f"Al frames + composite distal: SII {al_ct['sii']:.3f} "
                 f"(κ_t × {al_ct['kappa_t'] / cs[0]['kappa_t']:.2f}, "
                 f"κ_r × {al_ct['kappa_r'] / cs[0]['kappa_r']:.2f}), {al_ct['mass_kg']:.2f} kg against "
                 f"{cs[0]['mass_kg']:.2f} kg; with clamped distal rods SII {al_ct_l['sii']:.3f} "
                 f"(8 plies: {al_8['sii']:.3f})",
         "reason": "the bars win the axial entries (tr_d, rot_q, rot_n: 2.4–2.6×, still with 8 plies), as Table 6.3 "
                   "says, and κ_r with them; but κ_t rests on the distal tr_n (out-of-plane bending: Ø30 tubes "
                   f"{cs[1]['distal_diagonal']['tr_n'] / cs[0]['distal_diagonal']['tr_n']:.1f}× the Ø12 bars); the "
                   f"tubes lose (SII < 1) below Ø {1000 * ctx['tube_break_even_m']:.1f} mm"},
        {"id": "fig66-67", "claim": "Fig. 6.6 (composite proximal, Al distal) stiffer than Fig. 6.7 (all composite)",
         "ours": f"optimum geometry: 6.6 κ_t {a66['kappa_t']:.0f} N, κ_r {a66['kappa_r']:.0f} N·m, "
                 f"{a66['mass_kg']:.2f} kg; 6.7 κ_t {a67['kappa_t']:.0f} N, κ_r {a67['kappa_r']:.0f} N·m, "
                 f"{a67['mass_kg']:.2f} kg; clamped distal: 6.6 {l66['kappa_t']:.0f} N / {l66['kappa_r']:.0f} N·m, "
                 f"6.7 {l67['kappa_t']:.0f} N / {l67['kappa_r']:.0f} N·m",
         "reason": "as above; the tubes' bending wins in every locking, so 6.7 stays the stiffer in κ_t"
                   if l67["kappa_t"] > l66["kappa_t"] else "as above"},
        {"id": "distal-sensitivity", "claim": "distal k_D,66 and k_D,33 dominate (Fig. 6.3)",
         "ours": f"optimum geometry, largest dκ_t/dk (abs., N per N·m/rad or N/m): {top(dd, 3)}; rot_n "
                 f"{dd['rot_n']:.1e}; clamped distal: {top(ddl, 3)}, rot_n {ddl['rot_n']:.1e}",
         "reason": "rot_n ≡ 0 to rounding: each Π-joint's members are symmetric about its centre line, so a "
                   "rotation about n at c2 is uncoupled from translations, and a platform translation turns no "
                   "bracket about n; tr_q is the passive joint's free direction (stiffness 0); the thesis's axis "
                   "labels are lost, so which of ours are its 33 and 66 is a reading"},
        {"id": "sii-range", "claim": "front's SII from 2 to 4.5",
         "ours": f"{opt['per_variable']['sii_min']:.2f}–{opt['per_variable']['sii_max']:.2f} "
                 f"({opt['algorithm']['population']} × {opt['algorithm']['generations']})",
         "reason": "the optimum presses on assumed bounds (θ3 = 70°, w_II, a_II max, l0 min) and on the workspace "
                   "constraint; the thesis's bounds and workspace rule lost their digits"},
        {"id": "workspace", "claim": "front's workspace 0.61–0.66 m³ (prototype 0.68)",
         "ours": f"{opt['per_variable']['workspace_min']:.4f}–{opt['per_variable']['workspace_max']:.4f} m³",
         "reason": "our constraint (≥ 0.9 × 0.6811 = 0.613 m³) is active along the whole front; a front spread to "
                   "0.66 m³ means the thesis's constraint was not binding, i.e. another workspace rule"},
        {"id": "harmonics", "claim": "N_h = 20 for an error < 0.001 of each of y, z, φ (4.68–4.69)",
         "ours": f"ours (relative to rms about mean) y, z, ψ = {h['ours_relative_to_rms_about_mean']}; "
                 f"literal rms with mean, relative {h['literal_rms_with_mean_relative']}; literal mean-square "
                 f"absolute {h['literal_mean_square_absolute']}; rms absolute {h['rms_absolute']}; z's own "
                 f"harmonic 3 at {100 * h['z_own_harmonic_3_over_max']:.0f} % of its largest (thesis ≈ 50 %), "
                 f"harmonic 5 at {100 * h['z_own_harmonic_5_over_max']:.1f} % (thesis ≈ 6 %)",
         "reason": "the count depends on the error's normalisation, which the extraction lost; no reading gives 20 "
                   "for all three; our smoothed profile (quintic blends, τ = 0.05 s = (T/2)/5, hence z's zero at "
                   "its 5th harmonic) is not Gauthier's"},
        {"id": "mutation", "claim": "5 % of the children mutate (§5.4)",
         "ours": f"per variable 0.05: SII {opt['per_variable']['sii_min']:.2f}–{opt['per_variable']['sii_max']:.2f}; "
                 f"per child (p = {PER_CHILD_AS_PER_VARIABLE:.4f} per variable): "
                 f"{opt['per_child']['sii_min']:.2f}–{opt['per_child']['sii_max']:.2f}",
         "reason": "pymoo's polynomial mutation takes a per-variable probability; 5 % of the children with five "
                   "variables is 1 − 0.95^(1/5) per variable; same seed, bounds and constraints"},
    ]
    for r in rows:
        r["command"] = f"{CMD} {r['id']}"
    return rows


def mass_scale_for(design: SMGDesign, target_hz: float = 13.0) -> float:
    """Factor on every body's mass and inertia that puts f1 at mid-cycle at target_hz
    (exact: K v = ω² M v with M scaled by s gives ω/√s; the members are massless)."""
    pose_mid = evaluate_stiffness(design, cycle=5).poses[0, 1]  # t = 0.125 s
    f = natural_frequencies(design, poses=[pose_mid]).frequencies_hz[0, 0, 0]
    return float((f / target_hz) ** 2)


# ---------------------------------------------------------------------------------------
# the one command
# ---------------------------------------------------------------------------------------
def _minima_json(res: SweepResult) -> dict:
    return {"values": [v if not isinstance(v, float) or v < 1e8 else "inf" for v in res.sweep.values],
            "labels": list(res.sweep.labels), "ref": res.sweep.ref, "why": res.sweep.why, "minima": res.minima}


def compute(quick: bool = False, out: Path = OUT, plots: bool = True, only: str | None = None) -> dict:
    """Everything: sweeps (and their plots), the comparisons; writes numbers.json and the
    variant design file under `out`.  Returns the context with the comparison rows."""
    samples = SAMPLES_QUICK if quick else SAMPLES_FULL
    out.mkdir(parents=True, exist_ok=True)
    ctx: dict = {"samples": samples, "quick": quick, "sweeps": {}}
    need = (lambda *ids: only is None or only in ids)  # noqa: E731
    results = []
    needs_sweeps = only is None or only in ("kt-trend", "kr-trend", "f1-trend", "f1-level", "rho")
    for name in (sweeps() if needs_sweeps else ()):
        if only is not None and name not in ("distal-locking", "rotation-ratio"):
            continue
        res = run_sweep(name, samples)
        results.append(res)
        ctx["sweeps"][name] = _minima_json(res)
        if plots:
            plot_sweep(res, out / f"{name}.png")
    if plots and only is None:
        plot_summary(results, out / "summary.png")
    var = clamped_distal_variant()
    proto = prototype_clamped_variant()
    ctx["mass_scale_13hz"] = mass_scale_for(var)
    ctx["mass_scale_13hz_proto"] = mass_scale_for(proto)
    ctx["proto_minima"] = cycle_minima(cycle_traces(proto, samples))[0]
    ctx["tube_break_even_m"] = tube_break_even_diameter() if need("distal-composite") else math.nan
    ctx["rho1"] = cycle_minima(cycle_traces(variant(geometry__rotation_ratio=1.0), samples))[0]
    ctx["harmonics"] = harmonics_counts()
    opt_geom = design_from_thesis_vector(OPTIMUM_X)
    if need("distal-composite", "fig66-67"):
        ctx["constructions_ref"] = construction_study(preset(), samples)
        ctx["constructions_ref_clamped"] = construction_study(preset(), samples, distal_locked="all")
        ctx["constructions_opt"] = construction_study(opt_geom, samples)
        ctx["constructions_opt_clamped"] = construction_study(opt_geom, samples, distal_locked="all")
    if need("distal-sensitivity"):
        ctx["sensitivity_opt"] = sensitivity_study(opt_geom, samples)
        ctx["sensitivity_opt_clamped"] = sensitivity_study(variant(opt_geom, distal__locked_hinges="all"), samples)
        ctx["sensitivity_ref"] = sensitivity_study(preset(), samples)
    if need("sii-range", "workspace", "mutation"):
        ctx["optimizer"] = optimizer_study(quick)
    if only is None:
        ctx["rows"] = comparison_rows(ctx)
        for name, d in ((VARIANT_NAME, var), (PROTOTYPE_VARIANT_NAME, proto)):
            (out / f"{name}.json").write_text(json.dumps(d.to_interchange(), indent=2) + "\n", encoding="utf-8")
        (out / ("numbers-quick.json" if quick else "numbers.json")).write_text(
            json.dumps(ctx, indent=1, default=float) + "\n", encoding="utf-8")
    return ctx


def _row_only(ctx: dict, row_id: str) -> list[dict]:
    """Fill what a single row does not need with placeholders, then build just that row."""
    filler = {"minima": [{k: {"t_min": math.nan, "min": math.nan, "mid": math.nan} for k in
                          ("kappa_t", "kappa_r", "f1")}] * 6}
    ctx = dict(ctx)
    ctx.setdefault("sweeps", {})
    for k in ("distal-locking", "rotation-ratio"):
        ctx["sweeps"].setdefault(k, filler)
    empty = {"rows": [{"proximal": p, "distal": d, "kappa_t": math.nan, "kappa_r": math.nan, "mass_kg": math.nan,
                       "sii": math.nan, "distal_diagonal": {a: 1.0 for a in AXES}}
                      for p in ("aluminium-frames", "three-tubes")
                      for d in ("four-aluminium-bars", "three-tubes", "three-tubes-8-plies")]}
    for k in ("constructions_ref", "constructions_ref_clamped", "constructions_opt", "constructions_opt_clamped"):
        ctx.setdefault(k, empty)
    es = {f"{j}.{n}": {"max_abs": {a: math.nan for a in AXES}} for j in ("proximal", "distal")
          for n in ("kappa_t", "kappa_r")}
    ctx.setdefault("sensitivity_opt", es)
    ctx.setdefault("sensitivity_opt_clamped", es)
    nanopt = {"sii_min": math.nan, "sii_max": math.nan, "workspace_min": math.nan, "workspace_max": math.nan}
    ctx.setdefault("optimizer", {"algorithm": {"population": 0, "generations": 0}, "per_variable": nanopt,
                                 "per_child": nanopt})
    return [r for r in comparison_rows(ctx) if r["id"] == row_id]


def print_tables(ctx: dict, rows: list[dict], file=sys.stdout) -> None:
    """The comparison table and the sweep table, as Markdown."""
    print("| claim (thesis) | ours | reason | reproduce |", file=file)
    print("|---|---|---|---|", file=file)
    for r in rows:
        print(f"| {r['claim']} | {r['ours']} | {r['reason']} | `{r['command']}` |", file=file)
    if not ctx.get("sweeps") or ctx.get("_row"):
        return
    print("\n| sweep | value | κ_t min [N] at t [s] | κ_t mid [N] | f1 min [Hz] at t [s] | f1 mid [Hz] | "
          "κ_r min at t [s] | margin min [deg] |", file=file)
    print("|---|---|---|---|---|---|---|---|", file=file)
    for name, s in ctx["sweeps"].items():
        for lab, m in zip(s["labels"], s["minima"]):
            kt, f1, kr = m["kappa_t"], m["f1"], m["kappa_r"]
            star = lambda x: " **(mid)**" if x["at_mid"] else ""  # noqa: E731
            print(f"| {name} | {lab} | {_fmt(kt['min'], 5)} at {kt['t_min']:.3f}{star(kt)} | {_fmt(kt['mid'], 5)} | "
                  f"{_fmt(f1['min'])} at {f1['t_min']:.3f}{star(f1)} | {_fmt(f1['mid'])} | "
                  f"{_fmt(kr['min'], 5)} at {kr['t_min']:.3f}{star(kr)} | {_fmt(m['margin_min_deg'], 3)} |", file=file)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m studies.fidelity", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help=f"{SAMPLES_QUICK} cycle samples and a short optimiser run")
    ap.add_argument("--row", help="print one row of the comparison table (its id) and nothing else")
    ap.add_argument("--out", type=Path, default=OUT, help="directory for the plots and numbers (docs/fidelity)")
    ap.add_argument("--no-plots", action="store_true")
    a = ap.parse_args(argv)
    if a.row:
        ids = {"kt-trend", "kr-trend", "f1-trend", "f1-level", "rho", "distal-composite", "fig66-67",
               "distal-sensitivity", "sii-range", "workspace", "harmonics", "mutation"}
        if a.row not in ids:
            ap.error(f"--row: unknown id {a.row!r}; known: {sorted(ids)}")
        ctx = compute(a.quick, a.out, plots=False, only=a.row)
        ctx["_row"] = True
        print_tables(ctx, _row_only(ctx, a.row))
        return 0
    ctx = compute(a.quick, a.out, plots=not a.no_plots)
    print_tables(ctx, ctx["rows"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
