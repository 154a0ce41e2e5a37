"""`app.drawing` and `smg draw`: a to-scale top and side view of any robot at a pose.

Checked for the SMG, the Delta and the Orthoglide presets: the SVG is XML with one `member`
element per flexible member (counted from the description, not from the drawing's code); the
drawing is to scale (every member's length recovered from its two views equals its length in
the description times the scale read off the scale bar; the TCP sits at the pose); names from a
description are escaped, never markup; the CLI writes SVG and PNG; a pose out of reach is one
line on stderr, no traceback.
"""

import json
import math
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from app.cli import main
from app.drawing import robot_drawing
from model.parts import packaged_json
from model.robot.expressions import evaluate
from model.robots import any_preset, as_description

SVG = "{http://www.w3.org/2000/svg}"
PRESETS = ["reference", "delta-reference", "orthoglide-reference"]
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def drawings():
    """Each preset's SVG at its reference pose, parsed: {name: (text, root)}."""
    out = {}
    for name in PRESETS:
        text = robot_drawing(any_preset(name))
        out[name] = (text, ET.fromstring(text))
    return out


def expected_members(desc) -> list[tuple[str, float]]:
    """(name, length m) of every flexible member, from the description alone: a `member` joint is
    one (point → point2), a Π-joint or spatial parallelogram one per entry of `members` (named
    `joint.k` when unnamed), each as long as its pivot centres are apart (c1 → c2)."""
    def point(v):
        return np.array([float(evaluate(x, desc.parameters)) for x in v])

    out = []
    for j in desc.joints:
        if j.kind == "member":
            out.append((j.name, float(np.linalg.norm(point(j.point2) - point(j.point)))))
        elif j.kind in ("Pi", "SPi"):
            length = float(np.linalg.norm(point(j.c2) - point(j.c1)))
            out += [(m.name or f"{j.name}.{k + 1}", length) for k, m in enumerate(j.members)]
    return out


def subpaths(d: str) -> list[list[tuple[float, float]]]:
    """The polylines of an SVG path's `d` (M … L … [Z], absolute coordinates)."""
    out = []
    for part in re.findall(r"M[^M]*", d):
        nums = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", part)]
        out.append(list(zip(nums[0::2], nums[1::2])))
    return out


def by_class(root, cls: str) -> list:
    return [e for e in root.iter() if cls in (e.get("class") or "").split()]


def scale_from_bar(root) -> float:
    """px per m, read off the scale bar: its drawn length over the length its label states."""
    (bar,) = by_class(root, "scale-bar")
    (label,) = by_class(root, "scale-bar-label")
    mm = float(bar.get("data-length-mm"))
    assert label.text == f"{mm:g} mm"
    return (float(bar.get("x2")) - float(bar.get("x1"))) / (mm / 1000.0)


def origins(root) -> dict[str, tuple[float, float]]:
    """The page point of F0's origin in each view: where its axis arrows start."""
    out = {}
    for e in by_class(root, "frame-axis"):
        out[e.get("data-view")] = (float(e.get("x1")), float(e.get("y1")))
    return out


# ---- the document and its members ---------------------------------------------------------


@pytest.mark.parametrize("name", PRESETS)
def test_one_member_element_per_flexible_member(name, drawings):
    text, root = drawings[name]
    assert root.tag == f"{SVG}svg"
    want = sorted(n for n, _ in expected_members(as_description(any_preset(name))))
    assert len(want) == {"reference": 12, "delta-reference": 9, "orthoglide-reference": 6}[name]
    members = by_class(root, "member")
    assert sorted(e.get("data-member") for e in members) == want
    for e in members:  # one line in each view
        assert e.tag == f"{SVG}path"
        assert [len(s) for s in subpaths(e.get("d"))] == [2, 2]
    # every rigid body, a joint circle per kinematic pair and view, the TCP, the ground
    desc = as_description(any_preset(name))
    assert sorted(e.get("data-body") for e in by_class(root, "body")) == sorted(b.name for b in desc.bodies)
    pairs = [j for j in desc.joints if j.kind in ("R", "P", "H", "C", "U", "S", "F")]
    joints = by_class(root, "joint")
    assert sorted(e.get("data-joint") for e in joints) == sorted(j.name for j in pairs)
    assert all(len(e.findall(f"{SVG}circle")) == 2 for e in joints)
    assert len(by_class(root, "tcp")) == 1 and len(by_class(root, "ground")) == 1


