"""The generic structure layer: idle freedoms recognised and left out, real mechanisms
reported with the offending freedom named (closed forms, no project numbers)."""

import warnings

import numpy as np

from model.delta.analysis import as_delta_batch
from model.delta.design import delta_preset
from model.delta.kinematics import inverse_kinematics
from model.delta.structure import PLATFORM, delta_structure
from model.springs import beam_stiffness
from model.structure import FlexibleMember, MemberEnd, RigidBody, Structure, articulate


def _bar(a, b, ea=2.9e6, gj=40.0, ei=150.0):
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = (b - a) / np.linalg.norm(b - a)
    z = np.cross(axis, [0.3, -0.2, 0.9])
    z /= np.linalg.norm(z)
    return beam_stiffness(np.linalg.norm(b - a), ea, gj, ei, ei, axis, z), axis


def test_a_ball_jointed_bar_is_exactly_its_axial_spring():
    """Between two bodies, a bar with balls at both ends stores energy only through its
    elongation b·(δ_j − δ_i): the rank-one EA/L spring; its spin is the one idle freedom."""
    a, b = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.4, 1.1])
    ea = 2.9e6
    k, axis = _bar(a, b, ea)
    member = FlexibleMember("bar", k, MemberEnd("one", a, "S"), MemberEnd("two", b, "S"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        k_art, idle = articulate(member)
        st = Structure([RigidBody("one", a), RigidBody("two", b)], [member])
        asm, idles = st.assembly()
        h = asm.hessian()
    g = np.concatenate([np.zeros(3), -axis, np.zeros(3), axis])
    exact = ea / np.linalg.norm(b - a) * np.outer(g, g)
    assert int(idle) == 1 and idles.tolist() == [1]
    assert np.all(np.isfinite(k_art)) and np.max(np.abs(k_art - exact)) < 1e-12 * np.max(np.abs(exact))
    assert np.max(np.abs(h - exact)) < 1e-12 * np.max(np.abs(exact))  # bodies referred to the ball centres


def test_a_bar_with_a_ball_and_a_clamp_keeps_its_bending():
    """No idle freedom when one end is clamped: the member is then a cantilever pinned at the
    other end, transverse stiffness 3EI/L³ at the ball (a closed form)."""
    a, b = np.zeros(3), np.array([0.8, 0.0, 0.0])
    ei = 150.0
    k, _ = _bar(a, b, ei=ei)
    k_art, idle = articulate(FlexibleMember("bar", k, MemberEnd("ground", a), MemberEnd("two", b, "S")))
    assert int(idle) == 0
    kjj = k_art[6:, 6:]
    assert np.isclose(kjj[4, 4], 3 * ei / 0.8**3, rtol=1e-12, atol=0)
    assert np.isclose(kjj[5, 5], 3 * ei / 0.8**3, rtol=1e-12, atol=0)
    assert np.allclose(kjj[:3, :], 0, atol=1e-9)  # the ball transmits no moment


def test_a_real_mechanism_is_reported_with_the_freedom_that_moves():
    """The Delta without its first upper arm: elbow 1 hangs on its two bars only (four of its
    six freedoms unrestrained): the condensation is singular and the elbow is named."""
    b = as_delta_batch(delta_preset()).with_pose_axes(1)
    p = np.array([[[0.0, 0.0, 0.75]]])
    theta, _ = inverse_kinematics(b.geometry, p)
    st = delta_structure(b, p, theta)
    whole, _ = st.cartesian_stiffness(PLATFORM)
    assert np.all(np.isfinite(whole))
    st.members = [m for m in st.members if m.name != "arm1"]
    k, _ = st.cartesian_stiffness(PLATFORM)
    assert np.all(np.isnan(k))
    from model.structure import describe_mechanism

    asm, _ = st.assembly()
    text = describe_mechanism(asm.hessian()[0, 0], asm.indices(PLATFORM), asm.names, asm.sizes)
    assert text.startswith("elbow1 ") and "mechanism" in text


def test_a_platform_left_free_in_its_own_coordinates_is_reported():
    """A Delta whose bar pairs have no spacing (one line of bars: the platform may tilt), and the
    Orthoglide with one prismatic actuator passive (it may slide along x): no κ, a reason."""
    import json

    from model.delta import DeltaDesign, delta_stiffness
    from model.robot import RobotDescription, robot_stiffness

    d = delta_preset().to_interchange()
    d["geometry"]["bar_spacing"] = 0.0
    res = delta_stiffness(DeltaDesign.model_validate(d))
    assert not res.ok[0, 0] and "not held" in res.reason[0, 0] and np.isnan(res.kappa_r[0, 0])
    path = __import__("pathlib").Path(__file__).resolve().parents[1] / "model" / "data" / "orthoglide-reference.json"
    o = json.loads(path.read_text())
    o["joints"][0].pop("actuation")
    res = robot_stiffness(RobotDescription.model_validate(o))
    assert not res.ok[0, 0] and "not held" in res.reason[0, 0]


def test_a_point_mass_body_has_infinite_rotational_frequencies_not_a_crash():
    """The platform as a point mass: its rotations carry no inertia, so its rotation modes go to
    infinity and the others stay finite (no Cholesky of a singular M)."""
    from model.delta import DeltaDesign, delta_frequencies

    d = delta_preset().to_interchange()
    d["bodies"]["platform"]["inertia_diag"] = [0.0, 0.0, 0.0]
    f = delta_frequencies(DeltaDesign.model_validate(d), [[0, 0, 0.75]])
    assert f.ok.all() and np.all(np.isfinite(f.frequencies_hz[0, 0, :6])) and f.frequencies_hz[0, 0, 0] > 10


def test_the_deltas_fast_path_is_its_generic_structure():
    """The family's closed-form limb condensation (bars as their axial springs) against the
    structure layer's articulation of every bar, along the cycle and with a compliant actuator."""
    from model.delta import DeltaDesign
    from model.delta.analysis import delta_cycle_poses
    from model.delta.fast import delta_cartesian_stiffness

    for change in ({}, {"actuator": {"stiffness": 2.0e4}}):
        d = delta_preset().to_interchange()
        d.update(change)
        d["geometry"]["tool_offset"] = 0.03
        b = as_delta_batch(DeltaDesign.model_validate(d)).with_pose_axes(1)
        p = delta_cycle_poses(np.array([0.02, -0.01, 0.78]), 25)[None]
        theta, ok = inverse_kinematics(b.geometry, p)
        assert ok.all()
        k_fast, bad = delta_cartesian_stiffness(b, p, theta)
        k_structure, _ = delta_structure(b, p, theta).cartesian_stiffness(PLATFORM)
        assert not bad.any() and np.max(np.abs(k_fast - k_structure)) < 1e-12 * np.max(np.abs(k_structure))


def test_the_compiled_articulation_is_the_reference(monkeypatch):
    """`articulated` (the compiled elimination, what the stresses use) against `articulate` (the
    reference's eigen-decomposition) on random members given by their 12×12 and by their geometry,
    between every pair of end kinds (idle spins and hinges included), batched: the same 12×12s
    (1e-12 of their largest entry) and the same idle counts; NaN spreads; on the NumPy path the
    reference itself."""
    from model.structure import articulated

    rng = np.random.default_rng(4)
    shape = (3, 5)
    a = rng.uniform(-0.5, 0.5, shape + (3,))
    b = a + rng.uniform(0.2, 0.8, shape + (3,)) * rng.choice([-1.0, 1.0], shape + (3,))
    hint = rng.normal(size=shape + (3,))
    ea, gj = rng.uniform(1e5, 1e7, shape), rng.uniform(10.0, 500.0, shape)
    ei_p, ei_n = rng.uniform(50.0, 500.0, shape), rng.uniform(50.0, 500.0, shape)
    axis = rng.normal(size=shape + (3,))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    other = np.cross(axis, rng.normal(size=shape + (3,)))
    other /= np.linalg.norm(other, axis=-1, keepdims=True)
    kinds = [("rigid", None, None), ("S", None, None), ("R", axis, None), ("U", axis, other),
             ("S", axis, other), ("P", axis, None)]
    seen_idle = set()
    for ki, (kind_i, ax_i, ax2_i) in enumerate(kinds):
        for kind_j, ax_j, ax2_j in kinds[ki:]:
            for given_k in (False, True):
                def member(kind_i=kind_i, ax_i=ax_i, ax2_i=ax2_i, kind_j=kind_j, ax_j=ax_j, ax2_j=ax2_j,
                           given_k=given_k):
                    m = FlexibleMember("m", None, MemberEnd("one", a, kind_i, ax_i, ax2_i),
                                       MemberEnd("two", b, kind_j, ax_j, ax2_j), beam=(a, b, hint, ea, gj, ei_p, ei_n))
                    if given_k:
                        m.stiffness()  # the 12×12 built and kept: the kernel for a given k
                    return m
                monkeypatch.setenv("SMG_KERNELS", "numba")
                fresh = member()
                k_fast, idle_fast = articulated(fresh, shape)
                assert (fresh.k is None) != given_k  # a beam's 12×12 built in the kernel, not kept
                monkeypatch.setenv("SMG_KERNELS", "numpy")
                k_ref, idle_ref = articulate(member())
                k_np, idle_np = articulated(member(), shape)
                monkeypatch.setenv("SMG_KERNELS", "numba")
                label = (kind_i, kind_j, given_k)
                assert k_fast.shape == (15, 12, 12) and idle_fast.shape == (15,), label
                assert np.array_equal(k_np, k_ref.reshape(15, 12, 12)), label
                assert np.array_equal(idle_np, idle_ref.reshape(15)), label
                top = np.max(np.abs(k_ref))
                assert np.max(np.abs(k_fast - k_ref.reshape(15, 12, 12))) < 1e-12 * top, label
                assert np.array_equal(idle_fast, idle_ref.reshape(15)), label
                seen_idle |= set(idle_ref.ravel().tolist())
    assert {0, 1} <= seen_idle  # balls at both ends: the spin idle; a clamp: none
    nan7 = np.arange(15).reshape(shape) == 7
    for bad in ((a, b, hint, np.where(nan7, np.nan, ea), gj, ei_p, ei_n),  # NaN spreads, closed form or not
                (a, b, hint, ea, np.where(nan7, np.nan, gj), ei_p, ei_n),
                (a, b, hint, ea, gj, ei_p, np.where(nan7, np.inf, ei_n))):
        member = FlexibleMember("m", None, MemberEnd("one", a, "S"), MemberEnd("two", b, "S"), beam=bad)
        k_fast, _ = articulated(member, shape)
        assert not np.isfinite(k_fast[7]).all() and np.isfinite(np.delete(k_fast, 7, axis=0)).all()
