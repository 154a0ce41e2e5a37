"""Construction presets, the comparison table, the layup encoding, and their CLI."""

import json

import numpy as np
import pytest
from fe_frame import Frame
from fe_models import add_pi_joint

from app.cli import main
from model import DesignBatch, evaluate_stiffness, preset
from model.members.laminate import PlyArrays, laminate
from model.members.layup_encoding import LayupEncoding
from model.members.properties import section_properties
from model.parts import PiJointSpec
from model.smg.constructions import (
    AXES,
    clamped_diagonal,
    comparison_table,
    construction_presets,
    construction_warnings,
    with_construction,
)


def test_presets_cover_the_thesis_variants():
    p = construction_presets()
    assert set(p["proximal"]) == {"aluminium-frames", "two-boxes", "three-tubes"}
    assert set(p["distal"]) == {"four-aluminium-bars", "three-tubes"}
    ref = preset()
    assert p["proximal"]["aluminium-frames"].members == ref.proximal.members  # the reference
    assert p["distal"]["four-aluminium-bars"].members == ref.distal.members
    assert p["proximal"]["three-tubes"].members[0].section.diameter == 0.05
    assert p["distal"]["three-tubes"].members[0].section.layup == [0, 90, 90, 0]
    assert p["proximal"]["two-boxes"].members[0].section.layup == [0, 90, 0]


@pytest.mark.parametrize("name", ["two-boxes", "three-tubes"])
def test_clamped_diagonal_against_opensees(name):
    """The table's proximal numbers: body 1 clamped, at c2, joint frame, against an FE frame."""
    design = with_construction(preset(), "proximal", name)
    diag = clamped_diagonal(design, "proximal")
    spec = design.to_interchange()["proximal"]
    props = [(p.ea, p.gj, p.ei_n, p.ei_p) for p in (section_properties(m.section, design.materials)
                                                    for m in design.proximal.members)]
    d, p, n = np.eye(3)[0], np.eye(3)[1], np.eye(3)[2]  # joint frame = F0 here
    fr = Frame()
    c2 = design.geometry.l2 * d
    master = fr.node(c2)
    add_pi_joint(fr, spec, design.to_interchange()["materials"], np.zeros(3), c2, n, p, None, master, props=props)
    k_fe = fr.stiffness_at(master)
    assert np.allclose([diag[a] for a in AXES], np.diag(k_fe), rtol=1e-6)


def test_comparison_table_and_json(capsys):
    rows = comparison_table()
    assert len(rows) == 5
    distal = {r["name"]: r for r in rows if r["joint"] == "distal"}
    # all distal hinges passive: the circular translation along q is free
    assert all(r["stiffness_diagonal"]["tr_q"] == 0.0 for r in distal.values())
    # the thesis: the composite distal tubes are lighter than the aluminium bars
    assert distal["three-tubes"]["mass_kg"] < distal["four-aluminium-bars"]["mass_kg"]
    assert main(["constructions", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["constructions"]
    assert [r["name"] for r in out] == [r["name"] for r in rows]
    for r in out:
        assert set(r["stiffness_diagonal"]) == {"rot_d", "rot_n", "rot_q", "tr_d", "tr_n", "tr_q"}
        assert r["joint"] in ("proximal", "distal") and r["mass_kg"] > 0
    assert main(["constructions"]) == 0
    assert "two-boxes" in capsys.readouterr().out


def test_laminate_cli_json(capsys):
    assert main(["laminate", "0,90,90,0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    lam = laminate(np.array([0.0, 90, 90, 0]), PlyArrays(*map(np.asarray, (130e9, 10e9, 2.14e9, 0.3, 1547.0,
                                                                             0.00017))))
    assert np.allclose(out["A"], lam.A) and np.allclose(out["D"], lam.D) and np.shape(out["B"]) == (3, 3)
    assert np.isclose(out["Ex"], lam.Ex) and np.isclose(out["nuxy"], lam.nuxy)
    assert out["symmetric"] and out["balanced"]


@pytest.mark.parametrize("argv", [["laminate", "-45,45", "--json"], ["laminate", "--json", "-45,45"],
                                  ["laminate", "-45,45", "--material", "ltm25", "--json"],
                                  ["laminate", "--material=ltm25", "-45,45", "--json"],
                                  ["laminate", "--material", "ltm25", "-45,45", "--json"]])
