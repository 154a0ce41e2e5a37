"""The compiled kernels (model.kernels) against the NumPy reference they replace (``SMG_KERNELS=numpy``):
the same 6×6, mass matrices, frequencies, joint variables, masks, reasons and idle counts, on random
designs and poses of the three robots written as data, unreachable poses, idle spins, mechanisms,
a flattened Π-joint; and the package working where numba can write no cache."""

import copy
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from kernel_compare import both_paths, scaled_error

from model.delta import DeltaDesign, delta_preset
from model.robot import compile_robot, inverse_kinematics, robot_frequencies, robot_stiffness
from model.robot.posture import robot_structure
from model.robots import any_preset, as_description

ROOT = Path(__file__).resolve().parents[1]


def _delta_designs(n, seed, compliant=False):
    rng = np.random.default_rng(seed)
    base = delta_preset().to_interchange()
    out = []
    for _ in range(n):
        d = copy.deepcopy(base)
        d["geometry"]["upper_arm"] = float(rng.uniform(0.3, 0.4))
        d["geometry"]["forearm"] = float(rng.uniform(0.75, 0.9))
        d["geometry"]["tool_offset"] = float(rng.uniform(0.0, 0.06))
        d["forearm"]["section"]["diameter"] = float(rng.uniform(0.014, 0.026))
        if compliant:
            d["actuator"]["stiffness"] = float(rng.uniform(1e4, 1e5))  # a compliant drive: a grounded spring
        out.append(as_description(DeltaDesign.model_validate(d)))
    return out


def _poses(rng, n, centre, spread):
    return centre + rng.uniform(-1, 1, size=(n, len(centre))) * spread


