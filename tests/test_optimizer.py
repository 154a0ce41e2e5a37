"""The optimiser: spec, workspace volume, problem, reproducibility, resume, Dask, CLI."""

import csv
import json

import numpy as np
import pytest
from pydantic import ValidationError

from app.cli import main
from model import DesignBatch, describe_validation_error, design_from_thesis_vector, evaluate_stiffness, preset
from model.smg.workspace import WorkspaceLimits, lens_area, workspace_volume, workspace_volume_grid
from optimizer import OptimizationRun, SMGProblem, resolve_spec, run_spec_schema

SMALL = {"preset": "thesis", "algorithm": {"population": 12, "generations": 4, "seed": 3}, "checkpoint_every": 2}


# ---- the run spec ------------------------------------------------------------------


def test_short_spec_is_filled_by_the_preset():
    spec = resolve_spec({"preset": "thesis", "algorithm": {"population": 40, "generations": 30, "seed": 1}})
    assert spec.algorithm.population == 40 and spec.algorithm.crossover_prob == 0.8
    assert spec.algorithm.mutation_prob == 0.05 and [o.name for o in spec.objectives] == ["kappa_t", "kappa_r"]
    assert resolve_spec({"preset": "thesis"}).algorithm.generations == 1000
    schema = run_spec_schema()
    assert "algorithm" in schema["properties"] and "thesis" in schema["properties"]["preset"]["enum"]


@pytest.mark.parametrize(
    "data,where",
    [
        ({"preset": "thesis", "algorithm": {"population": 2}}, "algorithm.population"),
        ({"objectives": [{"name": "beauty"}]}, "objectives.0.name"),
        ({"design_space": {"l0": [0.7, 0.5]}}, "l0: lower bound"),
        ({"evaluation": {"samples": 1}}, "evaluation.samples"),
        ({"objectives": [{"name": "kappa_t"}, {"name": "kappa_t"}]}, "listed twice"),
    ],
)
def test_bad_specs_name_the_field(data, where):
    with pytest.raises(ValidationError) as e:
        resolve_spec(data)
    assert where in describe_validation_error(e.value)


def test_unknown_preset():
    with pytest.raises(KeyError, match="unknown run preset"):
        resolve_spec({"preset": "nope"})


# ---- the workspace ------------------------------------------------------------------


def test_lens_area_closed_forms():
    assert np.isclose(lens_area(1.0, 2.0, 0.5), np.pi)  # contained
    assert lens_area(1.0, 1.0, 2.5) == 0.0  # apart
    r = 1.3  # two equal circles through each other's centres: 2π r²/3 − (√3/2) r²
    assert np.isclose(lens_area(r, r, r), (2 * np.pi / 3 - np.sqrt(3) / 2) * r**2)


def _geometry(design):
    return DesignBatch.from_designs(design).geometry.map(lambda a: a[0])


def test_reference_workspace_is_the_thesis_volume():
    v = workspace_volume(_geometry(preset()))
    assert abs(v / 0.68 - 1) < 0.05


def test_workspace_against_a_grid_count():
    """The analytic ring-intersection integral against a brute-force grid: the grid
    converges (≤ 1 % change on refinement) and the two agree within 1 %."""
    designs = [preset(), design_from_thesis_vector([0.55, np.radians(105), np.radians(35), 0.03, 0.04]),
               design_from_thesis_vector([0.68, np.radians(95), np.radians(60), 0.08, 0.02])]
    for d in designs:
        g = _geometry(d)
        coarse, fine = workspace_volume_grid(g, 0.04), workspace_volume_grid(g, 0.02)
        assert abs(fine / coarse - 1) < 0.01
        assert abs(workspace_volume(g) / fine - 1) < 0.01
    lim = WorkspaceLimits(20, 120, 30, 85)
    g = _geometry(preset())
    assert abs(workspace_volume(g, lim) / workspace_volume_grid(g, 0.02, lim) - 1) < 0.01
    # batched over designs == one at a time
    b = DesignBatch.from_designs(designs)
    assert np.allclose(workspace_volume(b.geometry), [workspace_volume(_geometry(d)) for d in designs])


def test_reference_cycle_lies_within_the_limits():
    from model import cycle_poses
    from model.smg.kinematics import inverse_kinematics
    from model.smg.workspace import within_limits

    b = DesignBatch.from_designs(preset())
    g = _geometry(preset())
    theta, ok = inverse_kinematics(g, cycle_poses(b.reference_pose[0], 2.0, 101))
    assert ok.all() and within_limits(g, theta).all()


# ---- the problem and the run ---------------------------------------------------------


def test_problem_is_a_pymoo_problem_for_any_algorithm():
    from pymoo.algorithms.moo.sms import SMSEMOA
    from pymoo.optimize import minimize

    problem = SMGProblem(resolve_spec(SMALL))
    res = minimize(problem, SMSEMOA(pop_size=8), ("n_gen", 3), seed=1, verbose=False)
    assert res.F is not None and np.all(np.isfinite(res.F))


