"""Checkpoints of an optimisation run as data only: a UTF-8 JSON document, never code.

Version 1 of the format::

    {"format": "smg-design/checkpoint", "version": 1,
     "spec": RunSpec.model_dump(mode="json"),
     "history": [per-generation record, ...], "elapsed": seconds,
     "algorithm": {"is_initialized": bool, "n_iter": int | null, "n_eval": int,
                   "start_time": float | null,
                   "termination": {"perc": float, "force_termination": bool},
                   "random_state": numpy's PCG64 `bit_generator.state` (a dict of ints),
                   "population": null | {"X", "F", "G", "H", "CV", "rank", "crowding",
                                         "n_gen", "n_iter": array, "evaluated": [[str]]}}}

An array is ``{"dtype": "float64" | "int64", "shape": [...], "data": base64 of the
little-endian bytes}``, so every number comes back bit for bit.  The population holds, per
individual (rows, in the population's order), what NSGA-II's next generations read: the
variables X, objectives F, inequality and equality constraints G, H, the constraint
violation CV (feasibility is CV ≤ 0), the non-domination rank and crowding distance of the
last survival (rank −1: not ranked, an infeasible survivor), the generation that created
it and the values it was evaluated for.  Everything else of the algorithm (operators,
survival, duplicate elimination, the termination's limit) is rebuilt from the spec.

`decode` checks everything it reads and raises `CheckpointError` naming the problem;
parsing never executes anything (no pickle).  The checks cover meaning, not only structure
(`Checkpoint.restore`, against the problem rebuilt from the spec):

* every individual's X lies within the design space's bounds (to 1e-12 of the bound's
  magnitude, at least 1e-12) and its integer and choice variables are whole numbers;
* the designs are re-evaluated with the rebuilt problem: the stored F and G must equal the
  evaluated ones to 1e-9 relative (absolute below magnitude 1: F and G are normalised; the
  compiled kernels and the NumPy reference agree to ~1e-11, so a checkpoint outlives a change of
  either or an upgrade).
  Bit-for-bit equality holds on the machine that wrote the checkpoint, but the last bits of
  an evaluation may differ on another CPU, numpy build or Dask worker, so a tolerance keeps
  such honest checkpoints resumable; the stored values are kept, so the resumed run still
  equals the uninterrupted one bit for bit.  The optimum (`opt`) is not stored: it is
  recomputed from the checked population;
* the counters agree with each other and with the spec: n_iter − 1 generations done (at most
  the spec's), as many history records numbered 1, 2, …, the evaluations counted at most
  pop_size for the initial population and n_offsprings per later generation, n_eval equal to
  the last record's, `termination.perc` equal to pymoo's progress for that generation count,
  `force_termination` only in a run done by the counters, times finite, ≥ 0 and below ten
  years (each record's at most the total).
"""

from __future__ import annotations

import base64
import binascii
import json
import math
from dataclasses import dataclass

import numpy as np
from pydantic import ValidationError

from .quantities import objective_column
from .spec import RunSpec

__all__ = ["CheckpointError", "Checkpoint", "encode", "decode", "FORMAT", "VERSION"]

FORMAT = "smg-design/checkpoint"
VERSION = 1
_DTYPES = {"float64": np.dtype("<f8"), "int64": np.dtype("<i8")}
_EVALUATED = {"F", "G", "H", "dF", "dG", "dH", "ddF", "ddG", "ddH"}
_RECORD_INTS = ("generation", "evaluations", "non_dominated", "feasible")
_RECORD_FLOATS = ("hypervolume", "elapsed_s")
_TOLERANCE = 1e-12  # relative to max(1, |value|): the bounds of X
#: the re-evaluated F and G against the stored ones: a checkpoint written with the compiled kernels
#: and read with the NumPy reference (or by another version) differs at ~1e-11 (their rounding);
#: a tampered or corrupted value differs by far more
_EVALUATION_TOLERANCE = 1e-9
_MAX_ELAPSED = 10 * 365.25 * 86400.0  # ten years, in seconds