CASES = {
    "delta": lambda rng: (_delta_designs(3, 1), np.vstack([
        _poses(rng, 12, np.array([0.0, 0.0, 0.78]), np.array([0.25, 0.25, 0.12])),
        [[1.5, 0.0, 0.8], [0.0, 0.0, 3.0]]])),  # two poses out of reach
    "delta-compliant-drive": lambda rng: (_delta_designs(2, 2, compliant=True), np.vstack([
        _poses(rng, 8, np.array([0.0, 0.0, 0.78]), np.array([0.25, 0.25, 0.12])), [[1.5, 0.0, 0.8]]])),
    "smg": lambda rng: ([as_description(any_preset("reference"))], np.vstack([
        np.array(any_preset("reference").reference_pose.as_tuple())
        + rng.uniform(-1, 1, size=(10, 4)) * np.array([0.1, 0.1, 0.05, 0.6]),
        [[0.0, 0.0, 5.0, 0.0]]])),
    "orthoglide": lambda rng: ([as_description(any_preset("orthoglide-reference"))], np.vstack([
        _poses(rng, 10, np.zeros(3), np.full(3, 0.08)), [[0.6, 0.0, 0.0]]])),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_inverse_kinematics_kernel_is_the_numpy_newton(monkeypatch, case):
    designs, poses = CASES[case](np.random.default_rng(7))
    robot = compile_robot(designs)
    p = np.broadcast_to(poses, (len(designs),) + poses.shape)
    fast, ref = both_paths(monkeypatch, lambda: inverse_kinematics(robot, p))
    assert np.array_equal(fast.ok, ref.ok) and (~ref.ok).any() and ref.ok.any()
    assert (fast.reason == ref.reason).all() or np.array_equal(fast.reason != "", ref.reason != "")
    for qa, qb in zip(fast.q, ref.q):
        assert np.max(np.abs(qa[ref.ok] - qb[ref.ok])) < 1e-12
    assert np.max(np.abs(fast.residual[ref.ok] - ref.residual[ref.ok])) < 1e-12


@pytest.mark.parametrize("case", sorted(CASES))
def test_stiffness_kernels_are_the_numpy_engine(monkeypatch, case):
    """The 6×6 at the TCP, its indices, masks, reasons and idle counts."""
    designs, poses = CASES[case](np.random.default_rng(3))
    robot = compile_robot(designs)
    fast, ref = both_paths(monkeypatch, lambda: robot_stiffness(robot, poses))
    assert np.array_equal(fast.ok, ref.ok) and (~ref.ok).any()
    assert (fast.reason == ref.reason).all()
    assert np.array_equal(fast.idle, ref.idle)
    assert scaled_error(fast.K, ref.K) < 1e-12
    for name in ("kappa_t", "kappa_r", "lambda_min_k22", "lambda_min_k11"):
        assert scaled_error(getattr(fast, name), getattr(ref, name)) < 1e-11, name
    if case.startswith("delta"):
        assert (ref.idle[ref.ok] == 6).all()  # six ball-jointed bars, each with its idle spin


@pytest.mark.parametrize("case", sorted(CASES))
def test_elastodynamic_kernels_are_the_numpy_engine(monkeypatch, case):
    """K condensed to the coordinates with inertia and M in them, massless and lumped members; the
    frequencies then agree to the eigensolver's conditioning."""
    designs, poses = CASES[case](np.random.default_rng(5))
    robot = compile_robot(designs)
    p = np.broadcast_to(poses, (len(designs),) + poses.shape)
    reach = inverse_kinematics(robot, p).ok.all(axis=0)
    p = p[:, reach]
    ik = inverse_kinematics(robot, p)
    assert ik.ok.all() and p.shape[1] >= 8
    for lumped in (False, True):
        def forms(lumped=lumped):
            return robot_structure(robot, ik.q, p).stiffness_and_mass(lumped)
        (kf, mf, nf), (kr, mr, nr) = both_paths(monkeypatch, forms)
        assert nf == nr and scaled_error(kf, kr) < 1e-12 and scaled_error(mf, mr) < 1e-12
    fast, ref = both_paths(monkeypatch, lambda: robot_frequencies(robot, p))
    assert np.array_equal(fast.ok, ref.ok)
    fin = np.isfinite(ref.frequencies_hz)
    assert np.array_equal(fin, np.isfinite(fast.frequencies_hz))
    assert np.max(np.abs(fast.frequencies_hz[fin] / ref.frequencies_hz[fin] - 1)) < 1e-9


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_lowest_frequencies_are_the_first_of_the_full_spectrum(monkeypatch, case):
    """robot_frequencies(n=…) by the compiled pencil solver = the first n of the NumPy reference's
    full spectrum (1e-9), the same masks and reasons at unreachable poses; on the NumPy path the
    first n exactly; n out of range refused."""
    designs, poses = CASES[case](np.random.default_rng(9))
    robot = compile_robot(designs)
    p = np.broadcast_to(poses, (len(designs),) + poses.shape)
    monkeypatch.setenv("SMG_KERNELS", "numpy")
    full = robot_frequencies(robot, p)
    assert (~full.ok).any() and full.ok.any()
    size = full.frequencies_hz.shape[-1]
    for n in (1, 6, size):
        fast, ref = both_paths(monkeypatch, lambda n=n: robot_frequencies(robot, p, n=n))
        assert np.array_equal(ref.frequencies_hz, full.frequencies_hz[..., :n], equal_nan=True)
        assert fast.frequencies_hz.shape == full.frequencies_hz.shape[:-1] + (n,)
        assert np.array_equal(fast.ok, full.ok) and (fast.reason == full.reason).all()
        assert fast.coordinates == full.coordinates
        want = full.frequencies_hz[..., :n]
        assert np.array_equal(np.isnan(fast.frequencies_hz), np.isnan(want))
        assert np.array_equal(np.isinf(fast.frequencies_hz), np.isinf(want))
        fin = np.isfinite(want)
        assert np.max(np.abs(fast.frequencies_hz[fin] / want[fin] - 1)) < 1e-9
    for bad in (0, size + 1, 1.5, True):
        with pytest.raises(ValueError, match="n: "):
            robot_frequencies(robot, p, n=bad)


def test_a_mechanism_is_the_same_mechanism_in_both():
    """The Delta with its first upper arm removed: NaN in both, the same items."""
    robot = compile_robot(as_description(delta_preset()))
    p = robot.reference_pose[:, None, :3]
    ik = inverse_kinematics(robot, p)

    def without_arm():
        st = robot_structure(robot, ik.q, p)
        st.members = [m for m in st.members if not m.name.startswith("arm1")]
        return st.cartesian_stiffness("platform")

    old = os.environ.get("SMG_KERNELS")
    try:
        os.environ["SMG_KERNELS"] = "numba"
        kf, _ = without_arm()
        os.environ["SMG_KERNELS"] = "numpy"
        kr, _ = without_arm()
    finally:
        os.environ.pop("SMG_KERNELS") if old is None else os.environ.__setitem__("SMG_KERNELS", old)
    assert np.isnan(kf).all() and np.isnan(kr).all()


def test_a_ball_jointed_bar_compiled_is_its_axial_spring():
    """The rank-one EA/L spring between two bodies, by the kernel alone (a closed form)."""
    from model.springs import beam_stiffness
    from model.structure import FlexibleMember, MemberEnd, RigidBody, Structure

    a, b = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.4, 1.1])
    ea, length = 2.9e6, np.linalg.norm(b - a)
    axis = (b - a) / length
    z = np.cross(axis, [0.3, -0.2, 0.9])
    k = beam_stiffness(length, ea, 40.0, 150.0, 150.0, axis, z / np.linalg.norm(z))
    st = Structure([RigidBody("one", a), RigidBody("two", b)],
                   [FlexibleMember("bar", k, MemberEnd("one", a, "S"), MemberEnd("two", b, "S"))])
    _, h, _, idle = st.compiled_forms()
    g = np.concatenate([np.zeros(3), -axis, np.zeros(3), axis])
    exact = ea / length * np.outer(g, g)
    assert idle.tolist() == [1] and np.max(np.abs(h - exact)) < 1e-12 * np.max(np.abs(exact))


