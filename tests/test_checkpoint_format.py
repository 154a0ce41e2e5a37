"""The checkpoint format: data only (JSON), an exact resume, and every bad checkpoint refused
with a CheckpointError naming the problem, without running anything."""

import base64
import copy
import json
import pickle
import re

import numpy as np
import pytest

from optimizer import CheckpointError, OptimizationRun, resolve_spec

THESIS = {"preset": "thesis", "algorithm": {"population": 12, "generations": 6, "seed": 5}}
MIXED = {"preset": "constructions", "algorithm": {"population": 10, "generations": 4, "seed": 2}}
PARTLY_INFEASIBLE = {"preset": "thesis", "constraints": {"frequency_min_hz": 30.0},
                     "algorithm": {"population": 12, "generations": 6, "seed": 2}}


def _steps(spec, n):
    run = OptimizationRun(spec)
    for _ in range(n):
        run.step()
    return run


def _without_times(doc):
    """A decoded checkpoint without its wall-clock values (start time, elapsed seconds)."""
    doc = copy.deepcopy(doc)
    doc["elapsed"] = doc["algorithm"]["start_time"] = None
    for rec in doc["history"]:
        rec["elapsed_s"] = None
    return doc


@pytest.mark.parametrize("data,cut", [(THESIS, 3), (THESIS, 0), (THESIS, 6), (MIXED, 2), (PARTLY_INFEASIBLE, 3)],
                         ids=["thesis", "thesis-not-started", "thesis-finished", "constructions", "partly-infeasible"])
def test_resumed_run_continues_bit_for_bit(data, cut):
    """Stopped after `cut` generations and resumed from its checkpoint, a run ends with the
    uninterrupted run's front, history and final state, bit for bit."""
    spec = resolve_spec(data)
    straight = OptimizationRun(spec)
    res = straight.run()
    first = _steps(spec, cut)
    if data is PARTLY_INFEASIBLE:  # infeasible survivors carry no rank: that must survive too
        assert any(ind.data.get("rank") is None for ind in first.algorithm.pop)
        assert any(ind.data.get("rank") is not None for ind in first.algorithm.pop)
    resumed = OptimizationRun.from_state(first.state())
    assert resumed.history == first.history  # the saved part exactly, elapsed times included
    assert resumed.done == first.done and resumed.generation == cut
    again = resumed.run()
    assert again.X.tobytes() == res.X.tobytes() and again.F.tobytes() == res.F.tobytes()
    assert [{k: v for k, v in h.items() if k != "elapsed_s"} for h in again.history] == \
           [{k: v for k, v in h.items() if k != "elapsed_s"} for h in res.history]
    assert _without_times(json.loads(resumed.state())) == _without_times(json.loads(straight.state()))


def _same_individual(a, b):
    da, db = a.__dict__, b.__dict__
    assert set(da) == set(db)
    for k, va in da.items():
        vb = db[k]
        if isinstance(va, np.ndarray):
            assert (va.dtype, va.shape, va.tobytes()) == (vb.dtype, vb.shape, vb.tobytes()), k
        elif k == "data":  # rank, crowding, n_gen, n_iter: the same keys, types and values
            assert [(x, type(v), v) for x, v in va.items()] == [(x, type(v), v) for x, v in vb.items()]
        elif k != "config":  # the evaluated set
            assert va == vb, k


@pytest.mark.parametrize("data,cut", [(PARTLY_INFEASIBLE, 3), (MIXED, 2)], ids=["partly-infeasible", "constructions"])
def test_restored_state_equals_the_saved_state(data, cut):
    """Every individual's attributes and the algorithm's counters, termination and random
    generator come back as they were (also those the next generations overwrite)."""
    first = _steps(resolve_spec(data), cut)
    again = OptimizationRun.from_state(first.state())
    a, b = first.algorithm, again.algorithm
    assert len(a.pop) == len(b.pop)
    for x, y in zip(a.pop, b.pop):
        _same_individual(x, y)
    assert [a.pop.tolist().index(i) for i in a.opt] == [b.pop.tolist().index(i) for i in b.opt]
    assert (a.n_iter, a.evaluator.n_eval, a.is_initialized, a.start_time) == \
           (b.n_iter, b.evaluator.n_eval, b.is_initialized, b.start_time)
    ta, tb = a.termination, b.termination
    assert (ta.perc, ta.force_termination) == (tb.perc, tb.force_termination)
    assert a.random_state.bit_generator.state == b.random_state.bit_generator.state
    assert (again.history, again.elapsed) == (first.history, first.elapsed)
    assert again.state() == first.state()


