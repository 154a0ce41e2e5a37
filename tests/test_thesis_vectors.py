"""The thesis's design vectors as a batch (`DesignBatch.from_thesis_vectors`, (5.6)–(5.10)) against
the same designs built one at a time through the validated interchange model
(`design_from_thesis_vector`, then `DesignBatch.from_designs`), and the optimiser's per-generation
record against the population it describes, recomputed here by brute force."""

from __future__ import annotations

import numpy as np
import pytest

from model import DesignBatch, design_from_thesis_vector, preset
from model.cycle import cycle_poses, cycle_profile, cycle_times, sampled_profile
from model.smg.kinematics import GeometryArrays
from optimizer import OptimizationRun, resolve_spec


def _vectors():
    rng = np.random.default_rng(5)
    n = 40
    x = np.column_stack([rng.uniform(0.3, 1.0, n), np.radians(rng.uniform(80, 130, n)),
                         np.radians(rng.uniform(10, 80, n)), rng.uniform(0.0, 0.15, n), rng.uniform(0.0, 0.08, n)])
    x[1, 0] = 2.5  # the base axes far apart: l2 < 0
    x[2, 1:3] = np.radians([60.0, 80.0])  # θ2 < θ3: l2 < 0
    x[3] = [0.6, np.radians(100.0), np.radians(140.0), 0.05, 0.03]  # l2 > 0, l3 < 0
    x[4, 3] = -0.01  # w_II < 0
    x[5, 0] = np.nan  # l2 NaN as well: l2's message first
    x[6, 4] = -0.02  # a_II < 0
    return x