@pytest.mark.parametrize("hint", ["oblique", "along the member"])
def test_a_member_built_in_the_kernel_is_the_reference_beam(hint):
    """A member given by its geometry (its 12×12 built inside the compiled assembly) against the
    same member's NumPy 12×12 (:func:`model.springs.beam_stiffness`): the Hessian over two free
    bodies, clamped ends and hinged ones, over a batch; the section's n hint oblique or along the
    member (the fixed fallback direction)."""
    from model.structure import FlexibleMember, MemberEnd, RigidBody, Structure

    rng = np.random.default_rng(23)
    a = rng.normal(size=(5, 3)) * 0.3
    b = a + rng.normal(size=(5, 3)) * 0.5
    n = rng.normal(size=(5, 3)) if hint == "oblique" else 2.0 * (b - a)
    props = (rng.uniform(1e6, 3e6, 5), rng.uniform(20, 60, 5), rng.uniform(100, 200, 5), rng.uniform(50, 300, 5))
    ref_a, ref_b = a + 0.05, b - 0.02  # the bodies' reference points, off the member's ends
    axis = rng.normal(size=(5, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    for kinds in (("rigid", "rigid"), ("R", "S")):
        ends = [MemberEnd("one", a, kinds[0], axis if kinds[0] == "R" else None), MemberEnd("two", b, kinds[1])]
        geo = FlexibleMember("bar", None, *ends, beam=(a, b, n) + props)
        bodies = [RigidBody("one", ref_a), RigidBody("two", ref_b)]
        _, h, _, idle = Structure(bodies, [geo]).compiled_forms()
        k = FlexibleMember("bar", None, *ends, beam=(a, b, n) + props).stiffness()
        _, h_ref, _, idle_ref = Structure(bodies, [FlexibleMember("bar", k, *ends)]).compiled_forms()
        assert np.array_equal(idle, idle_ref)
        assert scaled_error(h, h_ref) < 1e-12


def test_a_flattened_pi_joint_is_refused_the_same_way(monkeypatch):
    """An SMG posture with a flattened Π-joint: the same reason with or without kernels."""
    robot = compile_robot(as_description(any_preset("reference")))
    far = np.array([[[0.0, 0.0, 1.6, 0.0], [0.0, 0.9, 0.95, 0.0]]])
    fast, ref = both_paths(monkeypatch, lambda: robot_stiffness(robot, far))
    assert not ref.ok.any() and np.array_equal(fast.ok, ref.ok) and (fast.reason == ref.reason).all()


def test_kernels_work_where_no_cache_can_be_written(tmp_path):
    """A copy of the package whose kernel folder cannot hold a __pycache__ and a NUMBA_CACHE_DIR that
    cannot be created (a path under a regular file: refused even to root): compiled in memory, the
    same numbers."""
    for pkg in ("model",):
        shutil.copytree(ROOT / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "model" / "kernels" / "__pycache__").write_text("not a folder")
    blocker = tmp_path / "blocker"
    blocker.write_text("")
    code = ("import numpy as np\n"
            "from model.robot import robot_stiffness\n"
            "from model.robots import any_preset, as_description\n"
            "r = robot_stiffness(as_description(any_preset('delta-reference')))\n"
            "print(repr(float(r.kappa_t[0, 0])))\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(blocker / "cache"), XDG_CACHE_HOME=str(blocker / "xdg"),
               SMG_KERNELS="numba", PYTHONPATH=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert str(tmp_path) in subprocess.run(
        [sys.executable, "-c", "import model; print(model.__file__)"], cwd=tmp_path, env=env,
        capture_output=True, text=True).stdout
    env_ref = dict(env, SMG_KERNELS="numpy")
    ref = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env_ref, capture_output=True, text=True,
                         timeout=300)
    assert abs(float(out.stdout) / float(ref.stdout) - 1) < 1e-12
    assert not any((tmp_path / "model" / "kernels").rglob("*.nbi"))


def test_the_cache_is_keyed_on_every_kernel_file(tmp_path):
    """The kernels' cache folder is named after all kernel sources: editing any kernel file (here one
    whose functions others call) moves the cache to a new folder, so no compiled caller keeps a stale
    copy of a callee from another file; the kernels' compiled code is written there."""
    shutil.copytree(ROOT / "model", tmp_path / "model", ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), SMG_KERNELS="numba", PYTHONPATH=str(tmp_path))
    code = ("import numba\n"
            "before = (numba.config.CACHE_DIR, numba.config.CACHE_LOCATOR_CLASSES)\n"
            "from model.kernels._jit import cache_folder\n"
            "import numpy as np\n"
            "from model.kernels.indices import indices_batch\n"
            "indices_batch(np.eye(6)[None].copy(), np.empty((1, 4)))\n"
            "assert (numba.config.CACHE_DIR, numba.config.CACHE_LOCATOR_CLASSES) == before  # numba's own untouched\n"
            "print(cache_folder())\n")

    def folder():
        out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                             timeout=300)
        assert out.returncode == 0, out.stderr[-2000:]
        return Path(out.stdout.strip())

    first = folder()
    assert first.parent == tmp_path / "cache" and first.name.startswith("smg-kernels-")
    assert any(first.rglob("indices.indices_batch-*.nbi"))
    assert folder() == first
    callee = tmp_path / "model" / "kernels" / "condensation.py"
    callee.write_text(callee.read_text() + "\n# edited\n")
    second = folder()
    assert second != first and second.parent == first.parent
    # a version's folder is marked used by every process that uses it; others unused for a week go
    week = 7 * 24 * 3600
    os.utime(second, (time.time() - 2 * week,) * 2)
    os.utime(first, (time.time() - 2 * week,) * 2)
    recent = first.parent / "smg-kernels-recent"
    recent.mkdir()
    os.utime(recent, (time.time() - week / 7,) * 2)
    assert folder() == second and time.time() - second.stat().st_mtime < 600
    assert not first.exists() and recent.exists()


