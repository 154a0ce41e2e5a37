"""Optimum design of any described robot: design spaces by variables, the objective library against
independent computations (the OpenSees model's compliance, Lagrange's equations from positions,
the closed-form inverse kinematics of the reference model, geometry and masses by hand), invalid
variables as constraint violations, spec errors naming the field, exact resume and Dask."""

import copy
import json
import math

import numpy as np
import pytest
from pydantic import ValidationError

from model import describe_validation_error
from model.robots import any_preset, as_description
from optimizer import OptimizationRun, resolve_spec
from optimizer.quantities import population_quantities, required_points
from optimizer.spec import ObjectiveSpec, RequiredWorkspaceSpec

SMALL_DELTA = {"preset": "delta", "algorithm": {"population": 12, "generations": 4, "seed": 3},
               "evaluation": {"samples": 8}}


def _q(name, mode=None, **kw):
    return ObjectiveSpec(name=name, mode=mode, **kw)


def test_deflection_is_the_opensees_models_compliance_times_the_wrench():
    """|δ| (µm) under 100 N along +Z and under a wrench with a moment, against the independent FE
    model's compliance (six unit loads) at the reference pose."""
    from reference import delta_opensees as fe

    d = any_preset("delta-reference")
    w2 = [2.0, -1.0, 0.5, 30.0, -40.0, 80.0]
    got = population_quantities([d], [_q("deflection"), _q("deflection", wrench=w2)], 8, False, None)
    c = fe.compliance(d.to_interchange(), np.array(d.reference_pose.as_tuple()))
    for w, key in (([0, 0, 0, 0, 0, 100.0], "deflection_pose"), (w2, "deflection_pose[2,-1,0.5,30,-40,80]")):
        u = c @ np.array(w)
        assert got[key][0] == pytest.approx(1e6 * np.linalg.norm(u[3:]), rel=1e-6)


@pytest.mark.parametrize("name", ["delta-reference", "orthoglide-reference"])
def test_peak_torque_and_power_are_lagranges_along_the_cycle(name):
    """The largest |τ| and |τ q̇| over the actuators and the cycle's instants, τ from Lagrange's
    equations with T and V from positions alone (tests/test_robot_dynamics)."""
    from test_robot_dynamics import _robot, _tau_by_lagrange

    from model.robot.analysis import robot_cycle_trajectory
    from model.robot.dynamics import robot_inverse_dynamics

    r = _robot(name)
    x, xd, xdd = robot_cycle_trajectory(r, 8)
    tau = _tau_by_lagrange(r, x, xd, xdd)
    qd = robot_inverse_dynamics(r, x, xd, xdd).qd_actuated  # rates: kinematics, checked elsewhere
    design = any_preset(name)
    got = population_quantities([design], [_q("peak_torque"), _q("peak_power")], 8, False, None)
    assert got["peak_torque"][0] == pytest.approx(np.max(np.abs(tau)), rel=1e-6)
    assert got["peak_power"][0] == pytest.approx(np.max(np.abs(tau * qd)), rel=1e-6)


def test_condition_number_by_its_definition_on_the_reference_model():
    """cond(∂θ/∂x) with ∂θ/∂x by central differences of the reference model's closed-form inverse
    kinematics (tests/reference), at the reference pose and at an off-centre pose."""
    from reference import delta_opensees as fe

    d = any_preset("delta-reference")
    data = d.to_interchange()
    for shift in ([0, 0, 0], [0.12, -0.08, 0.05]):
        dd = copy.deepcopy(data)
        p0 = np.array(d.reference_pose.as_tuple()) + shift
        dd["reference_pose"] = dict(zip("xyz", p0.tolist()))
        h = 1e-6
        a = np.stack([(fe.inverse_kinematics(data, p0 + h * e)[0] - fe.inverse_kinematics(data, p0 - h * e)[0])
                      / (2 * h) for e in np.eye(3)], -1)
        s = np.linalg.svd(a, compute_uv=False)
        design = type(d).model_validate(dd)
        got = population_quantities([design], [_q("condition_number")], 8, False, None)["condition_number_pose"][0]
        assert got == pytest.approx(s[0] / s[-1], rel=1e-6)