def test_batch_from_vectors_is_the_designs_built_one_by_one():
    base = preset()
    x = _vectors()
    batch = DesignBatch.from_thesis_vectors(x, base)
    for i, row in enumerate(x):
        try:
            one = DesignBatch.from_designs(design_from_thesis_vector(row, base))
        except ValueError as e:  # the interchange model refuses it: the batch keeps it, invalid, saying why
            assert not batch.valid[i]
            assert batch.reason[i] == str(e) or (
                "must be > 0" not in str(e) and batch.reason[i] == "design vector: l0 must be > 0, w_II and a_II >= 0")
            continue
        assert batch.valid[i] == one.valid[0] and batch.reason[i] == one.reason[0], i
        if not one.valid[0]:
            continue
        for f in GeometryArrays.__dataclass_fields__:
            assert np.isclose(getattr(batch.geometry, f)[i], getattr(one.geometry, f)[0], rtol=1e-14, atol=0), (i, f)
        np.testing.assert_allclose(batch.reference_pose[i], one.reference_pose[0], rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(batch.theta_ref[i], one.theta_ref[0], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(batch.alpha[i], one.alpha[0], rtol=1e-13, atol=1e-13)
        for cb, co in zip(batch.constructions, one.constructions):
            for f in cb.__dataclass_fields__:
                np.testing.assert_array_equal(np.asarray(getattr(cb, f))[i], np.asarray(getattr(co, f))[0], err_msg=f)
        for f in ("mass", "com", "inertia"):
            np.testing.assert_array_equal(getattr(batch.bodies, f)[i], getattr(one.bodies, f)[0])
        # the kernels' packing: the same rows (the batch shares one unit-length construction)
        for a, b in zip(batch.kernel_arrays[:1] + batch.kernel_arrays[2:3] + batch.kernel_arrays[4:5],
                        one.kernel_arrays[:1] + one.kernel_arrays[2:3] + one.kernel_arrays[4:5]):
            np.testing.assert_allclose(a[i], b[0], rtol=1e-13, atol=1e-15)
    assert batch.valid.sum() >= 20 and not batch.valid[1:7].any()


def test_reasons_of_unusable_vectors_name_the_first_failing_check():
    batch = DesignBatch.from_thesis_vectors(_vectors(), preset())
    r = batch.reason
    assert r[1].startswith("geometry.l2: the design vector gives l2 = -")
    assert r[2].startswith("geometry.l2: the design vector gives l2 = -") and r[2].endswith(" m, must be > 0")
    assert r[3].startswith("geometry.l3: the design vector gives l3 = -")
    assert r[4] == r[6] == "design vector: l0 must be > 0, w_II and a_II >= 0"
    assert r[5] == "geometry.l2: the design vector gives l2 = nan m, must be > 0"
    assert all(m == "" or m.startswith(("geometry.l2: ", "geometry.l3: ")) for m in r[7:])


def test_shared_parts_are_read_only_views():
    batch = DesignBatch.from_thesis_vectors(_vectors()[7:], preset())
    with pytest.raises(ValueError, match="read-only"):
        batch.constructions[0].props[0, 0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        batch.bodies.mass[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        sampled_profile(32).y[0] = 1.0


def test_cycle_poses_from_the_cached_profile():
    ref = np.array([[0.4, 0.01, 0.7, 0.1], [0.5, 0.0, 0.65, 0.0]])
    rho = np.array([2.0, 3.0])
    prof = cycle_profile(cycle_times(17))
    p = cycle_poses(ref, rho, 17)
    assert p.shape == (2, 17, 4)
    for d in range(2):
        np.testing.assert_array_equal(p[d, :, 0], ref[d, 0])
        np.testing.assert_allclose(p[d, :, 1], ref[d, 1] + prof.y, rtol=0, atol=1e-16)
        np.testing.assert_allclose(p[d, :, 2], ref[d, 2] - 0.025 * prof.w, rtol=0, atol=1e-16)
        np.testing.assert_allclose(p[d, :, 3], ref[d, 3] + prof.psi / rho[d], rtol=0, atol=1e-15)
    # the ends of the cycle: y = ∓0.15 m on the ground (w = 0), ψ = −π/2 at the start
    np.testing.assert_allclose(p[0, 0], [0.4, 0.01 - 0.15, 0.7, 0.1 - np.pi / 4], atol=1e-15)
    np.testing.assert_allclose(p[0, -1], p[0, 0], atol=1e-15)  # back where it started


def _dominated(f, others):
    return bool(np.any(np.all(others <= f, axis=1) & np.any(others < f, axis=1)))


def test_generation_record_describes_the_population():
    run = OptimizationRun(resolve_spec({"preset": "thesis", "algorithm": {"population": 30, "generations": 12}}))
    for _ in range(12):
        rec = run.step()
        X, F, G = run.algorithm.pop.get("X", "F", "G")
        feas = np.all(G <= 0, axis=1)
        assert rec["feasible"] == int(feas.sum())
        Ff = F[feas]
        front = np.array([f for f in Ff if not _dominated(f, Ff)])
        assert rec["non_dominated"] == len(front)
        # hypervolume of the 2-D front against the reference (0, 0) of the two maximised indices
        ref = np.zeros(2)
        pts = front[np.argsort(front[:, 0])]
        hv, top = 0.0, ref[1]
        for f in pts:
            if f[1] < top:
                hv += (ref[0] - f[0]) * (top - f[1])
                top = f[1]
        assert rec["hypervolume"] == pytest.approx(hv, rel=1e-12)
        for j, o in enumerate(run.spec.objectives):
            key = [k for k in rec["best"] if k.startswith(o.name)][0]
            assert rec["best"][key] == pytest.approx(-front[:, j].min() * run.problem.reference_value(o), rel=1e-14)
    assert rec["feasible"] > 0 and rec["non_dominated"] > 1
    # the run's front: those same designs, ordered by the first objective (then the second)
    res = run.result()
    assert sorted(map(tuple, res.F)) == sorted(map(tuple, front))
    assert [tuple(f) for f in res.F] == sorted(map(tuple, res.F))


def test_shared_parts_are_not_pickled_at_full_size():
    import pickle

    run = OptimizationRun(resolve_spec({"preset": "thesis", "algorithm": {"population": 20, "generations": 1}}))
    size = len(pickle.dumps(run.problem.ctx))
    for n in (100, 37, 64):
        run.problem.evaluate_population(np.tile((run.problem.xl + run.problem.xu) / 2, (n, 1)))
    assert len(pickle.dumps(run.problem.ctx)) < 1.1 * size
    again = pickle.loads(pickle.dumps(run.problem.ctx))
    x = np.tile((run.problem.xl + run.problem.xu) / 2, (5, 1))
    np.testing.assert_array_equal(again.space.decode(x)[0].kernel_arrays[0],
                                  run.problem.space.decode(x)[0].kernel_arrays[0])


def test_the_cycle_samples_by_any_integer():
    np.testing.assert_array_equal(cycle_poses(np.zeros(4), 2.0, np.array(8)), cycle_poses(np.zeros(4), 2.0, 8))
    for bad in (1, 2.5, True, "4", None):
        with pytest.raises((ValueError, TypeError)):
            cycle_poses(np.zeros(4), 2.0, bad)


def _stacked_as_alone(space, x):
    """A space by values' decode of x through the stacked checks, asserted to give the designs,
    indices and reasons of each design validated alone (`by_values` off); its result."""
    fast = space.decode(x)
    space.by_values = False
    slow = space.decode(x)
    space.by_values = True
    np.testing.assert_array_equal(fast[1], slow[1])
    assert list(fast[2]) == list(slow[2])
    assert [d.model_dump() for d in fast[0]] == [d.model_dump() for d in slow[0]]
    return fast


def test_a_population_validated_at_once_is_each_design_validated_alone():
    """The generic path's decode: the value checks over the stacked parameters, then each design's
    sections; against every design validated on its own (`by_values` off), on a space whose
    vectors break designs in the ways a number can: a zero-length member (L = 0), a negative mass,
    a negative section width, a wall too thick for its section; the rest valid."""
    spec = resolve_spec({"preset": "orthoglide", "design_space": {"variables": [
        {"path": "parameters.L", "bounds": [0.0, 0.4]},
        {"path": "parameters.m_slider", "bounds": [-1.0, 2.0]},
        {"path": "parameters.s", "bounds": [0.05, 0.12]},
        {"path": "sections.leg.width_n", "bounds": [-0.01, 0.04]},
        {"path": "sections.leg.wall", "bounds": [0.001, 0.004]}]}})
    space = OptimizationRun(spec).problem.space
    assert space.by_values
    rng = np.random.default_rng(3)
    x = rng.uniform(space.xl, space.xu, (300, space.n_var))
    x[:4] = [[0.31, 1.5, 0.08, 0.02, 0.002], [0.0, 1.5, 0.08, 0.02, 0.002], [0.31, -0.5, 0.08, 0.02, 0.002],
             [0.25, 1.0, 0.1, -0.005, 0.002]]
    fast = _stacked_as_alone(space, x)
    r = fast[2]
    assert r[0] == "" and "joints.2.c2: a member of zero length" in r[1] and "must not be negative" in r[2]
    assert "width_n" in r[3]
    kinds = ("must not be negative", "zero length", "width_n: Input should be greater than 0",
             "wall", "")  # the value checks over the stack; pydantic's and the sections' own per design
    assert all(any(k in m for k in kinds) for m in r)
    assert all(sum(k in m for m in r) >= (1 if k == "zero length" else 10) for k in kinds)


def test_every_value_check_over_the_stack_names_the_same_first_error(monkeypatch):
    """A description whose parameters reach a body's axes, a joint's range and axis, a Π-joint's
    short side and the cycle ratio: one row breaking each check, each with the error a designer
    would read, the same through the stacked checks as alone; and the rows that pass are made
    without re-running the checks (nor a whole validation), equal to the designs validated alone."""
    import json
    from pathlib import Path

    from model.robot import description as desc

    d = json.loads((Path(__file__).resolve().parents[1] / "model" / "data" / "orthoglide-reference.json").read_text())
    d["parameters"].update(k=1.0, lo=-1.0, rho=1.0, qx=0.0, qz=1.0, ax=1.0)
    d["bodies"][-1]["axes"] = [[1, 0, 0], [0, "k", 0], [0, 0, 1]]
    d["joints"][1].update(range=[["lo", 1.0]], axis=[0, 0, "ax"])
    d["joints"][2]["q"] = ["qx", 0, "qz"]
    d["platform"]["cycle_rotation_ratio"] = "rho"
    names = ["k", "lo", "rho", "qx", "qz", "ax"]
    spec = resolve_spec({"preset": "orthoglide", "robot": d, "design_space": {"variables": [
        {"path": f"parameters.{n}", "bounds": b} for n, b in
        zip(names, ([0.5, 1.5], [-2.0, 2.0], [-1.0, 2.0], [0.0, 1.0], [0.0, 1.0], [0.0, 1.0]))]}})
    space = OptimizationRun(spec).problem.space
    assert space.by_values
    ok = [1.0, -1.0, 1.0, 0.0, 1.0, 1.0]
    expected = {"": ok,
                "invalid design: bodies.9.axes: the principal axes must be three orthonormal vectors": [1.1] + ok[1:],
                "invalid design: joints.1.range.0: the lower limit must be below the upper": [1.0, 1.5] + ok[2:],
                "invalid design: platform.cycle_rotation_ratio: must be positive": ok[:2] + [-0.5] + ok[3:],
                "invalid design: joints.2.q: a zero vector (an axis needs a direction)": ok[:4] + [0.0, 1.0],
                "invalid design: joints.1.axis: a zero vector (an axis needs a direction)": ok[:5] + [0.0],
                "invalid design: joints.2: the members are parallel to the ball-pair/short side "
                "(a flattened parallelogram)": ok[:3] + [1.0, 0.0, 1.0]}
    x = np.array(list(expected.values()) * 3)
    calls = []
    real = desc.RobotDescription.model_validate.__func__

    def spy(cls, data, *args, context=None, **kwargs):
        calls.append(bool(context and context.get(desc.VALUES_CHECKED)))
        return real(cls, data, *args, context=context, **kwargs)

    monkeypatch.setattr(desc.RobotDescription, "model_validate", classmethod(spy))
    fast = space.decode(x)
    assert list(fast[2]) == list(expected) * 3
    # the valid rows made from the validated base without a whole validation (their parameters and
    # sections validated as those fields): only the 18 failing rows validated, each alone
    assert calls == [False] * 18
    space.by_values = False
    slow = space.decode(x)
    assert list(slow[2]) == list(fast[2]) and [a.model_dump() for a in fast[0]] == [a.model_dump() for a in slow[0]]


def test_a_laminate_too_thin_for_its_layup_is_refused_through_the_stack_as_alone():
    """A space by values over the described Delta's forearm diameter (its four plies: a wall of
    0.68 mm) and its upper arm's wall: the diameters below twice the wall refused with the section check's
    error, the same designs and reasons as each design validated alone."""
    from model.robots import any_preset, as_description
    from optimizer.named_space import NamedDesignSpace
    from optimizer.spec import NamedDesignSpaceSpec

    base = as_description(any_preset("delta-reference"))
    space = NamedDesignSpace(NamedDesignSpaceSpec(variables=[
        {"path": "sections.forearm.diameter", "bounds": [0.0005, 0.004]},
        {"path": "sections.upper_arm.wall", "bounds": [0.002, 0.004]}]), base)
    assert space.by_values
    x = np.random.default_rng(5).uniform(space.xl, space.xu, (60, 2))
    fast = _stacked_as_alone(space, x)
    thin = x[:, 0] <= 2 * 4 * 0.00017
    assert 5 < thin.sum() < 55
    assert all(("section.layup: wall 0.00068 m (4 plies" in r) == t for r, t in zip(fast[2], thin))