def test_checkpoint_is_json_without_pickle():
    data = _steps(resolve_spec(THESIS), 2).state()
    assert isinstance(data, bytes) and data.isascii()  # text only: no binary pickle (PROTO is 0x80)
    doc = json.loads(data.decode("utf-8"))
    assert doc["format"] == "smg-design/checkpoint" and doc["version"] == 1
    assert set(doc) == {"format", "version", "spec", "history", "elapsed", "algorithm"}
    x = doc["algorithm"]["population"]["X"]
    assert x["dtype"] == "float64" and x["shape"] == [12, 5]
    with pytest.raises(pickle.UnpicklingError):
        pickle.loads(data)  # noqa: S301 - shows it is not a pickle


class _Plant:
    """A pickle whose loading creates a file."""

    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (open, (self.path, "w"))


@pytest.mark.parametrize("protocol", [pickle.HIGHEST_PROTOCOL, 0])
def test_a_pickle_is_refused_without_running_it(tmp_path, protocol):
    payload = pickle.dumps({"algorithm": _Plant(str(tmp_path / "marker"))}, protocol=protocol)
    pickle.loads(pickle.dumps(_Plant(str(tmp_path / "proof")), protocol=protocol)).close()  # noqa: S301
    assert (tmp_path / "proof").exists()  # the payload would run
    with pytest.raises(CheckpointError, match="pickle" if protocol else "not valid JSON") as e:
        OptimizationRun.from_state(payload)
    assert str(e.value).startswith("checkpoint: ")
    assert not (tmp_path / "marker").exists()


@pytest.fixture(scope="module")
def good():
    return _steps(resolve_spec(THESIS), 2).state()


def _array(a):
    a = np.ascontiguousarray(a, dtype="<f8")
    return {"dtype": "float64", "shape": list(a.shape), "data": base64.b64encode(a.tobytes()).decode()}


def _tamper(data, change):
    doc = json.loads(data)
    change(doc)
    return json.dumps(doc).encode()


def _set(doc, key, fn):
    x = doc["algorithm"]["population"][key]
    a = np.frombuffer(base64.b64decode(x["data"]), "<f8").reshape(x["shape"]).copy()
    doc["algorithm"]["population"][key] = _array(fn(a))


def _set_x(doc, fn):
    _set(doc, "X", fn)


def _nan(a):
    a[3, 1] = np.nan
    return a


def _inf(a):
    a[0, 0] = np.inf
    return a