class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed: the message says what is wrong."""


def _fail(msg: str):
    raise CheckpointError(f"checkpoint: {msg}")


# -- writing ----------------------------------------------------------------------------

def _array(values, dtype: str) -> dict:
    a = np.ascontiguousarray(values, dtype=_DTYPES[dtype])
    return {"dtype": dtype, "shape": list(a.shape), "data": base64.b64encode(a.tobytes()).decode("ascii")}


def _rows(values: list, width: int) -> np.ndarray:
    return np.asarray(values, dtype=float).reshape(len(values), width)


def _population(algorithm) -> dict | None:
    pop, problem = algorithm.pop, algorithm.problem
    if not algorithm.is_initialized or pop is None:
        return None
    ranks, crowding = [], []
    for ind in pop:
        r, c = ind.data.get("rank"), ind.data.get("crowding")
        if (r is None) != (c is None):
            raise ValueError("an individual with a rank but no crowding distance (or the reverse)")
        ranks.append(-1 if r is None else int(r))
        crowding.append(0.0 if c is None else float(c))
    return {
        "X": _array(_rows([i.X for i in pop], problem.n_var), "float64"),
        "F": _array(_rows([i.F for i in pop], problem.n_obj), "float64"),
        "G": _array(_rows([i.G for i in pop], problem.n_ieq_constr), "float64"),
        "H": _array(_rows([i.H for i in pop], problem.n_eq_constr), "float64"),
        "CV": _array(_rows([i.CV for i in pop], 1), "float64"),
        "rank": _array(ranks, "int64"),
        "crowding": _array(crowding, "float64"),
        "n_gen": _array([i.data["n_gen"] for i in pop], "int64"),
        "n_iter": _array([i.data["n_iter"] for i in pop], "int64"),
        "evaluated": [sorted(i.evaluated) for i in pop],
    }


def encode(run) -> bytes:
    """The checkpoint of an `OptimizationRun` (its spec, algorithm, history, elapsed time)."""
    a = run.algorithm
    doc = {
        "format": FORMAT, "version": VERSION,
        "spec": run.spec.model_dump(mode="json"),
        "history": run.history, "elapsed": float(run.elapsed),
        "algorithm": {
            "is_initialized": bool(a.is_initialized),
            "n_iter": None if a.n_iter is None else int(a.n_iter),
            "n_eval": int(a.evaluator.n_eval),
            "start_time": None if a.start_time is None else float(a.start_time),
            "termination": {"perc": float(a.termination.perc),
                            "force_termination": bool(a.termination.force_termination)},
            "random_state": a.random_state.bit_generator.state,
            "population": _population(a),
        },
    }
    return json.dumps(doc, allow_nan=False, separators=(",", ":")).encode("utf-8")


# -- reading ----------------------------------------------------------------------------

def _fields(obj, where: str, keys: set[str]) -> dict:
    if not isinstance(obj, dict):
        _fail(f"{where}: expected a JSON object, got {type(obj).__name__}")
    missing, unknown = sorted(keys - set(obj)), sorted(set(obj) - keys)
    if missing:
        _fail(f"{where}: {', '.join(missing)} missing")
    if unknown:
        _fail(f"{where}: unknown field(s) {', '.join(unknown)}")
    return obj


def _int(v, where: str, lo: int | None = None, hi: int | None = None, why: str = "") -> int:
    if not isinstance(v, int) or isinstance(v, bool):
        _fail(f"{where}: expected an integer, got {v!r}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        _fail(f"{where}: {v} out of range [{lo}, {'∞' if hi is None else hi}]{why and f' ({why})'}")
    return v


def _float(v, where: str, lo: float | None = None, hi: float | None = None, why: str = "") -> float:
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        _fail(f"{where}: expected a finite number, got {v!r}")
    if lo is not None and v < lo:
        _fail(f"{where}: {v!r} below {lo:g}")
    if hi is not None and v > hi:
        _fail(f"{where}: {v!r} above {hi!r}{why and f' ({why})'}")
    return float(v)


def _bool(v, where: str) -> bool:
    if not isinstance(v, bool):
        _fail(f"{where}: expected true or false, got {v!r}")
    return v


def _decode_array(obj, where: str, dtype: str, shape: tuple) -> np.ndarray:
    """An array of `dtype` with `shape` (None: any length); checked before anything is allocated."""
    _fields(obj, where, {"dtype", "shape", "data"})
    if obj["dtype"] != dtype:
        _fail(f"{where} has dtype {obj['dtype']!r}, expected {dtype!r}")
    got = obj["shape"]
    if not (isinstance(got, list) and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in got)):
        _fail(f"{where}: shape must be a list of non-negative integers, got {got!r}")
    if len(got) != len(shape) or any(e is not None and g != e for g, e in zip(got, shape)):
        want = "(" + ", ".join("n" if e is None else str(e) for e in shape) + ("," if len(shape) == 1 else "") + ")"
        _fail(f"{where} has shape {tuple(got)}, expected {want}")
    if not isinstance(obj["data"], str):
        _fail(f"{where}: data must be a base64 string")
    try:
        raw = base64.b64decode(obj["data"].encode("ascii"), validate=True)
    except (binascii.Error, UnicodeEncodeError, ValueError):
        _fail(f"{where}: data is not valid base64")
    need = math.prod(got) * _DTYPES[dtype].itemsize
    if len(raw) != need:
        _fail(f"{where}: {len(raw)} bytes of data for shape {tuple(got)}, expected {need}")
    return np.frombuffer(raw, dtype=_DTYPES[dtype]).reshape(got).astype(np.float64 if dtype == "float64" else np.int64)


def _no_constant(name: str):
    _fail(f"{name} is not valid JSON")


def _no_duplicates(pairs):
    keys = [k for k, _ in pairs]
    if len(set(keys)) != len(keys):
        _fail(f"a JSON object repeats the key {next(k for k in keys if keys.count(k) > 1)!r}")
    return dict(pairs)


def _document(data) -> dict:
    if not isinstance(data, (bytes, bytearray, memoryview)):
        _fail(f"expected bytes, got {type(data).__name__}")
    data = bytes(data)
    if data[:1] == b"\x80":
        _fail("a pickle, not an smg-design checkpoint (pickles are refused: loading one can run code)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        _fail(f"not an smg-design checkpoint (not UTF-8 text: byte {e.start})")
    try:
        doc = json.loads(text, parse_constant=_no_constant, object_pairs_hook=_no_duplicates)
    except CheckpointError:
        raise
    except RecursionError:
        _fail("nested too deeply")
    except json.JSONDecodeError as e:
        end = " (truncated?)" if e.pos >= len(text.rstrip()) or e.msg.startswith("Unterminated") else ""
        _fail(f"not valid JSON{end}: line {e.lineno} column {e.colno}: {e.msg}")
    except ValueError as e:
        _fail(f"not valid JSON: {e}")
    if not isinstance(doc, dict) or "format" not in doc:
        _fail("not an smg-design checkpoint (format tag missing)")
    if doc["format"] != FORMAT:
        _fail(f"not an smg-design checkpoint (format tag {doc['format']!r}, expected {FORMAT!r})")
    if "version" not in doc:
        _fail("version missing")
    if doc["version"] != VERSION or isinstance(doc["version"], bool):
        _fail(f"version {doc['version']!r} is not supported (this smg-design reads version {VERSION})")
    return _fields(doc, "<document>", {"format", "version", "spec", "history", "elapsed", "algorithm"})


def _spec(data) -> RunSpec:
    if not isinstance(data, dict):
        _fail("spec: expected a JSON object")
    try:
        return RunSpec.model_validate(data)
    except ValidationError as e:
        from model import describe_validation_error

        _fail(f"spec is not a valid run spec: {'; '.join(describe_validation_error(e).splitlines())}")
    except RecursionError:
        _fail("spec: nested too deeply")


def _history(data, spec: RunSpec) -> list[dict]:
    if not isinstance(data, list):
        _fail("history: expected a list of records")
    labels = {objective_column(spec, o) for o in spec.objectives}
    keys = {*_RECORD_INTS, *_RECORD_FLOATS, "best"}
    for i, rec in enumerate(data):
        _fields(rec, f"history.{i}", keys)
        for k in _RECORD_INTS:
            _int(rec[k], f"history.{i}.{k}", 0)
        _float(rec["hypervolume"], f"history.{i}.hypervolume", 0.0)
        _float(rec["elapsed_s"], f"history.{i}.elapsed_s")
        _fields(rec["best"], f"history.{i}.best", labels)
        for k, v in rec["best"].items():
            if v is not None:
                _float(v, f"history.{i}.best.{k}")
    return data


def _random_state(st) -> dict:
    _fields(st, "random_state", {"bit_generator", "state", "has_uint32", "uinteger"})
    if st["bit_generator"] != "PCG64":
        _fail(f"random_state: bit generator {st['bit_generator']!r}, expected 'PCG64'")
    _fields(st["state"], "random_state.state", {"state", "inc"})
    for k in ("state", "inc"):
        _int(st["state"][k], f"random_state.state.{k}", 0, 2**128 - 1)
    _int(st["has_uint32"], "random_state.has_uint32", 0, 1)
    _int(st["uinteger"], "random_state.uinteger", 0, 2**32 - 1)
    try:
        np.random.PCG64().state = st
    except (TypeError, ValueError) as e:
        _fail(f"random_state: {e}")
    return st


@dataclass
class Checkpoint:
    """A decoded checkpoint: the validated spec, history and elapsed time, and the
    algorithm's state (checked against the rebuilt algorithm in `restore`)."""

    spec: RunSpec
    history: list[dict]
    elapsed: float
    algorithm: dict

    def restore(self, algorithm) -> None:
        """Put the saved state into `algorithm`, a freshly set-up NSGA2 over the spec's
        problem; everything is checked before anything is changed."""
        st = self.algorithm
        initialized = _bool(st["is_initialized"], "is_initialized")
        term = _fields(st["termination"], "termination", {"perc", "force_termination"})
        perc = _float(term["perc"], "termination.perc", 0.0)
        force = _bool(term["force_termination"], "termination.force_termination")
        rng = _random_state(st["random_state"])
        n_max = algorithm.termination.n_max_gen  # the spec's generations ("n_gen" termination)
        if initialized:
            n_iter = _int(st["n_iter"], "n_iter", 2, n_max + 1, f"the spec's {n_max} generations")
            if len(self.history) != n_iter - 1:
                _fail(f"history has {len(self.history)} records for generation counter n_iter {n_iter} "
                      f"(expected {n_iter - 1})")
            done = n_iter - 1
            n_eval = _int(st["n_eval"], "n_eval", 0, _max_evaluations(algorithm, done),
                          f"{done} generation(s) of at most {algorithm.pop_size} initial and "
                          f"{algorithm.n_offsprings} offspring evaluations each")
            _check_history_counters(self.history, algorithm, n_eval, self.elapsed)
            start = _float(st["start_time"], "start_time")
            data = self._population(st["population"], algorithm, n_iter)
            _check_designs(data, algorithm.problem)
            pop = _individuals(data)
        else:
            for key in ("n_iter", "start_time", "population"):
                if st[key] is not None:
                    _fail(f"{key} given for a run that has not started")
            if self.history:
                _fail("history given for a run that has not started")
            done = 0
            n_eval = _int(st["n_eval"], "n_eval", 0, 0, "a run that has not started")
        if force and done < n_max:
            _fail(f"termination.force_termination is set in a run that is not done "
                  f"({done} of the spec's {n_max} generations)")
        expected = 1.0 if force else done / n_max  # pymoo's MaximumGenerationTermination progress
        if perc != expected:
            _fail(f"termination.perc {perc!r} does not match the counters "
                  f"({done} of {n_max} generations: {expected!r})")
        if initialized:
            algorithm.pop, algorithm.off, algorithm.n_iter = pop, None, n_iter
            algorithm.is_initialized, algorithm.start_time = True, start
        algorithm.evaluator.n_eval = n_eval
        algorithm.termination.perc, algorithm.termination.force_termination = perc, force
        algorithm.random_state.bit_generator.state = rng
        if initialized:
            algorithm._set_optimum()  # NSGA-II's optimum: the first front of the population

    @staticmethod
    def _population(data, algorithm, n_iter: int) -> dict:
        p = algorithm.problem
        where = "population"
        _fields(data, where, {"X", "F", "G", "H", "CV", "rank", "crowding", "n_gen", "n_iter", "evaluated"})
        X = _decode_array(data["X"], f"{where} X", "float64", (None, p.n_var))
        n = len(X)
        if not 1 <= n <= algorithm.pop_size:
            _fail(f"{where}: {n} individuals, expected 1 to {algorithm.pop_size} (the spec's population)")
        out = {"X": X,
               "F": _decode_array(data["F"], f"{where} F", "float64", (n, p.n_obj)),
               "G": _decode_array(data["G"], f"{where} G", "float64", (n, p.n_ieq_constr)),
               "H": _decode_array(data["H"], f"{where} H", "float64", (n, p.n_eq_constr)),
               "CV": _decode_array(data["CV"], f"{where} CV", "float64", (n, 1)),
               "rank": _decode_array(data["rank"], f"{where} rank", "int64", (n,)),
               "crowding": _decode_array(data["crowding"], f"{where} crowding", "float64", (n,)),
               "n_gen": _decode_array(data["n_gen"], f"{where} n_gen", "int64", (n,)),
               "n_iter": _decode_array(data["n_iter"], f"{where} n_iter", "int64", (n,))}
        for k in ("X", "F", "G", "H", "CV"):
            if not np.all(np.isfinite(out[k])):
                _fail(f"{where} {k} has non-finite values (row {int(np.argmin(np.isfinite(out[k]).all(axis=1)))})")
        from pymoo.core.individual import calc_cv

        cv = np.array([calc_cv(G=g, H=h) for g, h in zip(out["G"], out["H"])], dtype=float).reshape(n, 1)
        if cv.tobytes() != out["CV"].tobytes():
            _fail(f"{where} CV does not match G and H (row {int(np.argmax(cv[:, 0] != out['CV'][:, 0]))})")
        if np.any(out["rank"] < -1):
            _fail(f"{where} rank: below -1 (-1 marks an individual that was not ranked)")
        ranked = out["rank"] >= 0
        if np.any(np.isnan(out["crowding"][ranked])) or np.any(out["crowding"][ranked] < 0):
            _fail(f"{where} crowding: NaN or negative crowding distance")
        for k in ("n_gen", "n_iter"):
            if np.any(out[k] < 1) or np.any(out[k] >= n_iter):
                _fail(f"{where} {k}: generation of an individual outside [1, {n_iter - 1}]")
        ev = data["evaluated"]
        if not (isinstance(ev, list) and len(ev) == n and all(
                isinstance(e, list) and all(isinstance(s, str) and s in _EVALUATED for s in e) for e in ev)):
            _fail(f"{where} evaluated: expected {n} lists of the evaluated values ({', '.join(sorted(_EVALUATED))})")
        out["evaluated"] = ev
        return out