def test_footprint_and_masses_by_hand():
    """The Orthoglide's installation radius: its three rails' ground points (the description's
    joint points, read by hand); the Delta given as a general description: its base radius; the
    Delta's moving mass: elbows, platform, three rectangular-tube arms and six laminate bars by
    their sections' areas (the family path) and the same from its description (the generic path)."""
    o = any_preset("orthoglide-reference")
    data = o.to_interchange()
    pars = {k: float(v) for k, v in data["parameters"].items()}
    got = population_quantities([o], [_q("footprint")], 8, False, None)["footprint"][0]
    rails = [j for j in data["joints"] if j.get("parent") == "ground"]
    pts = []
    for j in rails:
        pts.append([float(eval(str(c), {"__builtins__": {}}, pars)) for c in j["point"]])  # noqa: S307 (numbers)
    assert got == pytest.approx(max(math.hypot(p[0], p[1]) for p in pts), rel=1e-12)

    d = any_preset("delta-reference")
    dd = d.to_interchange()
    desc = as_description(d)
    assert population_quantities([desc], [_q("footprint")], 8, False, None)["footprint"][0] == pytest.approx(
        dd["geometry"]["base_radius"], rel=1e-12)
    g, arm, bar = dd["geometry"], dd["upper_arm"]["section"], dd["forearm"]["section"]
    al, ply = dd["materials"]["al6061"], dd["materials"]["ltm25"]
    b, h, t = arm["width_n"], arm["depth_p"], arm["wall"]
    arm_area = b * h - (b - 2 * t) * (h - 2 * t)
    wall = len(bar["layup"]) * ply["t"]
    bar_mass_per_length = 2 * math.pi * (bar["diameter"] - wall) / 2 * ply["rho"] * wall  # mid-line ring
    members = 3 * al["rho"] * arm_area * g["upper_arm"] + 6 * bar_mass_per_length * g["forearm"]
    moving = 3 * dd["bodies"]["elbow"]["mass"] + dd["bodies"]["platform"]["mass"] + members
    for design in (d, desc):
        got = population_quantities([design], [_q("moving_mass"), _q("member_mass")], 8, False, None)
        assert got["moving_mass"][0] == pytest.approx(moving, rel=1e-12)
        assert got["member_mass"][0] == pytest.approx(members, rel=1e-12)


def test_required_workspace_by_the_reference_models_kinematics():
    """The fraction of a cylinder's points missed, against the reference model's closed-form IK
    with the Delta's limits (upper arms within −40°…90°, bars within 40° of their limb's plane)
    computed by hand; the reference Delta covers r 0.4 m, z 0.6–0.9 m and a Delta with short
    forearms does not."""
    from reference import delta_opensees as fe

    req = RequiredWorkspaceSpec(cylinder={"radius": 0.4, "z": [0.6, 0.9]}, points=4)
    pts = required_points(req)
    base = any_preset("delta-reference")
    short = copy.deepcopy(base.to_interchange())
    short["geometry"]["forearm"] = 0.7
    short_design = type(base).model_validate(short)

    def by_hand(data):
        missed = 0
        for p in pts:
            theta, ok = fe.inverse_kinematics(data, p)
            if ok:
                deg = np.degrees(theta)
                ok = bool(np.all((deg >= -40) & (deg <= 90)))
            if ok:
                geo = fe.delta_geometry(data, p)
                for k in range(3):
                    for i in range(2):
                        v = geo["platform_balls"][k, i] - geo["elbow_balls"][k, i]
                        t_axis = geo["t"][k]
                        ok &= math.degrees(math.asin(min(1.0, abs(v @ t_axis) / np.linalg.norm(v)))) <= 40
            missed += not ok
        return missed / len(pts)

    got = population_quantities([base, short_design], [_q("kappa_t")], 8, False, req)["required_missed"]
    assert got[0] == 0.0 and got[1] > 0.05
    assert got[1] == pytest.approx(by_hand(short), abs=1e-12)
    assert by_hand(base.to_interchange()) == 0.0