def test_many_chunks_of_items_are_the_numpy_engine(monkeypatch):
    """A batch over several of the compiled assembly's chunks (two full, one partial): the same 6×6
    and idle counts item by item, so no chunk reads another's data."""
    from model.structure import _CHUNK

    robot = compile_robot(_delta_designs(2, 11))
    rng = np.random.default_rng(13)
    n = _CHUNK + _CHUNK // 2 + 7  # per design: 2 × n items, the last chunk partial
    poses = _poses(rng, n, np.array([0.0, 0.0, 0.78]), np.array([0.2, 0.2, 0.1]))
    fast, ref = both_paths(monkeypatch, lambda: robot_stiffness(robot, poses))
    assert ref.ok.size > 2 * _CHUNK and ref.ok.all() and np.array_equal(fast.ok, ref.ok)
    assert np.array_equal(fast.idle, ref.idle)
    k_f, k_r = fast.K.reshape(-1, 6, 6), ref.K.reshape(-1, 6, 6)
    assert max(scaled_error(a, b) for a, b in zip(k_f, k_r)) < 1e-12


def test_the_unheld_test_compiled_is_the_eigenvalue_test(monkeypatch):
    """Held, barely held, unheld, rank-deficient and NaN 6×6s: the same mask as the eigenvalues."""
    from model.structure import UNHELD_TOL, unheld

    rng = np.random.default_rng(17)
    ks = []
    for lam_min in (1.0, 1e-3, 1e3 * UNHELD_TOL, 1e-2 * UNHELD_TOL, 0.0, -1e-6):
        v, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        lam = np.concatenate([[lam_min], rng.uniform(0.5, 2.0, 5)])
        d = np.diag(rng.uniform(0.1, 1e4, 6))  # rotations and translations of unlike scales
        ks.append(d @ (v * lam) @ v.T @ d)
    ks.append(np.full((6, 6), np.nan))
    ks.append(np.diag([1.0, 2.0, 3.0, 0.0, 5.0, 6.0]))  # a zero diagonal
    ks = np.array(ks)
    fast, ref = both_paths(monkeypatch, lambda: unheld(ks))
    assert ref.tolist() == [False, False, False, True, True, True, False, True]
    assert np.array_equal(fast, ref)


