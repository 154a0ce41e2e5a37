"""The `smg` command line (the only I/O around the model).

    smg stiffness DESIGN.json --pose x,y,z,phi [--pose ...] [--cycle N] [--json]
    smg constructions [--design DESIGN.json] [--json]
    smg laminate 0,90,90,0 [--material ltm25] [--json]
    smg frequencies DESIGN.json --pose x,y,z,phi [--lumped] [--json]
    smg analyze DESIGN.json --out DIR [--samples N] [--json]
    smg draw DESIGN.json [--pose x,y,z[,phi]] --out robot.svg|robot.png
    smg optimize SPEC.json|--thesis --out DIR [--population N] [--generations N] [--seed N] [--dask-scheduler A]
    smg optimize --resume DIR/checkpoint.json --out DIR
    smg serve [--db URL] [--workers N] [--port P] [--lease-seconds S]   (settings: SMG_… variables)
    smg worker --db URL [--max-attempts N] [--memory-mb M] [--dask-scheduler A]
    smg submit SPEC.json --server URL;  smg status RUN --server URL;  smg download RUN --format csv|json
    smg cancel RUN --server URL

DESIGN is a path to a design in the interchange format (MODEL.md §10) or a preset name
(``reference``); design and spec files are UTF-8 JSON (NaN and Infinity are not JSON).
`--cycle` takes at most 100 000 samples and `analyze --samples` at most 10 000.  Bad input
(a bad value, an unreadable or invalid file, an output folder that cannot be written, a
checkpoint that is not one, a server address that is not an http(s) URL) exits with
status 2 and one line, ``error: ...``, naming the argument or field; never a traceback.
"""

from __future__ import annotations

import argparse
import http.client
import json
import math
import os
import sys
import tempfile
import urllib.parse
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from model import SMGDesign, describe_validation_error, evaluate_stiffness, preset, stiffness_improvement_index
from model.cycle import cycle_times
from model.members.laminate import PlyArrays, laminate
from model.smg.constructions import AXES, comparison_table, construction_materials, construction_warnings

from .files import json_safe

#: The most samples of the test cycle `smg stiffness --cycle` evaluates (about 1.6 GB of memory).
MAX_CYCLE_SAMPLES = 100_000
#: The most instants `smg analyze --samples` evaluates (every analysis at every instant).
MAX_ANALYSIS_SAMPLES = 10_000
#: The most worker processes `smg serve --workers` starts, and the longest lease.
MAX_WORKERS = 256
MAX_LEASE_SECONDS = 86_400.0


class CliError(Exception):
    """A user-facing error: printed as one line, exit status 2."""