def _max_evaluations(algorithm, generations: int) -> int:
    """The most evaluations `generations` generations can count: the initial population
    (at most pop_size after duplicate elimination), then at most n_offsprings per generation."""
    return algorithm.pop_size + algorithm.n_offsprings * (generations - 1)


def _check_history_counters(history: list[dict], algorithm, n_eval: int, elapsed: float) -> None:
    """Records numbered 1, 2, … with non-decreasing evaluation counts within what each
    generation can count, the last one's equal to n_eval; feasible and non-dominated
    counts within the population; elapsed times non-decreasing, at most the run's."""
    prev = 0
    for i, rec in enumerate(history):
        _float(rec["elapsed_s"], f"history.{i}.elapsed_s", history[i - 1]["elapsed_s"] if i else 0.0, elapsed,
               "the run's elapsed time")
        if rec["generation"] != i + 1:
            _fail(f"history.{i}.generation is {rec['generation']}, expected {i + 1}")
        _int(rec["evaluations"], f"history.{i}.evaluations", prev, _max_evaluations(algorithm, i + 1),
             f"generation {i + 1}: at least the previous record's, at most what {i + 1} generation(s) count")
        prev = rec["evaluations"]
        _int(rec["feasible"], f"history.{i}.feasible", 0, algorithm.pop_size, "the population")
        _int(rec["non_dominated"], f"history.{i}.non_dominated", 0, rec["feasible"], "the feasible designs")
    if history and history[-1]["evaluations"] != n_eval:
        _fail(f"n_eval {n_eval} differs from the last history record's {history[-1]['evaluations']} evaluations")