@pytest.mark.parametrize("name", PRESETS)
def test_each_parallelogram_has_its_two_short_bars(name, drawings):
    """With its two long bars (members), each Π-joint's or spatial parallelogram's layer of
    members has a short bar on each of its two bodies: four bars, closing the parallelogram."""
    _, root = drawings[name]
    desc = as_description(any_preset(name))
    for j in desc.joints:
        if j.kind not in ("Pi", "SPi"):
            continue
        layers = {m.offset_n for m in j.members} if j.kind == "Pi" else {0}
        bars = [e for e in by_class(root, "pi-bar") if e.get("data-joint") == j.name]
        assert len(bars) == 2 * len(layers), j.name
        ends = {p for e in by_class(root, "member") if e.get("data-joint") == j.name
                for s in subpaths(e.get("d")) for p in s}
        for e in bars:
            for p in subpaths(e.get("d"))[0]:  # the short bars end at the members' ends
                assert min(math.dist(p, q) for q in ends) < 0.02, (j.name, p)


# ---- to scale ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", PRESETS)
def test_members_drawn_to_scale(name, drawings):
    """Each member's top view gives its dx, dy, its side view dx, dz, on one scale: the length
    √(dx² + dy² + dz²) over the scale bar's px per m is the member's length in the description."""
    _, root = drawings[name]
    scale = scale_from_bar(root)
    assert scale == pytest.approx(float(root.get("data-scale-px-per-m")), rel=1e-4)
    lengths = dict(expected_members(as_description(any_preset(name))))
    for e in by_class(root, "member"):
        (ta, tb), (sa, sb) = subpaths(e.get("d"))
        dx, dy = tb[0] - ta[0], tb[1] - ta[1]
        dx_side, dz = sb[0] - sa[0], sb[1] - sa[1]
        assert dx_side == pytest.approx(dx, abs=0.02)  # the same X scale in both views
        drawn = math.sqrt(dx * dx + dy * dy + dz * dz) / scale
        assert drawn == pytest.approx(lengths[e.get("data-member")], rel=1e-3, abs=1e-4), e.get("data-member")


def test_delta_arms_to_scale_at_a_pose():
    """At a pose off the reference one, the Delta's upper arms and forearms keep their lengths of
    the design (its geometry), the TCP is drawn at the pose, and the base is at the top of the
    side view (Z down)."""
    design = any_preset("delta-reference")
    pose = (-0.05, 0.03, 0.8)
    root = ET.fromstring(robot_drawing(design, pose))
    scale = scale_from_bar(root)
    g = design.geometry
    members = {e.get("data-member"): subpaths(e.get("d")) for e in by_class(root, "member")}
    for name, (top, side) in members.items():
        dx, dy = top[1][0] - top[0][0], top[1][1] - top[0][1]
        dz = side[1][1] - side[0][1]
        want = g.upper_arm if name.startswith("arm") else g.forearm
        assert math.sqrt(dx * dx + dy * dy + dz * dz) / scale == pytest.approx(want, rel=1e-3), name
    # arm1 lies in the X–Z plane: its side view shows its true length
    (a, b) = members["arm1"][1]
    assert math.dist(a, b) == pytest.approx(g.upper_arm * scale, rel=1e-3)
    o = origins(root)
    (tcp,) = by_class(root, "tcp")
    top, _, side, _ = subpaths(tcp.get("d"))  # the cross: two strokes per view
    centre_top = ((top[0][0] + top[1][0]) / 2, top[0][1])
    centre_side = ((side[0][0] + side[1][0]) / 2, side[0][1])
    assert centre_top == pytest.approx((o["top"][0] + scale * pose[0], o["top"][1] + scale * pose[1]), abs=0.02)
    assert centre_side == pytest.approx((o["side"][0] + scale * pose[0], o["side"][1] + scale * pose[2]), abs=0.02)
    (ground,) = by_class(root, "ground")
    base_side = subpaths(ground.get("d"))[1]
    assert max(y for _, y in base_side) < centre_side[1] - 0.5 * scale  # the base well above the platform


# ---- names are text, never markup -------------------------------------------------------------


EVIL = "<script>alert(1)</script>"


