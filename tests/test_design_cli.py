"""The interchange format, validation messages and the `smg stiffness` command."""

import copy
import json
import subprocess
import sys

import numpy as np
import pytest
from pydantic import ValidationError

from app.cli import main
from model import SMGDesign, describe_validation_error, evaluate_stiffness, preset

SHARED = json.loads(preset().model_dump_json())


def test_interchange_round_trip_and_shared_reference_file(tmp_path):
    """The preset is the shared reference design; writing and reading it loses nothing."""
    from pathlib import Path

    shared = Path(__file__).resolve().parents[2] / "shared" / "design" / "reference-design.json"
    snapshot = Path(__file__).resolve().parent / "reference" / "spec" / "reference-design.json"
    d = preset()
    assert SMGDesign.model_validate(json.loads(snapshot.read_text())) == d  # the specification's file as vendored
    if shared.exists():  # and the specification itself, beside the checkout: the snapshot is current
        assert json.loads(shared.read_text()) == json.loads(snapshot.read_text())
    again = SMGDesign.model_validate(json.loads(json.dumps(d.to_interchange())))
    assert again == d


def _bad(mutate):
    data = copy.deepcopy(SHARED)
    mutate(data)
    return data


BAD = {
    "missing field": (lambda d: d["geometry"].pop("l3"), "geometry.l3: Field required"),
    "negative length": (lambda d: d["geometry"].update(l1=-0.1), "geometry.l1:"),
    "l2 <= 0": (lambda d: d["geometry"].update(l2=0.0),
                "geometry.l2: Input should be greater than or equal to 0.000001"),
    "unknown section kind": (
        lambda d: d["distal"]["members"][0]["section"].update(kind="hexagon"),
        "distal.members.0.section: Input tag 'hexagon'",
    ),
    "unknown material": (
        lambda d: d["proximal"]["members"][1]["section"].update(material="steel"),
        "proximal.members.1.section.material: unknown material 'steel'",
    ),
    "wall too thick": (
        lambda d: d["proximal"]["members"][0]["section"].update(wall=0.02),
        "proximal.members.0.section: wall",
    ),
    "no members": (lambda d: d["distal"].update(members=[]), "distal.members:"),
    "bad line": (lambda d: d["distal"]["members"][0].update(line=2), "distal.members.0.line"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_validation_errors_name_the_field(case):
    mutate, expected = BAD[case]
    with pytest.raises(ValidationError) as e:
        SMGDesign.model_validate(_bad(mutate))
    assert expected in describe_validation_error(e.value)


@pytest.mark.parametrize("case", ["missing field", "negative length", "l2 <= 0", "unknown section kind"])
def test_cli_bad_input_exits_nonzero_with_one_line(case, tmp_path, capsys):
    mutate, expected = BAD[case]
    f = tmp_path / "d.json"
    f.write_text(json.dumps(_bad(mutate)))
    assert main(["stiffness", str(f), "--pose", "0.3,0,0.991,0", "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and expected in err[0]


def test_cli_json_output(tmp_path, capsys):
    f = tmp_path / "d.json"
    f.write_text(json.dumps(SHARED))
    assert main(["stiffness", str(f), "--pose", "0.3,0,0.991,0", "--pose", "0.3,0,2.5,0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    first, second = out["results"]
    assert first["pose"] == {"x": 0.3, "y": 0.0, "z": 0.991, "phi": 0.0}
    assert first["reachable"] is True and np.array(first["K"]).shape == (6, 6)
    assert np.isclose(first["sii"], 1.0)  # the reference design against itself
    ref = evaluate_stiffness(preset())
    assert np.allclose(first["K"], ref.K[0, 0]) and np.isclose(first["kappa_t"], ref.kappa_t[0, 0])
    assert len(first["theta"]["I"]) == 4 and np.isclose(np.degrees(first["theta"]["II"][1]), 95.41, atol=0.01)
    assert second["reachable"] is False and second["K"] is None and second["reason"]


def test_cli_cycle_and_table(capsys):
    assert main(["stiffness", "reference", "--cycle", "5", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["results"]
    assert [r["t"] for r in rows] == [0.0, 0.125, 0.25, 0.375, 0.5]
    assert main(["stiffness", "reference"]) == 0
    out = capsys.readouterr().out
    assert "κ_t" in out and "K =" in out


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["stiffness", "reference", "--pose", "1,2"], "--pose: expected x,y,z,phi"),
        (["stiffness", "/no/such.json"], "no such file"),
        (["stiffness", "reference", "--cycle", "1"], "--cycle"),
    ],
)
def test_cli_usage_errors(argv, msg, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and msg in err[0]


def test_console_script_is_installed():
    r = subprocess.run([sys.executable, "-m", "app.cli", "stiffness", "reference", "--json"], capture_output=True,
                       text=True, check=True)
    assert json.loads(r.stdout)["results"][0]["reachable"] is True