def test_infeasible_designs_are_violations_with_a_reason():
    problem = SMGProblem(resolve_spec(SMALL))
    x = np.array([[0.6, np.radians(95.4), np.radians(45.0), 0.0621, 0.0254],
                  [0.6, np.radians(90.0), np.radians(89.0), 0.01, 0.01]])  # the second gives l2 < 0
    ev = problem.evaluate_population(x)
    assert np.all(np.isfinite(ev.F)) and np.all(np.isfinite(ev.G))
    assert np.all(ev.G[0] <= 1e-9) and ev.G[1, 0] > 0
    assert ev.reason[0] == "" and ev.reason[1].startswith("geometry.l2")


def test_same_seed_same_front_and_natural_units():
    a = OptimizationRun(resolve_spec(SMALL)).run()
    b = OptimizationRun(resolve_spec(SMALL)).run()
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F)
    assert [h["hypervolume"] for h in a.history] == [h["hypervolume"] for h in b.history]
    row = a.rows()[0]
    d = design_from_thesis_vector([row["l0"], np.radians(row["theta2_deg"]), np.radians(row["theta3_deg"]),
                                   row["w_II"], row["a_II"]])
    r = evaluate_stiffness(d)
    assert row["kappa_t"] > 0 and np.isclose(row["kappa_t"], r.kappa_t[0, 0], rtol=1e-9)

    def kappas(k):  # MODEL.md §5 from the 6×6 at P: κ_t, κ_r
        k11, k12, k22 = k[:3, :3], k[:3, 3:], k[3:, 3:]
        return (np.sqrt(np.linalg.eigvalsh(k12.T @ k12 + k22 @ k22)[0]),
                np.sqrt(np.linalg.eigvalsh(k11 @ k11 + k12 @ k12.T)[0]))

    kt, kr = kappas(r.K[0, 0])
    assert np.isclose(row["kappa_t"], kt, rtol=1e-9) and np.isclose(row["kappa_r"], kr, rtol=1e-9)
    # (5.11): SII against the run's base design, here the reference design at its reference pose
    kt0, kr0 = kappas(evaluate_stiffness(preset()).K[0, 0])
    assert np.isclose(row["sii"], 0.5 * (kt / kt0 + kr / kr0), rtol=1e-9)
    assert set(a.history[0]) >= {"generation", "evaluations", "hypervolume", "non_dominated", "best"}


def test_resume_from_a_checkpoint_gives_the_uninterrupted_front():
    spec = resolve_spec(dict(SMALL, algorithm={"population": 12, "generations": 6, "seed": 5}))
    straight = OptimizationRun(spec).run()
    states = []
    first = OptimizationRun(spec)
    for _ in range(3):
        first.step()
    states.append(first.state())
    resumed = OptimizationRun.from_state(states[0]).run()
    assert np.array_equal(straight.X, resumed.X) and np.array_equal(straight.F, resumed.F)
    assert [h["hypervolume"] for h in straight.history] == [h["hypervolume"] for h in resumed.history]


def test_dask_local_cluster_gives_the_local_results():
    from distributed import Client, LocalCluster

    spec = resolve_spec(dict(SMALL, evaluation={"chunk": 5}))
    local = OptimizationRun(spec).run()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        remote = OptimizationRun(spec, client=client).run()
    assert np.array_equal(local.X, remote.X) and np.array_equal(local.F, remote.F)


def test_mixed_design_space_with_constructions():
    spec = resolve_spec({"preset": "constructions", "algorithm": {"population": 10, "generations": 2, "seed": 2}})
    res = OptimizationRun(spec).run()
    rows = res.rows()
    assert rows and {"proximal_kind", "distal_layup", "mass"} <= set(rows[0])
    assert all(0 < r["mass"] <= 20.0 for r in rows)  # the preset's moving-mass budget
    assert all((r["proximal_size"] or 0) <= 0.04 and (r["distal_size"] or 0) <= 0.04 for r in rows)


def test_a_limit_on_the_thesis_space_is_a_constraint():
    """A mass budget on the thesis space: designs over it are infeasible, by their own masses."""
    spec = resolve_spec({"preset": "constructions", "algorithm": {"population": 16, "generations": 2, "seed": 4},
                         "constraints": {"limits": [{"name": "mass", "max": 12.0}]}})
    run = OptimizationRun(spec)
    ev = run.problem.evaluate_population(run.algorithm.pop.get("X") if run.algorithm.pop is not None
                                         else np.random.default_rng(0).uniform(run.problem.xl, run.problem.xu,
                                                                               (16, run.problem.n_var)))
    mass = ev.extra["mass_kg"]
    usable = ev.G[:, 0] <= 0
    assert usable.any()
    np.testing.assert_allclose(ev.G[usable, -1], (mass[usable] - 12.0) / 12.0, rtol=1e-12)