def read_json_file(ref: str):
    """The JSON value in the file `ref`; a CliError naming the file if it cannot be read, is
    not UTF-8, not JSON (NaN and Infinity are not), or is nested too deeply."""
    try:
        raw = Path(ref).read_bytes()
    except OSError as e:
        raise CliError(f"{ref}: cannot read ({e.strerror or e})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise CliError(f"{ref}: not UTF-8 text (invalid byte at offset {e.start})") from None

    def no_constant(name):
        raise CliError(f"{ref}: {name} is not valid JSON")

    try:
        return json.loads(text, parse_constant=no_constant)
    except json.JSONDecodeError as e:
        raise CliError(f"{ref}: invalid JSON at line {e.lineno} column {e.colno}: {e.msg}") from None
    except RecursionError:
        raise CliError(f"{ref}: nested too deeply") from None
    except ValueError as e:  # e.g. an integer with more digits than Python converts
        raise CliError(f"{ref}: invalid JSON: {e}") from None


def load_any_design(ref: str):
    """A design of any family (an SMG or a Delta, by its "robot" field) from a JSON file, or
    a named preset when no such file exists."""
    from model.robots import ROBOT_PRESETS, any_preset, design_from_data

    path = Path(ref)
    if not path.exists():
        if ref in ROBOT_PRESETS:
            return any_preset(ref)
        raise CliError(f"{ref}: no such file (and not a preset: {', '.join(ROBOT_PRESETS)})")
    data = read_json_file(ref)
    if not isinstance(data, dict):
        raise CliError(f"{ref}: a design must be a JSON object")
    try:
        return design_from_data(data)
    except ValidationError as e:
        raise CliError(describe_validation_error(e)) from None
    except ValueError as e:
        raise CliError(str(e)) from None
    except RecursionError:
        raise CliError(f"{ref}: nested too deeply") from None


def load_design(ref: str) -> SMGDesign:
    """An SMG design from a JSON file or a preset (for the commands that are SMG-only)."""
    design = load_any_design(ref)
    if not isinstance(design, SMGDesign):
        raise CliError(f"{ref}: this command analyses SMG designs only (this is a {design.robot} design)")
    return design


def output_folder(arg: str, name: str = "--out") -> Path:
    """The output folder `arg`, created, and checked writable before any work is done."""
    out = Path(arg)
    if out.exists() and not out.is_dir():
        raise CliError(f"{name}: {arg} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as e:
        raise CliError(f"{name}: {arg}: cannot write there ({e.strerror or e})") from None
    return out


def parse_pose(text: str, translational: bool = False) -> tuple[float, ...]:
    """`--pose x,y,z,phi` (m, rad); for a robot whose platform cannot turn (a Delta) `x,y,z`,
    a fourth value, if given, must be 0."""
    parts = text.split(",")
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if translational:
        if len(vals) not in (3, 4) or not all(math.isfinite(v) for v in vals):
            raise CliError(f"--pose: expected x,y,z (three finite numbers, m), got {text!r}")
        if len(vals) == 4 and vals[3] != 0:
            raise CliError(f"--pose: this robot's platform does not rotate; a fourth value must be 0, got {text!r}")
        return vals[:3]
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
        raise CliError(f"--pose: expected x,y,z,phi (four finite numbers, m and rad), got {text!r}")
    return vals  # type: ignore[return-value]


def _robot_pose(text: str, design) -> tuple[float, ...]:
    """`--pose` for the design's robot: x,y,z,phi for an SMG, x,y,z for a Delta, and the
    platform's motion type for a general description (3T: x,y,z; 3T1R: x,y,z,phi; 6: six)."""
    motion = getattr(getattr(design, "platform", None), "motion", None)
    if isinstance(design, SMGDesign) or motion == "3T1R":
        return parse_pose(text)
    if motion == "6":
        parts = text.split(",")
        try:
            vals = tuple(float(p) for p in parts)
        except ValueError:
            vals = ()
        if len(vals) != 6 or not all(math.isfinite(v) for v in vals):
            raise CliError(f"--pose: expected x,y,z,rx,ry,rz (six finite numbers), got {text!r}")
        return vals
    return parse_pose(text, translational=True)


def _negative_values_joined(argv: list[str]) -> list[str]:
    """`--pose -0.05,0,0.8` as `--pose=-0.05,0,0.8`, and a layup that starts with a negative angle
    (`smg laminate -45,45`) given a leading space: argparse would read either as an option."""
    out: list[str] = []
    laminate = next((a for a in argv if not a.startswith("-")), None) == "laminate"  # the subcommand
    i = 0
    while i < len(argv):
        a = argv[i]
        negative = len(a) > 1 and a[0] == "-" and a[1] in "0123456789."
        if a == "--pose" and i + 1 < len(argv) and argv[i + 1][:1] == "-" and argv[i + 1][1:2] in "0123456789.":
            out.append(f"--pose={argv[i + 1]}")
            i += 2
            continue
        if laminate and negative and (i == 0 or argv[i - 1] != "--material"):  # not --material's own value
            a = " " + a  # the layup (cmd_laminate strips it)
        out.append(a)
        i += 1
    return out


def _print_json(obj) -> None:
    """A result as JSON on stdout: NaN and infinities as null (strict JSON, never `NaN`)."""
    print(json.dumps(json_safe(obj), indent=1, allow_nan=False))


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def stiffness_results(design: SMGDesign, poses, cycle: int | None) -> list[dict]:
    """The JSON-ready result rows of `smg stiffness`; SII is against the reference design
    at its reference pose (5.11)."""
    ref = evaluate_stiffness(preset("reference"))
    kt0, kr0 = float(ref.kappa_t[0, 0]), float(ref.kappa_r[0, 0])
    if cycle is not None:
        res = evaluate_stiffness(design, cycle=cycle)
        times = cycle_times(cycle)
    else:
        res = evaluate_stiffness(design, np.array(poses) if poses else None)
        times = None
    rows = []
    for i in range(res.poses.shape[1]):
        ok = bool(res.ok[0, i])
        pose = res.poses[0, i]
        row = {
            "pose": dict(zip(("x", "y", "z", "phi"), map(float, pose))),
            "reachable": ok,
            "K": res.K[0, i].tolist() if ok else None,
            "kappa_t": _num(res.kappa_t[0, i]),
            "kappa_r": _num(res.kappa_r[0, i]),
            "lambda_min_K22": _num(res.lambda_min_k22[0, i]),
            "lambda_min_K11": _num(res.lambda_min_k11[0, i]),
            "sii": _num(stiffness_improvement_index(res.kappa_t[0, i], res.kappa_r[0, i], kt0, kr0)),
            "theta": {
                limb: [_num(v) for v in res.theta[0, i, j]] for j, limb in enumerate(("I", "II"))
            },
            "shear_deg": {
                limb: {"proximal": _num(res.shear_deg[0, i, j, 0]), "distal": _num(res.shear_deg[0, i, j, 1])}
                for j, limb in enumerate(("I", "II"))
            },
            "singularity_margin_deg": _num(res.singularity_margin_deg[0, i]),
            "reason": str(res.reason[0, i]) or None,
        }
        if times is not None:
            row = {"t": float(times[i]), **row}
        rows.append(row)
    return rows


def _table(rows: list[dict]) -> str:
    head = f"{'t[s]':>6} {'x':>7} {'y':>7} {'z':>7} {'phi[°]':>7} {'κ_t [N]':>12} {'κ_r [N·m]':>12} " \
           f"{'θI2[°]':>7} {'θI3[°]':>7} {'θII2[°]':>7} {'θII3[°]':>7} {'margin[°]':>9}  note"
    lines = [head]
    for r in rows:
        p = r["pose"]
        t = f"{r['t']:6.3f}" if "t" in r else f"{'':>6}"

        def f(v, w, fmt):
            return f"{v:{w}{fmt}}" if v is not None else f"{'-':>{w}}"

        th = r["theta"]
        deg = lambda v: None if v is None else math.degrees(v)  # noqa: E731
        lines.append(
            f"{t} {p['x']:7.4f} {p['y']:7.4f} {p['z']:7.4f} {math.degrees(p['phi']):7.2f} "
            f"{f(r['kappa_t'], 12, '.5g')} {f(r['kappa_r'], 12, '.5g')} "
            f"{f(deg(th['I'][1]), 7, '.2f')} {f(deg(th['I'][2]), 7, '.2f')} "
            f"{f(deg(th['II'][1]), 7, '.2f')} {f(deg(th['II'][2]), 7, '.2f')} "
            f"{f(r['singularity_margin_deg'], 9, '.2f')}  {r['reason'] or ''}"
        )
    return "\n".join(lines)


def cmd_constructions(args) -> int:
    rows = comparison_table(load_design(args.design) if args.design else None)
    out = [{k: r[k] for k in ("name", "joint", "mass_kg", "stiffness_diagonal", "description", "warnings")}
           for r in rows]
    if args.json:
        _print_json({"constructions": out})
        return 0
    print("Π-joint constructions: 6×6 diagonal at c2 with body 1 clamped, joint frame at the rectangle")
    print("(d along the members, q the short side, n the hinge axis; rot in N·m/rad, tr in N/m; mass of one joint)")
    head = f"{'joint':<9} {'construction':<20} {'mass [kg]':>9} " + " ".join(f"{a:>10}" for a in AXES)
    print(head)
    for r in out:
        diag = " ".join(f"{r['stiffness_diagonal'][a]:10.4g}" for a in AXES)
        print(f"{r['joint']:<9} {r['name']:<20} {r['mass_kg']:9.4f} {diag}")
    return 0


def _ply_material(name: str):
    from model.parts import PlyMaterial

    lib = construction_materials()
    if name not in lib or lib[name]["kind"] != "ply":
        plies = sorted(k for k, v in lib.items() if v["kind"] == "ply")
        raise CliError(f"--material: unknown ply material {name!r} (known: {', '.join(plies)})")
    return PlyMaterial.model_validate(lib[name])


def cmd_laminate(args) -> int:
    text = args.layup.strip()
    if not text:
        raise CliError("layup: empty (give ply angles in degrees, bottom ply first, e.g. 0,90,90,0)")
    try:
        angles = [float(a) for a in text.split(",")]
    except ValueError:
        raise CliError(f"layup: expected comma-separated ply angles in degrees, got {text!r}") from None
    for i, a in enumerate(angles):
        if not (math.isfinite(a) and -90.0 <= a <= 90.0):
            raise CliError(f"layup.{i}: ply angle {a:g}° out of range [-90, 90]")
    mat = _ply_material(args.material)
    lam = laminate(np.array(angles), PlyArrays.from_material(mat))
    out = {
        "layup": angles, "material": args.material,
        "A": lam.A.tolist(), "B": lam.B.tolist(), "D": lam.D.tolist(),
        "Ex": float(lam.Ex), "Ey": float(lam.Ey), "Gxy": float(lam.Gxy), "nuxy": float(lam.nuxy),
        "thickness": float(lam.thickness), "mass_per_area": float(lam.mass_per_area),
        "symmetric": bool(lam.symmetric), "balanced": bool(lam.balanced),
    }
    if args.json:
        _print_json(out)
        return 0
    print(f"laminate [{'/'.join(f'{a:g}' for a in angles)}] of {args.material}, bottom ply first; "
          f"t = {lam.thickness * 1e3:.4g} mm, {lam.mass_per_area:.4g} kg/m²")
    for name, unit in (("A", "N/m"), ("B", "N"), ("D", "N·m")):
        print(f"{name} [{unit}] =")
        print(np.array2string(getattr(lam, name), precision=5, max_line_width=120))
    print(f"Ex = {lam.Ex / 1e9:.4f} GPa, Ey = {lam.Ey / 1e9:.4f} GPa, Gxy = {lam.Gxy / 1e9:.4f} GPa, "
          f"nuxy = {lam.nuxy:.4f}")
    if not lam.symmetric:
        print("note: unsymmetric (B ≠ 0): bending–extension coupling is not captured by the beam model")
    if not lam.balanced:
        print("note: unbalanced (A16, A26 ≠ 0): shear–extension coupling is not captured by the beam model")
    return 0


def cmd_frequencies(args) -> int:
    from model.smg.dynamics import natural_frequencies

    design = load_any_design(args.design)
    other = not isinstance(design, SMGDesign)
    poses = [_robot_pose(p, design) for p in (args.pose or [])]
    if other:
        from .robot_cli import frequency_rows

        rows = frequency_rows(design, poses, args.lumped)
    else:
        res = natural_frequencies(design, np.array(poses) if poses else None, lumped=args.lumped)
        rows = []
        for i in range(res.poses.shape[1]):
            ok = bool(res.ok[0, i])
            rows.append({
                "pose": dict(zip(("x", "y", "z", "phi"), map(float, res.poses[0, i]))),
                "reachable": ok,
                "frequencies_hz": [float(f) for f in res.frequencies_hz[0, i]] if ok else None,
                "reason": str(res.reason[0, i]) or None,
            })
    if args.json:
        _print_json(rows[0] if len(rows) == 1 else {"results": rows})
        return 0
    mode = "half of each member's mass lumped on its end bodies" if args.lumped else "massless members"
    print(f"design {design.name}: natural frequencies [Hz], motors locked, {mode}")
    for r in rows:
        p = r["pose"]
        head = f"pose ({p['x']:.4f}, {p['y']:.4f}, {p['z']:.4f}) m" + (
            f", φ = {math.degrees(p['phi']):.2f}°:" if "phi" in p else ":")
        if r["frequencies_hz"] is None:
            print(f"{head} {r['reason']}")
        else:
            print(head, " ".join(f"{f:.4g}" for f in r["frequencies_hz"]))
    return 0


def cmd_analyze(args) -> int:
    from .analysis import write_analysis
    from .robot_analysis import write_robot_analysis

    design = load_any_design(args.design)
    if args.samples < 2:
        raise CliError(f"--samples: need at least 2, got {args.samples}")
    if args.samples > MAX_ANALYSIS_SAMPLES:
        raise CliError(f"--samples: at most {MAX_ANALYSIS_SAMPLES}, got {args.samples}")
    out = output_folder(args.out)
    smg = isinstance(design, SMGDesign)
    writer = write_analysis if smg else write_robot_analysis  # the SMG's full set, or a Delta's / description's
    try:
        summary = writer(design, out, args.samples)
    except ValueError as e:
        raise CliError(str(e)) from None
    if args.json:
        _print_json(summary)
    elif not smg:
        print(f"design {design.name} ({design.robot}): analysis along the test cycle ({args.samples} samples) "
              f"written to {out}/")
        print(f"  κ_t {summary['kappa_t_min_N']:.6g} N (at t = {summary['kappa_t_min_at_s']:.4f} s) to "
              f"{summary['kappa_t_max_N']:.6g} N; κ_r {summary['kappa_r_min_Nm']:.6g} N·m (at t = "
              f"{summary['kappa_r_min_at_s']:.4f} s) to {summary['kappa_r_max_Nm']:.6g} N·m")
        print(f"  lowest natural frequency {summary['lowest_frequency_hz']:.4g} Hz at "
              f"t = {summary['lowest_frequency_at_s']:.4f} s")
    else:
        print(f"design {design.name}: analysis along the test cycle ({args.samples} samples) written to {out}/")
        print(f"  min κ_t {summary['kappa_t_min_N']:.6g} N at t = {summary['kappa_t_min_at_s']:.4f} s; "
              f"min κ_r {summary['kappa_r_min_Nm']:.6g} N·m at t = {summary['kappa_r_min_at_s']:.4f} s")
        print(f"  lowest natural frequency {summary['lowest_frequency_hz']:.4g} Hz at "
              f"t = {summary['lowest_frequency_at_s']:.4f} s (harmonic "
              f"{summary['resonance_at_lowest_frequency']['harmonic']})")
        print("  peak actuator torques [N·m]: " + ", ".join(
            f"{k} {v:.4g}" for k, v in summary["peak_actuator_torque_Nm"].items()))
        print(f"  harmonics needed (rms < {summary['harmonics_tolerance']:g} relative): " + ", ".join(
            f"{k} {v}" for k, v in summary["harmonics_needed"].items()))
    return 0


def _resume(ref: str):
    """The run continued from the checkpoint file `ref` (one CliError for anything else)."""
    from optimizer import CheckpointError, OptimizationRun

    from .optimize_cli import CHECKPOINT_FILE

    path = Path(ref)
    if path.is_dir():
        raise CliError(f"--resume: {ref} is a folder; give its checkpoint file ({path / CHECKPOINT_FILE})")
    if not path.is_file():
        raise CliError(f"--resume: {ref}: no such checkpoint file")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise CliError(f"--resume: {ref}: cannot read ({e.strerror or e})") from None
    try:
        return OptimizationRun.from_state(data)
    except CheckpointError as e:
        raise CliError(f"--resume: {ref}: {e}") from None


def _new_run(args):
    """A new run from SPEC.json or --thesis with the command line's overrides."""
    from optimizer import OptimizationRun, resolve_spec

    if args.thesis == bool(args.spec):
        raise CliError("give a SPEC.json or --thesis (not both)")
    data = {"preset": "thesis"} if args.thesis else _read_json(args.spec, "SPEC")
    algo = data.setdefault("algorithm", {}) if isinstance(data, dict) else {}
    for key in ("population", "generations", "seed"):
        if getattr(args, key) is not None:
            algo[key] = getattr(args, key)
    try:
        spec = resolve_spec(data)
    except ValidationError as e:
        raise CliError(describe_validation_error(e)) from None
    except (KeyError, TypeError, AttributeError, OverflowError) as e:
        raise CliError(str(e).strip("'\"")) from None
    except RecursionError:
        raise CliError(f"{args.spec or 'SPEC'}: nested too deeply") from None
    if spec.algorithm.population * spec.algorithm.generations > args.max_evaluations:
        raise CliError(f"algorithm: population × generations = "
                       f"{spec.algorithm.population * spec.algorithm.generations} exceeds "
                       f"--max-evaluations {args.max_evaluations}")
    try:
        return OptimizationRun(spec)
    except ValueError as e:  # the base design of a space by variables cannot be evaluated or normalise
        raise CliError(str(e).splitlines()[0]) from None


def cmd_optimize(args) -> int:
    from .optimize_cli import run_optimization

    if args.max_evaluations < 1:
        raise CliError(f"--max-evaluations: need at least 1, got {args.max_evaluations}")
    if args.resume:
        if args.spec or args.thesis:
            raise CliError("--resume continues the checkpoint's own spec: give no SPEC or --thesis")
        for key in ("population", "generations", "seed"):
            if getattr(args, key) is not None:
                raise CliError(f"--{key}: a resumed run continues the checkpoint's own spec; give no --{key}")
        run = _resume(args.resume)
    else:
        run = _new_run(args)
    out = output_folder(args.out)
    if args.dask_scheduler:
        run.client = run.problem.client = _dask_client(args.dask_scheduler)
    res = run_optimization(run, out, progress=not args.quiet)
    rows = res.rows()
    last = res.history[-1] if res.history else {}
    if rows:
        head = (f"{run.spec.name}: {len(rows)} designs on the front after {last.get('generation')} generations "
                f"({last.get('evaluations')} evaluations, hypervolume {last.get('hypervolume', 0):.5g}); ")
        if run.spec.by_variables:
            from optimizer.quantities import objective_column

            spans = []
            units = res.units()
            for o in run.spec.objectives:
                col = objective_column(run.spec, o)
                vals = [r[col] for r in rows if r.get(col) is not None]
                spans.append(f"{col} {min(vals):.4g} to {max(vals):.4g} {units[col]}" if vals else f"{col} –")
            print(head + "; ".join(spans) + f"; results in {out}/")
        else:
            sii = [r["sii"] for r in rows]
            print(head + f"SII {min(sii):.3f} to {max(sii):.3f}; results in {out}/")
    else:
        print(f"{run.spec.name}: no feasible design found; results in {out}/")
    return 0


def _dask_client(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise CliError("--dask-scheduler: needs dask.distributed (pip install smg-design[dask])") from None
    try:
        return Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError) as e:
        raise CliError(f"--dask-scheduler: cannot connect to {address}: {e}") from None


def _read_json(ref: str, what: str):
    path = Path(ref)
    if path.is_dir():
        raise CliError(f"{ref}: a folder, not a {what} file")
    if not path.is_file():
        raise CliError(f"{ref}: no such file")
    return read_json_file(ref)


def _lease(seconds: float) -> float:
    if not (math.isfinite(seconds) and 0 < seconds <= MAX_LEASE_SECONDS):
        raise CliError(f"--lease-seconds: expected a number of seconds in (0, {MAX_LEASE_SECONDS:g}], got {seconds:g}")
    return seconds


def cmd_serve(args) -> int:
    from .service_cli import serve

    if not 0 <= args.workers <= MAX_WORKERS:
        raise CliError(f"--workers: expected 0 to {MAX_WORKERS}, got {args.workers}")
    if not 0 <= args.port <= 65535:
        raise CliError(f"--port: expected a TCP port, 0 to 65535, got {args.port}")
    return serve(args.db, args.workers, args.host, args.port, _lease(args.lease_seconds))


def cmd_worker(args) -> int:
    import logging

    _lease(args.lease_seconds)
    from pydantic import ValidationError

    from .settings import Settings
    from .worker import worker_loop

    try:
        settings = Settings.from_env(args.db)
    except ValidationError as e:
        err = e.errors()[0]
        raise CliError(f"SMG_{'_'.join(map(str, err['loc'])).upper()}: {err['msg']}") from None
    memory = settings.worker_memory_mb if args.memory_mb is None else (args.memory_mb or None)
    if memory is not None and memory < 256:
        raise CliError(f"--memory-mb: need 0 (no limit) or at least 256, got {memory}")
    attempts = settings.max_attempts if args.max_attempts is None else args.max_attempts
    if attempts < 1:
        raise CliError(f"--max-attempts: need at least 1, got {attempts}")
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    try:
        worker_loop(settings.db_url, args.lease_seconds, exit_when_idle=args.exit_when_idle, nice=args.nice,
                    max_attempts=attempts, memory_mb=memory,
                    dask_scheduler=args.dask_scheduler or settings.dask_scheduler)
    except ValueError as e:  # a database URL that cannot be one
        raise CliError(str(e)) from None
    return 0


def server_url(server: str) -> str:
    """`--server`: an http:// or https:// URL with a host (and no query or fragment)."""
    hint = "an http:// or https:// URL such as http://127.0.0.1:8000"
    if any(c.isspace() or not c.isprintable() for c in server):
        raise CliError(f"--server: expected {hint}, got {server!r}")
    try:
        u = urllib.parse.urlsplit(server)
        u.port  # noqa: B018 - raises ValueError for a port out of range
    except ValueError as e:
        raise CliError(f"--server: {server!r} is not a valid URL ({e})") from None
    if u.scheme not in ("http", "https") or not u.hostname:
        raise CliError(f"--server: expected {hint}, got {server!r}")
    if u.query or u.fragment:
        raise CliError(f"--server: {server!r}: give the server's address without a query or fragment")
    return server


def run_path(run_id: str, tail: str = "") -> str:
    """The API path of a run: the id percent-encoded, so it always names one run."""
    if not run_id:
        raise CliError("run: empty run id")
    return f"/runs/{urllib.parse.quote(run_id, safe='')}{tail}"


def _client(args, method, path, body=None, raw=False):
    from .service_cli import client_request

    server = server_url(args.server)
    try:
        status, payload = client_request(server, method, path, body, args.token, raw)
    except TimeoutError:
        raise CliError(f"--server: {server}: no answer in time") from None
    except ConnectionError as e:
        raise CliError(str(e)) from None
    except (ValueError, http.client.HTTPException) as e:  # not JSON, or not HTTP
        raise CliError(f"--server: {server}: not a valid answer ({type(e).__name__}: {e})") from None
    if status >= 400:
        err = payload.get("error", {}) if isinstance(payload, dict) else {}
        raise CliError(f"server answered {status}: {err.get('message', payload) if isinstance(err, dict) else err}")
    if not raw and not isinstance(payload, dict):
        raise CliError(f"--server: {server}: not a valid answer (expected a JSON object)")
    return payload


def cmd_submit(args) -> int:
    data = _read_json(args.spec, "SPEC")
    out = _client(args, "POST", "/runs", data)
    print(json.dumps(out) if args.json else f"queued run {out.get('id')} ({args.server.rstrip('/')}{out.get('url')})")
    return 0


def _run_line(out: dict) -> str:
    hv = out.get("hypervolume")
    hv = f"{hv:.6g}" if isinstance(hv, (int, float)) else hv
    return (f"run {out.get('id')} ({out.get('name')}): {out.get('status')}, generation "
            f"{out.get('generation')}/{out.get('generations')}, {out.get('evaluations')} evaluations, "
            f"hypervolume {hv}" + (f"; error: {out['error']}" if out.get("error") else ""))


def cmd_status(args) -> int:
    out = _client(args, "GET", run_path(args.run))
    print(json.dumps(out, indent=1) if args.json else _run_line(out))
    return 0


def cmd_cancel(args) -> int:
    out = _client(args, "POST", run_path(args.run, "/cancel"))
    print(json.dumps(out, indent=1) if args.json else f"cancel requested: {_run_line(out)}")
    return 0


def cmd_download(args) -> int:
    payload = _client(args, "GET", run_path(args.run, f"/front?format={args.format}"), raw=True)
    if args.output:
        try:
            Path(args.output).write_bytes(payload)
        except OSError as e:
            raise CliError(f"--output: {args.output}: cannot write ({e.strerror or e})") from None
    else:
        sys.stdout.write(payload.decode("utf-8", errors="replace"))
    return 0


def cmd_stiffness(args) -> int:
    design = load_any_design(args.design)
    other = not isinstance(design, SMGDesign)
    poses = [_robot_pose(p, design) for p in (args.pose or [])]
    if args.cycle is not None and poses:
        raise CliError("--cycle and --pose: give one or the other")
    if args.cycle is not None and args.cycle < 2:
        raise CliError(f"--cycle: need at least 2 samples, got {args.cycle}")
    if args.cycle is not None and args.cycle > MAX_CYCLE_SAMPLES:
        raise CliError(f"--cycle: at most {MAX_CYCLE_SAMPLES} samples, got {args.cycle}")
    if other:
        from .robot_cli import stiffness_rows, table

        rows = stiffness_rows(design, poses, args.cycle)
        if args.json:
            _print_json({"design": design.name, "robot": design.robot, "warnings": [], "results": rows})
        else:
            print(f"design {design.name} ({design.robot}): 6×6 Cartesian stiffness at the TCP (SI units)")
            print(table(rows))
            if len(rows) == 1 and rows[0]["K"] is not None:
                print("K =")
                print(np.array2string(np.array(rows[0]["K"]), precision=5, max_line_width=150))
        return 0
    rows = stiffness_results(design, poses, args.cycle)
    warnings = construction_warnings(design)
    if args.json:
        _print_json({"design": design.name, "warnings": warnings, "results": rows})
    else:
        for w in warnings:
            print(f"warning: {w}")
        print(f"design {design.name}: 6×6 Cartesian stiffness at P (SI units; angles in degrees)")
        print(_table(rows))
        if len(rows) == 1 and rows[0]["K"] is not None:
            print("K =")
            print(np.array2string(np.array(rows[0]["K"]), precision=5, max_line_width=150))
    return 0


def cmd_draw(args) -> int:
    from .draw_cli import draw

    design = load_any_design(args.design)
    pose = _robot_pose(args.pose, design) if args.pose is not None else None
    try:
        return draw(design, pose, args.out)
    except ValueError as e:  # a pose out of reach, an output file that cannot be written
        raise CliError(str(e)) from None


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2
        raise CliError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="smg", description="smg-design: structural design of the McGill SMG")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("stiffness", help="6×6 Cartesian stiffness and indices of one design")
    s.add_argument("design", help="design JSON (interchange format) or preset name, e.g. 'reference'")
    s.add_argument("--pose", action="append", metavar="x,y,z[,phi]",
                   help="pose of the TCP (m, rad; a Delta's is x,y,z); repeatable")
    s.add_argument("--cycle", type=int, metavar="N",
                   help=f"N samples of the design's test cycle instead (2 to {MAX_CYCLE_SAMPLES})")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_stiffness)
    fq = sub.add_parser("frequencies", help="natural frequencies of one design at given poses")
    fq.add_argument("design", help="design JSON or preset name")
    fq.add_argument("--pose", action="append", metavar="x,y,z[,phi]",
                    help="pose of the TCP (m, rad; a Delta's is x,y,z); repeatable")
    fq.add_argument("--lumped", action="store_true", help="lump half of each member's mass on its end bodies")
    fq.add_argument("--json", action="store_true", help="print JSON")
    fq.set_defaults(func=cmd_frequencies)
    an = sub.add_parser("analyze", help="all analyses along the test cycle: plots, CSV and JSON")
    an.add_argument("design", help="design JSON or preset name")
    an.add_argument("--out", required=True, help="output folder (created)")
    an.add_argument("--samples", type=int, default=101,
                    help=f"instants along the cycle (default 101, at most {MAX_ANALYSIS_SAMPLES})")
    an.add_argument("--json", action="store_true", help="print the summary as JSON")
    an.set_defaults(func=cmd_analyze)
    dr = sub.add_parser("draw", help="a to-scale drawing of one design at a pose: top and side views")
    dr.add_argument("design", help="design JSON (any robot) or preset name")
    dr.add_argument("--pose", metavar="x,y,z[,phi]", help="pose of the TCP (m, rad; default the reference pose)")
    dr.add_argument("--out", required=True, help="the file to write: .svg or .png")
    dr.set_defaults(func=cmd_draw)
    op = sub.add_parser("optimize", help="NSGA-II over the design space: Pareto front, history, plot")
    op.add_argument("spec", nargs="?", help="run spec JSON (see optimizer.run_spec_schema)")
    op.add_argument("--thesis", action="store_true", help="the thesis's run (population 100, 1000 generations)")
    op.add_argument("--out", required=True, help="output folder (created)")
    op.add_argument("--population", type=int, help="override the population size")
    op.add_argument("--generations", type=int, help="override the number of generations")
    op.add_argument("--seed", type=int, help="override the seed")
    op.add_argument("--resume", metavar="CHECKPOINT", help="continue from a checkpoint.json written to an --out folder")
    op.add_argument("--max-evaluations", type=int, default=10_000_000, help="refuse larger runs")
    op.add_argument("--quiet", action="store_true", help="no progress bar")
    op.add_argument("--dask-scheduler", metavar="ADDRESS", help="evaluate each population on this "
                                                                "dask.distributed scheduler")
    op.set_defaults(func=cmd_optimize)
    sv = sub.add_parser("serve", help="the REST API, N worker processes and the reaper")
    sv.add_argument("--db", help="SQLAlchemy URL (default: sqlite:///smg-runs.sqlite in this folder)")
    sv.add_argument("--workers", type=int, default=1, help=f"worker processes, 0 to {MAX_WORKERS} (default 1)")
    sv.add_argument("--host", default="127.0.0.1")
    sv.add_argument("--port", type=int, default=8000, help="TCP port, 0 to 65535 (default 8000)")
    sv.add_argument("--lease-seconds", type=float, default=30.0, help="a run's lease, > 0 (default 30)")
    sv.set_defaults(func=cmd_serve)
    wk = sub.add_parser("worker", help="a worker executing queued runs from the database")
    wk.add_argument("--db", help="SQLAlchemy URL (default: sqlite:///smg-runs.sqlite)")
    wk.add_argument("--lease-seconds", type=float, default=30.0)
    wk.add_argument("--exit-when-idle", action="store_true", help="stop when the queue is empty")
    wk.add_argument("--nice", type=int, default=10, help="lower the worker's scheduling priority (default 10)")
    wk.add_argument("--max-attempts", type=int, help="worker deaths a run may cause before it is failed "
                                                     "(default $SMG_MAX_ATTEMPTS or 3)")
    wk.add_argument("--memory-mb", type=int, help="this worker's address-space limit, 0 for none "
                                                  "(default $SMG_WORKER_MEMORY_MB or 4096)")
    wk.add_argument("--dask-scheduler", metavar="ADDRESS", help="evaluate on this dask.distributed scheduler "
                                                                "(default $SMG_DASK_SCHEDULER)")
    wk.set_defaults(func=cmd_worker)
    for name, helptext in (("submit", "queue a run spec on a server"), ("status", "a run's status"),
                           ("download", "a run's Pareto front"), ("cancel", "cancel a queued or running run")):
        c_ = sub.add_parser(name, help=helptext)
        if name == "submit":
            c_.add_argument("spec", help="run spec JSON")
        else:
            c_.add_argument("run", help="run id")
        if name == "download":
            c_.add_argument("--format", choices=("csv", "json"), default="csv")
            c_.add_argument("--output", "-o", help="write to this file instead of standard output")
        c_.add_argument("--server", default=os.environ.get("SMG_SERVER", "http://127.0.0.1:8000"),
                        help="the server's http(s) URL (default: $SMG_SERVER or http://127.0.0.1:8000)")
        c_.add_argument("--token", help="API token (default: $SMG_API_TOKEN)")
        c_.add_argument("--json", action="store_true")
        c_.set_defaults(func={"submit": cmd_submit, "status": cmd_status, "download": cmd_download,
                              "cancel": cmd_cancel}[name])
    c = sub.add_parser("constructions", help="the Π-joint construction presets: clamped stiffness and mass")
    c.add_argument("--design", help="base design (default: the reference design)")
    c.add_argument("--json", action="store_true", help="print JSON")
    c.set_defaults(func=cmd_constructions)
    lam = sub.add_parser("laminate", help="ABD matrices and effective moduli of a layup (CLT)")
    lam.add_argument("layup", help="ply angles in degrees, bottom ply first, e.g. 0,90,90,0")
    lam.add_argument("--material", default="ltm25", help="ply material from the library (default ltm25)")
    lam.add_argument("--json", action="store_true", help="print JSON")
    lam.set_defaults(func=cmd_laminate)
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(_negative_values_joined(sys.argv[1:] if argv is None else list(argv)))
        return args.func(args)
    except CliError as e:
        lines = str(e).splitlines() or ["unknown error"]
        more = f" (and {len(lines) - 1} more problem{'s' if len(lines) > 2 else ''})" if len(lines) > 1 else ""
        print(f"error: {lines[0]}{more}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 1
    except OSError as e:  # a file named on the command line that cannot be read or written
        where = f"{e.filename}: " if e.filename else ""
        print(f"error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except MemoryError:
        print("error: out of memory (ask for fewer samples, poses or evaluations)", file=sys.stderr)
        return 2
    except RecursionError:
        print("error: input nested too deeply", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
