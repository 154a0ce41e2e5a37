"""The fidelity study's core sweeps on a small grid (studies/fidelity.py, docs/fidelity.md).

Physical claims checked: with the reference's passive distal hinges κ_t is lowest near the
pick and place points, not at mid-cycle (t = 0.125 s, limbs coplanar), even with the
platform's rotation removed (ρ → ∞, φ ≡ 0); with the distal rods clamped in both brackets
κ_t, κ_r and f1 are all lowest at mid-cycle, as in the thesis; κ_r is lowest at mid-cycle
either way; dκ_t/d(rot_n) of the distal joint vanishes by symmetry for the reference and not
for the clamped variant.
"""

import json

import pytest

from model import SMGDesign
from model.smg.dynamics import natural_frequencies
from studies import fidelity as fs

N = 21  # cycle samples: t = 0.125 s is the 6th


def _near_pick_or_place(t):
    return t <= 0.06 or t >= 0.19


def test_distal_locking_moves_the_minima_to_mid_cycle():
    res = fs.run_sweep("distal-locking", N, values=("none", "all"))
    ref, clamped = res.minima
    assert not ref["kappa_t"]["at_mid"] and _near_pick_or_place(ref["kappa_t"]["t_min"])
    assert ref["kappa_t"]["mid_over_min"] > 1.4  # 110.8 kN against 66.9 kN
    assert not ref["f1"]["at_mid"] and _near_pick_or_place(ref["f1"]["t_min"])
    assert ref["f1"]["mid_over_min"] > 1.8  # 33.5 Hz against 16.6 Hz
    for key in ("kappa_t", "kappa_r", "f1"):
        assert clamped[key]["at_mid"], key
        assert clamped[key]["t_min"] == pytest.approx(fs.MID)
    assert ref["kappa_r"]["at_mid"]


def test_platform_rotation_alone_does_not_explain_the_trend():
    res = fs.run_sweep("rotation-ratio", N, values=(2.0, 1e9))
    gear, phi0 = res.minima
    for m in (gear, phi0):
        assert not m["kappa_t"]["at_mid"] and _near_pick_or_place(m["kappa_t"]["t_min"])
    # φ ≡ 0 keeps the platform far from the singularity, yet κ_t is still lower at the ends
    assert phi0["margin_min_deg"] > 80
    assert phi0["kappa_t"]["mid_over_min"] > 1.8
    assert 50e3 < phi0["kappa_t"]["min"] < 58e3


def test_prototype_variant_frequency_near_the_thesis():
    tr = fs.cycle_traces(fs.prototype_clamped_variant(), N)
    m = fs.cycle_minima(tr)[0]
    assert m["f1"]["at_mid"] and 13.0 < m["f1"]["min"] < 18.0
    assert m["kappa_t"]["at_mid"] and m["kappa_r"]["at_mid"]
    # the frequency scales as 1/sqrt(mass): the reported mass factor lands on 13 Hz
    s = fs.mass_scale_for(fs.clamped_distal_variant())
    heavy = fs._masses(fs.clamped_distal_variant(), s)
    mid = fs.evaluate_stiffness(heavy, cycle=5).poses[0, 1]
    f = natural_frequencies(heavy, poses=[mid]).frequencies_hz[0, 0, 0]
    assert f == pytest.approx(13.0, rel=1e-9)


def test_distal_rot_n_sensitivity_vanishes_only_with_passive_hinges():
    ref = fs.sensitivity_study(fs.preset(), N)["distal.kappa_t"]["max_abs"]
    clamped = fs.sensitivity_study(fs.clamped_distal_variant(), N)["distal.kappa_t"]["max_abs"]
    assert ref["rot_n"] < 1e-12 * max(ref.values())
    assert clamped["rot_n"] > 1e-6 * max(clamped.values())
    assert max(ref, key=ref.get) == "rot_d"


def test_harmonics_readings():
    h = fs.harmonics_counts()
    assert h["ours_relative_to_rms_about_mean"] == [11, 34, 7]
    assert 20 not in h["literal_rms_with_mean_relative"]


def test_variant_files_match_the_study():
    for name, build in ((fs.VARIANT_NAME, fs.clamped_distal_variant),
                        (fs.PROTOTYPE_VARIANT_NAME, fs.prototype_clamped_variant)):
        path = fs.OUT / f"{name}.json"
        assert path.exists(), "the variant files are committed (python -m studies.fidelity writes them)"
        data = json.loads(path.read_text(encoding="utf-8"))
        assert SMGDesign.model_validate(data) == build()
        assert data["distal"]["locked_hinges"] == "all"
