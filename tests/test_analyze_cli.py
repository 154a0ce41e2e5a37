"""`smg analyze` and `smg frequencies`: files written, JSON shapes, bad input."""

import csv
import json

import numpy as np
import pytest

from app.cli import main
from model import preset
from model.smg.dynamics import natural_frequencies


def test_analyze_writes_plots_and_histories(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["analyze", "reference", "--out", str(out), "--samples", "21", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    pngs = {"cycle.png", "torques.png", "joint_forces.png", "joint_moments.png", "stiffness.png",
            "frequencies.png", "harmonics.png", "sensitivities.png"}
    names = {p.name for p in out.iterdir()}
    assert pngs | {"cycle.csv", "joints.csv", "analysis.json"} == names  # no temporary files left
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.DictReader((out / "cycle.csv").open()))
    assert len(rows) == 21 and float(rows[0]["t"]) == 0.0 and float(rows[-1]["t"]) == 0.5
    assert {"tau_I1", "kappa_t", "f1_hz", "theta_II3", "dkappa_t_dI_distal_tr_n"} <= set(rows[0])
    doc = json.loads((out / "analysis.json").read_text())
    assert doc["summary"]["harmonics_needed"] == summary["harmonics_needed"]
    assert summary["all_poses_ok"] and summary["power_balance_max_error_W"] < 1e-8
    f = natural_frequencies(preset(), cycle=21)
    assert np.isclose(summary["lowest_frequency_hz"], np.min(f.frequencies_hz[0, :, 0]))


def test_analyze_bad_input(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["analyze", "reference", "--out", str(f)]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert main(["analyze", "reference", "--out", str(tmp_path / "o"), "--samples", "1"]) == 2
    assert "--samples" in capsys.readouterr().err


def test_frequencies_json(capsys):
    assert main(["frequencies", "reference", "--pose", "0.3,0,0.991,0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = natural_frequencies(preset(), np.array([[0.3, 0, 0.991, 0]])).frequencies_hz[0, 0]
    assert np.allclose(out["frequencies_hz"], ref) and len(out["frequencies_hz"]) == 20
    assert main(["frequencies", "reference", "--pose", "0.3,0,0.991,0", "--pose", "0.3,0,2.5,0", "--json"]) == 0
    two = json.loads(capsys.readouterr().out)["results"]
    assert two[0]["reachable"] and not two[1]["reachable"] and two[1]["frequencies_hz"] is None
    assert main(["frequencies", "reference", "--lumped"]) == 0
    assert "lumped" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [["frequencies", "reference", "--pose", "0.3,0"], ["frequencies", "/nope.json"]])
def test_frequencies_bad_input(argv, capsys):
    assert main(argv) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