def test_a_hessian_with_a_nan_condenses_to_nan(monkeypatch):
    """A value that is not finite anywhere in an item's Hessian: that item NaN (as the reference),
    its neighbours untouched."""
    from model.assembly import condense
    from model.kernels.condensation import condense_compiled

    rng = np.random.default_rng(19)
    a = rng.normal(size=(3, 9, 9))
    h = a @ np.swapaxes(a, -1, -2) + 9 * np.eye(9)
    h[1, 7, 2] = h[1, 2, 7] = np.nan  # in K_cc
    h[2, 0, 0] = np.inf  # in K_kk
    keep = np.array([0, 1, 2])
    fast, ref = condense_compiled(h, keep), condense(h, keep)
    for i in range(3):
        assert np.array_equal(np.isfinite(fast[i]).all(), np.isfinite(ref[i]).all())
    assert scaled_error(fast[0], ref[0]) < 1e-12


def test_the_home_configuration_is_the_identity_motion(monkeypatch):
    """At q = 0 (Newton's start) the compiled factors skip their trigonometry: every factor's motion
    is then exactly the reference's (the identity), twists and all, for each robot's limbs."""
    from model.robot.kinematics import limb_chain

    for designs in (_delta_designs(2, 23), [as_description(any_preset("reference"))],
                    [as_description(any_preset("orthoglide-reference"))]):
        robot = compile_robot(designs)
        for li in range(len(robot.limbs)):
            q = np.zeros((len(designs), 3, robot.n_vars[li]))
            fast, ref = both_paths(monkeypatch, lambda r=robot, li=li, q=q: limb_chain(r, li, q, 1))
            for name in ("rot", "pos", "twists"):
                assert np.array_equal(getattr(fast, name), getattr(ref, name)), name