def test_a_layup_that_starts_with_a_negative_angle(argv, capsys):
    """`smg laminate -45,45`: the layup, not an unknown option (a ±45 pair: balanced, A16 = 0)."""
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    lam = laminate(np.array([-45.0, 45.0]), PlyArrays(*map(np.asarray, (130e9, 10e9, 2.14e9, 0.3, 1547.0, 0.00017))))
    assert out["layup"] == [-45.0, 45.0] and np.allclose(out["A"], lam.A) and out["balanced"]


@pytest.mark.parametrize(
    "argv,msg",
    [(["laminate", ""], "layup: empty"), (["laminate", "0,91"], "layup.1: ply angle 91"),
     (["laminate", "0,90", "--material", "kevlar"], "unknown ply material 'kevlar'"),
     (["laminate", "-45,x"], "layup: expected comma-separated ply angles in degrees, got '-45,x'")],
)
def test_laminate_cli_bad_input(argv, msg, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and msg in err[0]


def test_unsymmetric_layup_is_flagged_not_refused(capsys):
    spec = construction_presets()["distal"]["three-tubes"].model_dump(mode="json")
    for m in spec["members"]:
        m["section"]["layup"] = [0, 45]
    d = with_construction(preset(), "distal", spec)
    w = construction_warnings(d)
    assert any("unsymmetric" in x for x in w) and any("unbalanced" in x for x in w)
    assert evaluate_stiffness(d).ok.all()


def test_encoding_round_trips_the_presets():
    for joint, presets in construction_presets().items():
        enc = LayupEncoding(joint=joint)
        for name, spec in presets.items():
            x = enc.encode(spec)
            lo, hi = enc.bounds()
            assert np.all((lo <= x) & (x <= hi)), name
            back = enc.decode(x)
            assert back.members == spec.members and back.spacing == spec.spacing, name


def test_encoding_rejects_what_it_cannot_represent():
    spec = preset().distal.model_dump(mode="json")
    spec["members"][0]["offset"] = 0.01  # not evenly spread
    with pytest.raises(ValueError, match="arranged"):
        LayupEncoding(joint="distal").encode(PiJointSpec.model_validate(spec))


@pytest.mark.parametrize("symmetric,balanced", [(True, False), (True, True), (False, True), (False, False)])
def test_every_vector_decodes_to_a_valid_evaluable_construction(symmetric, balanced):
    rng = np.random.default_rng(8)
    base = preset()
    designs = []
    for joint in ("proximal", "distal"):
        enc = LayupEncoding(joint=joint, symmetric=symmetric, balanced=balanced)
        lo, hi = enc.bounds()
        for x in rng.uniform(lo - 0.5, hi + 0.5, (12, lo.size)):  # also out of bounds: clipped
            spec = enc.decode(x)
            lam_secs = [m.section for m in spec.members if m.section.kind.startswith("laminate")]
            for s in lam_secs:
                layup = s.layup
                if symmetric:
                    assert layup == layup[::-1]
                if balanced:
                    angled = [a for a in layup if a not in (0.0, 90.0)]
                    assert sorted(angled) == sorted(-a for a in angled)
            designs.append(with_construction(base, joint, spec))
    res = evaluate_stiffness(designs)
    assert res.ok.all() and np.all(res.kappa_t > 0)


def test_batched_over_different_constructions_equals_one_by_one():
    base = preset()
    designs = [
        base,
        with_construction(base, "proximal", "two-boxes"),
        with_construction(base, "proximal", "three-tubes"),
        with_construction(with_construction(base, "distal", "three-tubes"), "proximal", "three-tubes"),
    ]
    batch = evaluate_stiffness(designs, cycle=17)
    assert batch.ok.all()
    for i, d in enumerate(designs):
        one = evaluate_stiffness(d, np.asarray(batch.poses[i, ::5]))
        assert np.allclose(batch.K[i, ::5], one.K[0], rtol=1e-10, atol=1e-9 * np.abs(one.K).max())
    b = DesignBatch.from_designs(designs)
    assert b.members[0].active.shape == (4, 3)  # padded to the largest member count