def _check_designs(pop: dict, problem) -> None:
    """Every X within the problem's bounds, whole integer and choice variables, and the
    stored F and G those of the designs (re-evaluated with the rebuilt problem)."""
    X, names = pop["X"], problem.space.names
    xl, xu = np.asarray(problem.xl, dtype=float), np.asarray(problem.xu, dtype=float)
    tol = _TOLERANCE * np.maximum(1.0, np.maximum(np.abs(xl), np.abs(xu)))
    outside = (X < xl - tol) | (X > xu + tol)
    if outside.any():
        i, j = np.argwhere(outside)[0]
        _fail(f"individual {i} has {names[j]} = {float(X[i, j])!r} outside its bounds "
              f"[{float(xl[j])!r}, {float(xu[j])!r}]")
    fractional = (X != np.rint(X)) & np.asarray(problem.space.integer, dtype=bool)
    if fractional.any():
        i, j = np.argwhere(fractional)[0]
        _fail(f"individual {i} has {names[j]} = {float(X[i, j])!r}, not a whole number "
              f"(an integer or choice variable)")
    ev = problem.evaluate_population(X)
    for key, what in (("F", "objective"), ("G", "constraint")):
        stored, evaluated = pop[key], np.asarray(getattr(ev, key), dtype=float).reshape(pop[key].shape)
        scale = np.maximum(1.0, np.maximum(np.abs(stored), np.abs(evaluated)))
        wrong = ~(np.abs(stored - evaluated) <= _EVALUATION_TOLERANCE * scale)
        if wrong.any():
            i, j = np.argwhere(wrong)[0]
            _fail(f"the stored {what} values do not match the designs ({key}[{i}, {j}] stored "
                  f"{float(stored[i, j])!r}, evaluated {float(evaluated[i, j])!r})")