def test_a_variable_that_breaks_the_design_is_a_violation_with_its_reason():
    spec = resolve_spec(dict(SMALL_DELTA, design_space={"variables": [
        {"path": "forearm.section.diameter", "bounds": [-0.01, 0.03]},
        {"path": "geometry.forearm", "bounds": [0.3, 1.0]}]}))
    run = OptimizationRun(spec)
    ev = run.problem.evaluate_population(np.array([[-0.005, 0.8], [0.02, 0.8], [0.02, 0.31]]))
    assert ev.G[0, 0] > 0 and "forearm.section.diameter" in ev.reason[0]
    assert ev.G[1, 0] == 0 and ev.reason[1] == "" and np.all(ev.G[1] <= 0)
    assert ev.G[2, 0] > 0 and "not evaluable" in ev.reason[2]
    assert np.all(np.isfinite(ev.F)) and np.all(np.isfinite(ev.G))


@pytest.mark.parametrize("over, words", [
    ({"design_space": {"variables": [{"path": "geometry.upper_arms", "bounds": [0.2, 0.3]}]}},
     "design_space.variables.0.path: 'geometry.upper_arms': no field 'upper_arms'"),
    ({"design_space": {"variables": [{"path": "geometry.upper_arm", "bounds": [0.3, 0.2]}]}},
     "design_space.variables.0: bounds: lower bound 0.3 must be below the upper bound 0.2"),
    ({"design_space": {"variables": [{"path": "forearm.section.layup", "choices": [[0, 0, 0, 0], [0, 200]]}]}},
     "design_space.variables.0.choices.1: not a value of 'forearm.section.layup'"),
    ({"robot": "nowhere"}, "robot: unknown design preset 'nowhere'"),
    ({"objectives": [{"name": "deflection", "mode": "cycle_min"}]}, "deflection has the modes"),
    ({"constraints": {"limits": [{"name": "moving_mass"}]}}, "a limit needs `min` or `max`"),
])
def test_spec_errors_name_the_field(over, words, tmp_path, capsys):
    with pytest.raises(ValidationError) as e:
        resolve_spec(dict(SMALL_DELTA, **over))
    assert words in describe_validation_error(e.value).splitlines()[0]
    from app.cli import main

    path = tmp_path / "spec.json"
    path.write_text(json.dumps(dict(SMALL_DELTA, **over)))
    assert main(["optimize", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert words in capsys.readouterr().err


def test_the_api_refuses_a_bad_variable_naming_the_field(tmp_path):
    from fastapi.testclient import TestClient

    from app.api import create_app
    from app.settings import Settings

    app = create_app(Settings(db_url=f"sqlite:///{tmp_path / 'runs.db'}"))
    with TestClient(app, base_url="http://127.0.0.1") as client:
        body = dict(SMALL_DELTA, design_space={"variables": [{"path": "geometry.nope", "bounds": [0.2, 0.3]}]})
        r = client.post("/runs", json=body, headers={"Origin": "http://127.0.0.1"})
        assert r.status_code == 422, r.text
        assert "design_space.variables.0.path" in json.dumps(r.json())
        r = client.post("/runs", json=SMALL_DELTA, headers={"Origin": "http://127.0.0.1"})
        assert r.status_code == 201, r.text


def test_a_delta_study_resumes_exactly_and_gives_the_same_front_on_dask():
    from distributed import Client, LocalCluster

    spec = resolve_spec(dict(SMALL_DELTA, evaluation={"samples": 8, "chunk": 5}))
    whole = OptimizationRun(spec)
    res = whole.run()
    part = OptimizationRun(spec)
    for _ in range(2):
        part.step()
    resumed = OptimizationRun.from_state(part.state())
    res2 = resumed.run()
    assert np.array_equal(res.X, res2.X) and np.array_equal(res.F, res2.F)
    assert [h["hypervolume"] for h in whole.history] == [h["hypervolume"] for h in resumed.history]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        remote = OptimizationRun(spec, client=client).run()
    assert np.array_equal(res.X, remote.X) and np.array_equal(res.F, remote.F)
    rows = res.rows()
    assert rows and all(r["required_missed"] == 0 and r["member_mass"] <= 3.0 for r in rows)
    # each front member carries its design: read back, it has the front's κ_t
    from model.robots import design_from_data

    d0 = design_from_data(rows[0]["design"])
    again = population_quantities([d0], [_q("kappa_t", "cycle_min")], 8, True, None)
    assert again["kappa_t_cycle_min"][0] == pytest.approx(rows[0]["kappa_t_cycle_min"], rel=1e-12)


def test_old_smg_specs_are_unchanged():
    """The thesis space's run: no new field in its rows but each member's design; its κ_t, κ_r
    the evaluator's for that design."""
    from model import evaluate_stiffness
    from model.robots import design_from_data

    spec = resolve_spec({"preset": "thesis", "algorithm": {"population": 8, "generations": 2, "seed": 2}})
    res = OptimizationRun(spec).run()
    rows = res.rows()
    assert rows and set(rows[0]) == {"l0", "theta2_deg", "theta3_deg", "w_II", "a_II", "a_I", "l2", "l3", "kappa_t",
                                     "kappa_r", "workspace_m3", "cycle_ok_fraction", "kappa_t_pose", "kappa_r_pose",
                                     "mass_kg", "sii", "design"}
    d = design_from_data(rows[0]["design"])
    assert evaluate_stiffness(d).kappa_t[0, 0] == pytest.approx(rows[0]["kappa_t"], rel=1e-12)


def test_member_stresses_by_hand_for_the_delta_at_rest():
    """The Delta at rest at its reference pose (the centre: the three limbs alike), gravity only: each
    of the six bars carries T = m_p g / (6 |b_z|) (b the unit bar direction from the reference
    model's geometry), so σ = T/A with A the laminate tube's mid-line ring 2πrt; each upper arm is
    loaded at its elbow E by its two bars (2T b) and the elbow's weight, so at its root B the
    bending moment is |(E − B) × F| and the axial force F·x: σ = |N|/A + M c/I of the hollow
    rectangle (the larger of its two c/I)."""
    from reference import delta_opensees as fe

    from model.robot import compile_robot
    from model.robot.stresses import robot_member_stresses
    from model.robots import design_from_data

    data = any_preset("delta-reference").to_interchange()
    data["materials"]["al6061"]["allowable_stress"] = 92e6
    data["materials"]["ltm25"]["allowable_stress"] = 150e6
    r = compile_robot(as_description(design_from_data(data)))
    p = np.array([[[0.0, 0.0, 0.75]]])
    z = np.zeros_like(p)
    res = robot_member_stresses(r, p, z, z)
    assert res.ok.all()
    geo = fe.delta_geometry(data, p[0, 0])
    g = 9.81
    m_p, m_e = data["bodies"]["platform"]["mass"], data["bodies"]["elbow"]["mass"]
    bar = data["forearm"]["section"]
    t = len(bar["layup"]) * data["materials"]["ltm25"]["t"]
    rr = (bar["diameter"] - t) / 2
    arm = data["upper_arm"]["section"]
    b, h, w = arm["width_n"], arm["depth_p"], arm["wall"]
    area = b * h - (b - 2 * w) * (h - 2 * w)
    c_over_i = max((h / 2) / ((b * h**3 - (b - 2 * w) * (h - 2 * w) ** 3) / 12),
                   (b / 2) / ((h * b**3 - (h - 2 * w) * (b - 2 * w) ** 3) / 12))
    for k in range(3):
        d = geo["bar_dir"][k]  # from the elbow to the platform
        tension = m_p * g / (6 * abs(d[2]))
        for name in (f"bar{k + 1}a", f"bar{k + 1}b"):
            i = res.members.index(name)
            assert res.axial[0, 0, i] == pytest.approx(tension, rel=1e-9)
            assert res.sigma[0, 0, i] == pytest.approx(tension / (2 * math.pi * rr * t), rel=1e-9)
            assert res.ratio[0, 0, i] == pytest.approx(res.sigma[0, 0, i] / 150e6, rel=1e-12)
        e, bb = geo["E"][k], geo["B"][k]
        force = 2 * tension * d + m_e * g * np.array([0.0, 0.0, 1.0])  # on the arm at E: bars pull, weight
        x = (e - bb) / np.linalg.norm(e - bb)
        moment = np.linalg.norm(np.cross(e - bb, force))
        sigma = abs(force @ x) / area + moment * c_over_i
        assert res.sigma[0, 0, res.members.index(f"arm{k + 1}")] == pytest.approx(sigma, rel=1e-9)


def test_the_deltas_closed_form_stresses_are_the_generic_mechanics():
    """The family plug-in (closed-form rates and accelerations, six bar tensions from the platform's
    equilibrium, each arm from its elbow's) against the generic d'Alembert loads on the structure,
    along the cycle, for designs with a tool offset and an offset platform centre of mass."""
    from model.delta.stresses import delta_cycle_stresses
    from model.robot import compile_robot
    from model.robot.analysis import robot_cycle_trajectory
    from model.robot.stresses import robot_member_stresses
    from model.robots import design_from_data

    base = any_preset("delta-reference").to_interchange()
    base["materials"]["al6061"]["allowable_stress"] = 92e6
    base["materials"]["ltm25"]["allowable_stress"] = 150e6
    rng = np.random.default_rng(4)
    designs = []
    for _ in range(3):
        d = copy.deepcopy(base)
        d["geometry"]["upper_arm"] = float(rng.uniform(0.3, 0.4))
        d["geometry"]["tool_offset"] = float(rng.uniform(0.0, 0.05))
        d["bodies"]["platform"]["com"] = [0.01, -0.005, 0.02]
        d["bodies"]["platform"]["mass"] = float(rng.uniform(0.5, 3.0))
        designs.append(design_from_data(d))
    r = compile_robot([as_description(d) for d in designs])
    x, xd, xdd = robot_cycle_trajectory(r, 11)
    generic = np.nanmax(robot_member_stresses(r, x, xd, xdd).ratio, -1)
    fast, ok = delta_cycle_stresses(designs, 11)
    assert ok.all() and np.max(np.abs(fast / generic - 1)) < 1e-10


def test_a_worker_runs_a_delta_study_submitted_to_the_api(tmp_path):
    """POST /runs with a spec by variables, a worker claims and finishes it, and GET /runs/{id}/front
    answers the front in natural units with each member's design (CSV without it)."""
    from fastapi.testclient import TestClient

    from app.api import create_app
    from app.settings import Settings
    from app.storage import open_store
    from app.worker import work_once
    from model.robots import design_from_data

    url = f"sqlite:///{tmp_path / 'runs.db'}"
    store = open_store(url)
    client = TestClient(create_app(Settings(db_url=url), store), base_url="http://127.0.0.1")
    r = client.post("/runs", json=SMALL_DELTA,
                    headers={"Origin": "http://127.0.0.1"})
    assert r.status_code == 201, r.text
    run_id = r.json()["id"]
    assert work_once(store, "test-worker", 30.0)
    info = client.get(f"/runs/{run_id}").json()
    assert info["status"] == "succeeded", info
    front = client.get(f"/runs/{run_id}/front").json()["front"]
    assert front and {"kappa_t_cycle_min", "frequency_pose", "moving_mass", "stress", "design"} <= set(front[0])
    assert design_from_data(front[0]["design"]).geometry.upper_arm == pytest.approx(front[0]["geometry.upper_arm"])
    csv_text = client.get(f"/runs/{run_id}/front?format=csv").text
    assert csv_text.splitlines()[0].startswith("geometry.upper_arm,") and "design" not in csv_text.splitlines()[0]


@pytest.mark.parametrize("over, words", [
    ({"design_space": {"variables": [{"path": "forearm.section.diameter", "bounds": [0.012, 0.03]},
                                     {"path": "forearm.section", "choices": [{"kind": "round", "diameter": 0.02,
                                                                              "material": "al6061"}]}]}},
     "lies inside 'forearm.section'"),
    ({"design_space": {"variables": [{"path": "forearm.section.layup", "choices": [[0, 0, 0, 0]] * 200},
                                     {"path": "upper_arm.section.wall", "choices": [0.002] * 200},
                                     {"path": "upper_arm.section.depth_p", "choices": [0.05] * 200}]}},
     "600 choices in all, over 512"),
    ({"design_space": {"variables": [{"path": "geometry.upper_arm", "integer": [-10**400, 10**400]}]}},
     "design_space.variables.0"),
    ({"design_space": {"variables": [{"path": "geometry.upper_arm", "bounds": [0.3, 0.4], "name": "kappa_t_pose"}]}},
     "is a column of the front's quantities"),
    ({"objectives": [{"name": "deflection"}, {"name": "deflection", "wrench": [0, 0, 0, 0, 0, 100]}]},
     "the same objective is listed twice"),
    ({"robot": {"robot": []}}, "robot"),
    ({"base_design": __import__("model").preset().to_interchange()}, "not both"),
])
def test_specs_by_variables_that_cannot_run_are_refused_naming_the_field(over, words):
    with pytest.raises((ValidationError, ValueError)) as e:
        resolve_spec(dict(SMALL_DELTA, **over))
    text = describe_validation_error(e.value) if isinstance(e.value, ValidationError) else str(e.value)
    assert words in text


def test_what_only_the_base_design_tells_is_refused_at_submission(tmp_path):
    """A stress without an allowable, and a base design whose reference pose is out of reach: 422 at
    POST /runs naming the field (before a worker would fail), and status 2 from `smg optimize`."""
    from fastapi.testclient import TestClient

    from app.api import create_app
    from app.cli import main
    from app.settings import Settings

    no_allowable = {"robot": "orthoglide-reference", "objectives": [{"name": "stress"}],
                    "design_space": {"variables": [{"path": "parameters.L", "bounds": [0.25, 0.4]}]},
                    "algorithm": {"population": 8, "generations": 2}}
    out_of_reach = dict(no_allowable, objectives=[{"name": "kappa_t"}],
                        design_space={"variables": [{"path": "parameters.L", "bounds": [0.25, 0.4]}],
                                      "fixed": {"reference_pose": [5.0, 0.0, 0.0]}})
    client = TestClient(create_app(Settings(db_url=f"sqlite:///{tmp_path / 'r.db'}")), base_url="http://127.0.0.1")
    for body, words in ((no_allowable, "materials.al6061"), (out_of_reach, "robot")):
        r = client.post("/runs", json=body, headers={"Origin": "http://127.0.0.1"})
        assert r.status_code == 422 and words in json.dumps(r.json()), r.text
        path = tmp_path / "spec.json"
        path.write_text(json.dumps(body))
        assert main(["optimize", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2


def test_a_design_missing_part_of_the_cycle_is_infeasible_even_without_the_cycle_constraint():
    """cycle_reachable false: a design that reaches only part of the cycle gets no cycle quantity
    (it would flatter it), so it is unusable, with the reason."""
    spec = resolve_spec({"robot": "orthoglide-reference", "constraints": {"cycle_reachable": False},
                         "objectives": [{"name": "kappa_t", "mode": "cycle_min"}, {"name": "moving_mass"}],
                         "design_space": {"variables": [{"path": "parameters.L", "bounds": [0.02, 0.4]}]},
                         "evaluation": {"samples": 8}, "algorithm": {"population": 8, "generations": 2}})
    ev = OptimizationRun(spec).problem.evaluate_population(np.array([[0.05], [0.31]]))
    assert ev.G[0, 0] > 0 and "kappa_t_cycle_min could not be evaluated" in ev.reason[0]
    assert ev.G[1, 0] == 0 and np.isfinite(ev.values["kappa_t_cycle_min"][1])
    assert ev.F[0, 0] == 0.0  # the worst value of a maximised objective, not a flattering one


def test_csv_cells_that_a_spreadsheet_would_run_are_quoted():
    from app.files import csv_cell

    assert [csv_cell(v) for v in ("=HYPERLINK(1)", "+1", "-x", "@a", "ok", 1.5, -2.0)] == \
        ["'=HYPERLINK(1)", "'+1", "'-x", "'@a", "ok", 1.5, -2.0]