def test_cli_optimize_and_resume(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(SMALL))
    out = tmp_path / "out"
    assert main(["optimize", str(spec), "--out", str(out), "--quiet"]) == 0
    files = {p.name for p in out.iterdir()}
    assert {"front.csv", "front.json", "history.csv", "pareto.png", "checkpoint.json"} <= files
    assert not any(name.endswith(".tmp") for name in files)
    rows = list(csv.DictReader((out / "front.csv").open()))
    assert rows and {"l0", "l2", "l3", "w_II", "a_II", "kappa_t", "kappa_r", "sii"} <= set(rows[0])
    hist = list(csv.DictReader((out / "history.csv").open()))
    assert len(hist) == 4 and int(hist[-1]["evaluations"]) >= 12 * 3
    doc = json.loads((out / "front.json").read_text())
    assert doc["hypervolume_reference"] == [0.0, 0.0]
    capsys.readouterr()
    assert main(["optimize", "--resume", str(out / "checkpoint.json"), "--out", str(tmp_path / "again"),
                 "--quiet"]) == 0  # a finished run resumes to the same results
    assert (tmp_path / "again" / "front.csv").read_text() == (out / "front.csv").read_text()


@pytest.mark.parametrize("extra,msg", [
    ({"algorithm": {"population": 2}}, "algorithm.population"),
    ({"preset": "nope"}, "unknown run preset"),
])
def test_cli_optimize_bad_specs(tmp_path, capsys, extra, msg):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**SMALL, **extra}))
    assert main(["optimize", str(spec), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and msg in err[0]


def test_every_objective_and_the_frequency_constraint():
    spec = resolve_spec({
        "objectives": [{"name": "kappa_t", "mode": "cycle_mean"}, {"name": "frequency", "mode": "cycle_min"},
                       {"name": "workspace"}, {"name": "mass"}],
        "constraints": {"frequency_min_hz": 10.0},
        "algorithm": {"population": 8, "generations": 2, "seed": 4},
        "evaluation": {"samples": 17},
    })
    res = OptimizationRun(spec).run()
    rows = res.rows()
    assert rows and {"kappa_t_cycle_mean", "frequency_cycle_min", "workspace", "mass"} <= set(rows[0])
    from model.smg.dynamics import natural_frequencies

    r = rows[0]
    d = design_from_thesis_vector([r["l0"], np.radians(r["theta2_deg"]), np.radians(r["theta3_deg"]),
                                   r["w_II"], r["a_II"]])
    f = natural_frequencies(d, cycle=17).frequencies_hz[0, :, 0]
    assert np.isclose(r["frequency_cycle_min"], f.min(), rtol=1e-9)
    assert len(res.hypervolume_reference) == 4 and res.hypervolume_reference[3] == 2.0


def _discrete_delta(values: int, population: int, generations: int) -> dict:
    return {"preset": "delta", "algorithm": {"population": population, "generations": generations, "seed": 1},
            "design_space": {"variables": [
                {"path": "geometry.upper_arm", "choices": [0.3 + 0.01 * i for i in range(values)]}]}}


def test_a_discrete_space_smaller_than_the_population_is_refused():
    """Two designs cannot fill a population of four (NSGA-II keeps no two alike): refused when
    the spec is read, naming the variables; two variables make the product of their values."""
    with pytest.raises(ValidationError, match="design_space.variables: every variable is discrete and they make 2 "
                                              "designs, fewer than the population of 4"):
        resolve_spec(_discrete_delta(2, 4, 3))
    spec = _discrete_delta(2, 4, 3)
    spec["design_space"]["variables"].append({"path": "geometry.forearm", "choices": [0.8, 0.85]})
    with pytest.raises(ValidationError, match="they make 4 designs"):
        resolve_spec({**spec, "algorithm": {"population": 5, "generations": 3}})
    spec["design_space"]["variables"][1] = {"path": "geometry.forearm", "bounds": [0.8, 0.9]}
    assert resolve_spec(spec).algorithm.population == 4  # a continuous variable: designs without end


def test_a_run_ends_when_its_discrete_space_is_exhausted():
    """Five designs, a population of four, twelve generations asked: once pymoo's mating finds no
    design that is not already in the population it asks for none and the run ends there (as
    pymoo's own loop does; it had crashed on the empty request), no design evaluated twice and the
    front among the five."""
    run = OptimizationRun(resolve_spec(_discrete_delta(5, 4, 12)))
    res = run.run()
    assert run.done and run.generation < 12
    assert run.history[-1]["evaluations"] == run.history[-2]["evaluations"] <= 5  # the last asked for none
    arms = sorted(float(r["geometry.upper_arm"]) for r in res.rows())
    assert arms and all(any(abs(a - (0.3 + 0.01 * i)) < 1e-12 for i in range(5)) for a in arms)
    assert len(set(arms)) == len(arms)