BAD = {
    "truncated": (lambda d: d[: len(d) // 2], r"not valid JSON \(truncated\?\)"),
    "empty": (lambda d: b"", "not valid JSON"),
    "not UTF-8": (lambda d: b"\xff\xfe" + d, "not UTF-8"),
    "not JSON": (lambda d: b"hello", "not valid JSON"),
    "nested too deeply": (lambda d: b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    "NaN literal": (lambda d: d.replace(b'"elapsed":', b'"elapsed":NaN,"x":', 1), "NaN is not valid JSON"),
    "a list": (lambda d: b"[1, 2]", r"format tag missing"),
    "format tag missing": (lambda d: _tamper(d, lambda doc: doc.pop("format")), r"format tag missing"),
    "another format": (lambda d: _tamper(d, lambda doc: doc.update(format="x")), r"format tag 'x'"),
    "wrong version": (lambda d: _tamper(d, lambda doc: doc.update(version=2)), "version 2 is not supported"),
    "unknown field": (lambda d: _tamper(d, lambda doc: doc.update(extra=1)), "unknown field"),
    "duplicate key": (lambda d: d.replace(b'"version":1', b'"version":1,"version":1', 1), "repeats the key"),
    "invalid spec": (lambda d: _tamper(d, lambda doc: doc["spec"]["algorithm"].update(population=2)),
                     "spec is not a valid run spec: algorithm.population"),
    "wrong shape": (lambda d: _tamper(d, lambda doc: _set_x(doc, lambda a: a[:3, :4])),
                    r"population X has shape \(3, 4\), expected \(n, 5\)"),
    "spec of another design space": (
        lambda d: _tamper(d, lambda doc: doc["spec"]["design_space"].update(kind="thesis+constructions")),
        r"population X has shape \(12, 5\), expected \(n, 29\)"),
    "more individuals than the population": (lambda d: _tamper(d, lambda doc: _set_x(doc, lambda a: np.vstack([a, a]))),
                                             "24 individuals, expected 1 to 12"),
    "NaN in X": (lambda d: _tamper(d, lambda doc: _set_x(doc, _nan)), r"population X has non-finite values \(row 3\)"),
    "infinity in X": (lambda d: _tamper(d, lambda doc: _set_x(doc, _inf)), "population X has non-finite values"),
    "CV not matching G": (lambda d: _tamper(d, lambda doc: doc["algorithm"]["population"].update(
        CV=_array(np.full((12, 1), 0.5)))), r"population CV does not match G and H \(row 0\)"),
    "X of integers": (lambda d: _tamper(d, lambda doc: doc["algorithm"]["population"]["X"].update(dtype="int64")),
                      "population X has dtype 'int64', expected 'float64'"),
    "short data": (lambda d: _tamper(d, lambda doc: doc["algorithm"]["population"]["F"].update(data="AAAA")),
                   r"population F: 3 bytes of data for shape \(12, 2\), expected 192"),
    "bad base64": (lambda d: _tamper(d, lambda doc: doc["algorithm"]["population"]["F"].update(data="!!")),
                   "population F: data is not valid base64"),
    "other random generator": (
        lambda d: _tamper(d, lambda doc: doc["algorithm"]["random_state"].update(bit_generator="MT19937")),
        "random_state: bit generator 'MT19937'"),
    "random state out of range": (
        lambda d: _tamper(d, lambda doc: doc["algorithm"]["random_state"]["state"].update(inc=-1)),
        r"random_state.state.inc: -1 out of range"),
    "history of the wrong length": (lambda d: _tamper(d, lambda doc: doc["history"].pop()),
                                    "history has 1 records for generation counter n_iter 3"),
    "history record without a field": (lambda d: _tamper(d, lambda doc: doc["history"][0].pop("hypervolume")),
                                       "history.0: hypervolume missing"),
    "negative evaluations": (lambda d: _tamper(d, lambda doc: doc["algorithm"].update(n_eval=-5)),
                             r"n_eval: -5 out of range"),
    "elapsed a string": (lambda d: _tamper(d, lambda doc: doc.update(elapsed="soon")),
                         "elapsed: expected a finite number, got 'soon'"),
    "huge float literal": (lambda d: _tamper(d, lambda doc: doc.update(elapsed=0.5)).replace(b'"elapsed": 0.5',
                                                                                             b'"elapsed": 1e999'),
                           "elapsed: expected a finite number, got inf"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_checkpoints_are_refused_naming_the_problem(good, case):
    change, message = BAD[case]
    with pytest.raises(CheckpointError, match=message) as e:
        OptimizationRun.from_state(change(good))
    assert isinstance(e.value, ValueError) and str(e.value).startswith("checkpoint: ")
    assert len(str(e.value).splitlines()) == 1


def test_not_bytes_is_refused():
    with pytest.raises(CheckpointError, match="expected bytes, got str"):
        OptimizationRun.from_state("{}")


def test_a_not_started_checkpoint_with_progress_is_refused(good):
    fresh = OptimizationRun(resolve_spec(THESIS)).state()
    record = json.loads(good)["history"][0]
    for change, message in ((lambda doc: doc["algorithm"].update(n_iter=3), "n_iter given for a run that has not"),
                            (lambda doc: doc.update(history=[record]), "history given for a run that has not")):
        with pytest.raises(CheckpointError, match=message):
            OptimizationRun.from_state(_tamper(fresh, change))


# -- meaning, not only structure: forged values that a resume would otherwise accept -----

def _put(i, j, value):
    def change(a):
        a[i, j] = value
        return a
    return change


def _swap_rows(a):
    a[[2, 5]] = a[[5, 2]]
    return a


def _record(i, **values):
    return lambda doc: doc["history"][i].update(values)


def _termination(**values):
    return lambda doc: doc["algorithm"]["termination"].update(values)


FORGED = {  # the `good` checkpoint: THESIS (population 12, 6 generations) after 2 generations
    "l0 far outside its bounds": (lambda doc: _set_x(doc, _put(3, 0, 50.0)),
                                  r"individual 3 has l0 = 50\.0 outside its bounds \[0\.5, 0\.7\]"),
    "X just below its bound": (lambda doc: _set_x(doc, _put(1, 3, 0.01 - 1e-9)),
                               r"individual 1 has w_II = 0\.009999999 outside its bounds \[0\.01, 0\.1\]"),
    "designs swapped (in bounds)": (lambda doc: _set_x(doc, _swap_rows),
                                    r"the stored objective values do not match the designs \(F\[2, 0\] stored "),
    "forged F": (lambda doc: _set(doc, "F", _put(2, 0, -1e6)),
                 r"the stored objective values do not match the designs \(F\[2, 0\] stored -1000000\.0, "
                 r"evaluated -\d"),
    "F off by 1e-9 relative": (lambda doc: _set(doc, "F", lambda a: a * (1 + 1e-9)),
                               r"the stored objective values do not match the designs \(F\[0, 0\]"),
    "forged G (CV unchanged)": (lambda doc: _set(doc, "G", _put(0, 0, -0.5)),
                                r"the stored constraint values do not match the designs "
                                r"\(G\[0, 0\] stored -0\.5, evaluated 0\.0\)"),
    "perc forged": (_termination(perc=1.0), r"termination\.perc 1\.0 does not match the counters "
                                            r"\(2 of 6 generations: 0\.3333333333333333\)"),
    "perc forged low": (_termination(perc=0.0), r"termination\.perc 0\.0 does not match the counters"),
    "force_termination forged": (_termination(force_termination=True),
                                 r"termination\.force_termination is set in a run that is not done "
                                 r"\(2 of the spec's 6 generations\)"),
    "n_eval 2**70": (lambda doc: doc["algorithm"].update(n_eval=2**70),
                     r"n_eval: 1180591620717411303424 out of range \[0, 24\] \(2 generation\(s\) of at most 12 "
                     r"initial and 12 offspring evaluations each\)"),
    "n_eval above what 2 generations count": (lambda doc: doc["algorithm"].update(n_eval=25),
                                              r"n_eval: 25 out of range \[0, 24\]"),
    "n_eval not the history's": (lambda doc: doc["algorithm"].update(n_eval=23),
                                 r"n_eval 23 differs from the last history record's 24 evaluations"),
    "history evaluations beyond the first generation's": (_record(0, evaluations=13),
                                                          r"history\.0\.evaluations: 13 out of range \[0, 12\]"),
    "history evaluations decreasing": (_record(1, evaluations=11),
                                       r"history\.1\.evaluations: 11 out of range \[12, 24\]"),
    "history renumbered": (_record(0, generation=5), r"history\.0\.generation is 5, expected 1"),
    "history feasible beyond the population": (_record(1, feasible=13),
                                               r"history\.1\.feasible: 13 out of range \[0, 12\]"),
    "history non-dominated beyond the feasible": (_record(0, non_dominated=11),
                                                  r"history\.0\.non_dominated: 11 out of range \[0, 10\]"),
    "history negative hypervolume": (_record(0, hypervolume=-1.0), r"history\.0\.hypervolume: -1\.0 below 0"),
    "history longer than the counter": (lambda doc: doc["history"].append(doc["history"][-1]),
                                        "history has 3 records for generation counter n_iter 3"),
    "n_iter beyond the spec's generations": (lambda doc: doc["algorithm"].update(n_iter=99),
                                             r"n_iter: 99 out of range \[2, 7\] \(the spec's 6 generations\)"),
    "elapsed beyond ten years": (lambda doc: doc.update(elapsed=1e12),
                                 r"elapsed: 1000000000000\.0 above 315576000\.0 \(ten years\)"),
    "negative elapsed": (lambda doc: doc.update(elapsed=-1.0), r"elapsed: -1\.0 below 0"),
    "record time beyond the run's": (lambda doc: doc.update(elapsed=doc["history"][0]["elapsed_s"] / 2),
                                     r"history\.0\.elapsed_s: [\d.e-]+ above [\d.e-]+ \(the run's elapsed time\)"),
    "record times decreasing": (lambda doc: doc["history"][1].update(elapsed_s=doc["history"][0]["elapsed_s"] / 2),
                                r"history\.1\.elapsed_s: [\d.e-]+ below [\d.e-]+"),
    "negative record time": (_record(0, elapsed_s=-1.0), r"history\.0\.elapsed_s: -1\.0 below 0"),
}


@pytest.mark.parametrize("case", sorted(FORGED))
def test_forged_checkpoints_are_refused_naming_the_problem(good, case):
    """Well-formed checkpoints whose values do not belong together (designs out of bounds,
    objectives or constraints not those of the designs, counters that disagree) are refused."""
    change, message = FORGED[case]
    with pytest.raises(CheckpointError, match=message) as e:
        OptimizationRun.from_state(_tamper(good, change))
    assert str(e.value).startswith("checkpoint: ") and len(str(e.value).splitlines()) == 1


def test_a_non_integer_choice_variable_is_refused():
    run = _steps(resolve_spec(MIXED), 1)
    space = run.problem.space
    j = int(np.flatnonzero(space.integer)[0])
    assert space.names[j] == "proximal.kind"
    value = float(run.algorithm.pop.get("X")[4, j])
    forged = value + 0.5 if value + 0.5 <= space.xu[j] else value - 0.5
    message = rf"individual 4 has proximal\.kind = {re.escape(repr(forged))}, not a whole number \(an integer or choice"
    with pytest.raises(CheckpointError, match=message):
        OptimizationRun.from_state(_tamper(run.state(), lambda doc: _set_x(doc, _put(4, j, forged))))
    OptimizationRun.from_state(run.state())  # the honest one resumes


def test_a_last_bit_difference_is_accepted_and_the_stored_values_kept(good):
    """F and G are compared to 1e-12 relative (another CPU or numpy build may differ in the
    last bits); the stored values are restored, not the re-evaluated ones."""
    off = _tamper(good, lambda doc: _set(doc, "F", lambda a: np.nextafter(a, np.inf)))
    run = OptimizationRun.from_state(off)
    F = np.frombuffer(base64.b64decode(json.loads(off)["algorithm"]["population"]["F"]["data"]), "<f8")
    assert run.algorithm.pop.get("F").tobytes() == F.tobytes()
    assert run.algorithm.pop.get("F").tobytes() != OptimizationRun.from_state(good).algorithm.pop.get("F").tobytes()


def test_a_finished_run_may_be_force_terminated():
    done = _steps(resolve_spec(THESIS), 6).state()
    run = OptimizationRun.from_state(_tamper(done, _termination(force_termination=True)))
    assert run.done and run.algorithm.termination.perc == 1.0


def test_a_not_started_checkpoint_with_counters_is_refused():
    fresh = OptimizationRun(resolve_spec(THESIS)).state()
    for change, message in (
            (lambda doc: doc["algorithm"].update(n_eval=5), r"n_eval: 5 out of range \[0, 0\] \(a run that has not"),
            (_termination(perc=0.5), r"termination\.perc 0\.5 does not match the counters \(0 of 6 generations"),
            (_termination(force_termination=True), r"force_termination is set in a run that is not done \(0 of")):
        with pytest.raises(CheckpointError, match=message):
            OptimizationRun.from_state(_tamper(fresh, change))