def _individuals(pop: dict):
    """The pymoo Population of the checked arrays (one Individual per row)."""
    from pymoo.core.individual import Individual
    from pymoo.core.population import Population

    inds = []
    for i in range(len(pop["X"])):
        ind = Individual()
        ind.X, ind.F, ind.G, ind.H = (pop[k][i].copy() for k in ("X", "F", "G", "H"))
        ind.CV = pop["CV"][i].copy()
        ind.evaluated = set(pop["evaluated"][i])
        ind.data = {"n_gen": int(pop["n_gen"][i]), "n_iter": int(pop["n_iter"][i])}
        if pop["rank"][i] >= 0:
            ind.data["rank"], ind.data["crowding"] = int(pop["rank"][i]), np.float64(pop["crowding"][i])
        inds.append(ind)
    return Population(inds)


def decode(data: bytes) -> Checkpoint:
    """Parse and check a checkpoint (the population is checked against the spec's problem
    by `Checkpoint.restore`)."""
    doc = _document(data)
    spec = _spec(doc["spec"])
    history = _history(doc["history"], spec)
    elapsed = _float(doc["elapsed"], "elapsed", 0.0, _MAX_ELAPSED, "ten years")
    st = _fields(doc["algorithm"], "algorithm", {"is_initialized", "n_iter", "n_eval", "start_time", "termination",
                                                 "random_state", "population"})
    return Checkpoint(spec, history, elapsed, st)