def evil_orthoglide() -> dict:
    """The Orthoglide with a body, a member, a joint and the robot named as markup (and a control
    character, which XML cannot hold even escaped)."""
    data = packaged_json("orthoglide-reference.json")
    rename = {"platform": EVIL}
    for b in data["bodies"]:
        b["name"] = rename.get(b["name"], b["name"])
    for j in data["joints"]:
        j["parent"], j["child"] = rename.get(j["parent"], j["parent"]), rename.get(j["child"], j["child"])
        for m in j.get("members", []):
            if m.get("name") == "leg1a":
                m["name"] = EVIL + "&"
    data["platform"]["body"] = EVIL
    data["name"] = '</svg><svg onload="alert(2)"><script>alert(3)</script>\x01'
    data["joints"][0]["name"] = "P1\"><script>alert(4)</script>"
    return data


def test_names_are_escaped():
    data = evil_orthoglide()
    from model.robots import design_from_data

    desc = design_from_data(data)
    assert desc.platform.body == EVIL
    text = robot_drawing(desc)
    root = ET.fromstring(text)  # still one well-formed document
    assert not [e for e in root.iter() if e.tag.split("}")[-1].lower() == "script"]
    assert "<script" not in text and "<svg onload" not in text and "\x01" not in text
    assert not [e for e in root.iter() if any(k.lower().startswith("on") for k in e.attrib)]
    assert "&lt;script&gt;" in text
    assert [e.get("data-body") for e in by_class(root, "platform")] == [EVIL]
    assert EVIL + "&" in [e.get("data-member") for e in by_class(root, "member")]
    assert "P1\"><script>alert(4)</script>" in [e.get("data-joint") for e in by_class(root, "joint")]
    assert root.find(f"{SVG}title").text.startswith("</svg><svg onload")
    assert len(root.findall(f".//{SVG}svg")) == 0  # no nested document smuggled in


# ---- the command line -------------------------------------------------------------------------


@pytest.mark.parametrize("name,pose", [("reference", "0.3,0.05,0.95,0.2"), ("delta-reference", "-0.05,0,0.8"),
                                       ("orthoglide-reference", None)])
def test_cli_writes_svg_and_png(name, pose, tmp_path, capsys):
    for suffix in ("svg", "png"):
        out = tmp_path / f"robot.{suffix}"
        argv = ["draw", name, "--out", str(out)] + ([] if pose is None else ["--pose", pose])
        assert main(argv) == 0, capsys.readouterr().err
        data = out.read_bytes()
        if suffix == "png":
            assert data[:8] == b"\x89PNG\r\n\x1a\n"
        else:
            root = ET.fromstring(data)
            assert len(by_class(root, "member")) == len(expected_members(as_description(any_preset(name))))
    assert "wrote" in capsys.readouterr().out


def test_cli_reads_a_description_file(tmp_path, capsys):
    design = tmp_path / "evil.json"
    design.write_text(json.dumps(evil_orthoglide()))
    out = tmp_path / "evil.svg"
    assert main(["draw", str(design), "--pose=0.01,0,-0.02", "--out", str(out)]) == 0, capsys.readouterr().err
    assert "<script" not in out.read_text()


def one_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("name,pose", [("reference", "0.3,0,2.5,0"), ("delta-reference", "0,0,3"),
                                       ("orthoglide-reference", "0.9,0,0")])
def test_cli_pose_out_of_reach(name, pose, tmp_path, capsys):
    out = tmp_path / "robot.svg"
    line = one_error(capsys, ["draw", name, "--pose", pose, "--out", str(out)])
    assert "out of reach" in line
    assert not out.exists()
    with pytest.raises(ValueError, match="out of reach"):
        robot_drawing(any_preset(name), [float(v) for v in pose.split(",")])


def test_cli_bad_arguments(tmp_path, capsys):
    assert "--pose" in one_error(capsys, ["draw", "delta-reference", "--pose", "0,0", "--out", str(tmp_path / "a.svg")])
    assert "--out" in one_error(capsys, ["draw", "delta-reference", "--out", str(tmp_path / "a.pdf")])
    assert "--out" in one_error(capsys, ["draw", "delta-reference", "--out", str(tmp_path / "no" / "a.svg")])
    assert "no-such" in one_error(capsys, ["draw", "no-such", "--out", str(tmp_path / "a.svg")])


def test_cli_process_out_of_reach_no_traceback(tmp_path):
    """The installed entry point as a process: status 2, one line on stderr, no traceback."""
    out = tmp_path / "robot.png"
    proc = subprocess.run([sys.executable, "-m", "app.cli", "draw", "delta-reference", "--pose=-0.05,0,3",
                           "--out", str(out)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: pose out of reach"), proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()
