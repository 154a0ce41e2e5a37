"""The typed API: request bodies and answers are pydantic models in the OpenAPI schema, a
run body still takes presets and partial specs as `resolve_spec` does, field errors name
the field, one status enum everywhere, and the service's processes carry readable titles."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError
from service_helpers import TINY, children, served, wait_until

from app.api import Settings, create_app
from app.storage import STATUSES, RunStatus, open_store
from app.worker import work_once
from model import describe_validation_error
from optimizer import PRESETS as RUN_PRESETS
from optimizer import RunSpec, resolve_spec


@pytest.fixture
def service(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    return TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url), store)), store


def _component(schema: dict, ref: str) -> dict:
    assert ref.startswith("#/components/schemas/"), ref
    return schema["components"]["schemas"][ref.rsplit("/", 1)[1]]


def _error(r, status: int) -> dict:
    assert r.status_code == status, (r.status_code, r.text[:500])
    body = r.json()
    assert set(body) == {"error"} and set(body["error"]) == {"message", "field"}, body
    return body["error"]


# -- the schema ---------------------------------------------------------------------------
def test_the_run_body_in_the_schema_is_the_run_spec_with_its_preset(service):
    client, _ = service
    schema = client.get("/openapi.json").json()
    body = schema["paths"]["/runs"]["post"]["requestBody"]
    run = _component(schema, body["content"]["application/json"]["schema"]["$ref"])
    assert set(run["properties"]) == set(RunSpec.model_fields) | {"preset"}
    assert {"preset", "name", "base_design", "design_space", "objectives", "constraints", "algorithm",
            "evaluation", "checkpoint_every", "hypervolume_reference"} <= set(run["properties"])
    assert not run.get("required")  # every field may be left to the preset or the defaults
    assert run["additionalProperties"] is False
    assert set(run["properties"]["preset"]["anyOf"][0]["enum"]) == set(RUN_PRESETS) >= {"thesis", "constructions"}
    algorithm = _component(schema, run["properties"]["algorithm"]["$ref"])
    assert {"population", "generations", "seed"} <= set(algorithm["properties"])
    assert algorithm["properties"]["population"]["minimum"] == 4
    evaluate = schema["paths"]["/evaluate"]["post"]["requestBody"]["content"]["application/json"]["schema"]
    assert {"design", "preset", "poses", "cycle"} <= set(_component(schema, evaluate["$ref"])["properties"])


def test_every_route_declares_a_typed_answer_and_its_errors(service):
    client, _ = service
    schema = client.get("/openapi.json").json()
    operations = [(p, m, op) for p, ops in schema["paths"].items() for m, op in ops.items()]
    assert len(operations) >= 12
    assert "HTTPValidationError" not in schema["components"]["schemas"]  # FastAPI's 422 shape is not ours
    for path, method, op in operations:
        ok = {s: r for s, r in op["responses"].items() if s in ("200", "201", "204")}
        assert len(ok) == 1, (method, path, op["responses"])
        ((status, answer),) = ok.items()
        if status == "204":
            assert not answer.get("content"), (method, path)
            continue
        content = answer["content"]
        for media, body in content.items():
            if media == "application/json":
                model = _component(schema, body["schema"]["$ref"])
                assert model.get("type") == "object" and model["properties"], (method, path, model)
            else:  # a PNG, a CSV, an event stream
                assert body["schema"]["type"] == "string", (method, path, media)
        errors = {s: r for s, r in op["responses"].items() if s[0] in "45"}
        assert {"400", "500"} <= set(errors), (method, path)
        for s, r in errors.items():
            assert r["content"]["application/json"]["schema"]["$ref"].endswith("/ErrorResponse"), (method, path, s)
    events = schema["paths"]["/runs/{run_id}/events"]["get"]["responses"]["200"]
    assert "text/event-stream" in events["content"] and "RunView" in events["description"]
    statuses = schema["paths"]["/runs"]["get"]["parameters"][0]["schema"]["anyOf"][0]
    assert _component(schema, statuses["$ref"])["enum"] == list(STATUSES)


# -- what a run body accepts --------------------------------------------------------------
@pytest.mark.parametrize("body", [
    {"preset": "thesis"},
    {"preset": "thesis", "algorithm": {"generations": 5}},
    {"preset": "constructions", "algorithm": {"population": 8, "generations": 2}, "hypervolume_reference": [1, 1, 1]},
    {"algorithm": {"population": 8, "generations": 2}},
    {"preset": None, "name": "n", "base_design": "reference", "evaluation": {"samples": 8}},
])
def test_presets_and_partial_specs_create_the_runs_resolve_spec_makes(service, body):
    client, store = service
    r = client.post("/runs", json=body)
    assert r.status_code == 201, r.text
    created = r.json()
    assert created["status"] == "queued" and created["url"] == f"/runs/{created['id']}"
    assert store.spec(created["id"]) == resolve_spec(body).model_dump(mode="json")
    assert client.get(created["url"]).json()["generations"] == resolve_spec(body).algorithm.generations


def test_a_field_outside_the_spec_is_refused_as_resolve_spec_refuses_it(service):
    """`generations` belongs in `algorithm`; at the top level it is unknown, as before."""
    client, store = service
    with pytest.raises(ValidationError) as e:
        resolve_spec({"preset": "thesis", "generations": 5})
    err = _error(client.post("/runs", json={"preset": "thesis", "generations": 5}), 422)
    assert err == {"message": describe_validation_error(e.value).splitlines()[0], "field": "generations"}
    assert store.count(RunStatus.QUEUED) == 0


@pytest.mark.parametrize("patch, field", [
    ({"algorithm": {"population": "40"}}, "algorithm.population"),
    ({"algorithm": {"population": 40.0}}, "algorithm.population"),
    ({"name": 5}, "name"),
    ({"checkpoint_every": 1.5}, "checkpoint_every"),
    ({"objectives": [{"name": "kappa_t", "mode": 3}]}, "objectives.0.mode"),
    ({"constraints": {"cycle_reachable": "yes"}}, "constraints.cycle_reachable"),
    ({"preset": 3}, "preset"),
])
def test_a_wrong_field_type_is_a_422_naming_the_field_in_the_specs_own_words(service, patch, field):
    client, store = service
    body = {**TINY, **patch}
    err = _error(client.post("/runs", json=body), 422)
    assert err["field"] == field, err
    if "preset" not in patch:  # the same line as the spec's own validation gives (and gave the API before)
        with pytest.raises(ValidationError) as e:
            resolve_spec(body)
        assert err["message"] == describe_validation_error(e.value).splitlines()[0]
    assert store.count(RunStatus.QUEUED) == 0


def test_a_wrong_field_type_in_an_evaluation_names_the_field(service):
    """(An evaluation's fields convert as they always did: "0" is a number there, "yes" true.)"""
    client, _ = service
    assert _error(client.post("/evaluate", json={"preset": "reference", "lumped": [1]}), 422)["field"] == "lumped"
    assert _error(client.post("/evaluate", json={"cycle": "many"}), 422)["field"] == "cycle"
    assert _error(client.post("/evaluate", json={"poses": [[0.3, "x", 0.991, 0]]}), 422)["field"] == "poses.0.1"


def test_bodies_that_are_no_json_are_refused_after_the_security_checks(tmp_path):
    """The safe parser still reads every body (NaN, depth, NUL); the forgery and token checks
    answer before it, as they did when the route read its body itself."""
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    client = TestClient(base_url="http://127.0.0.1", app=create_app(Settings(db_url=url, token="s3cret")))
    nan = b'{"preset": "thesis", "hypervolume_reference": [NaN, 0]}'
    json_ = {"content-type": "application/json"}
    token = {"authorization": "Bearer s3cret"}
    _error(client.post("/runs", content=nan, headers={**json_, **token, "origin": "http://evil.example"}), 403)
    _error(client.post("/runs", content=nan, headers={"content-type": "text/plain", **token}), 415)
    _error(client.post("/runs", content=nan, headers=json_), 401)
    assert "not a JSON number" in _error(client.post("/runs", content=nan, headers={**json_, **token}), 422)["message"]
    _error(client.post("/evaluate", content=nan, headers={**json_, "origin": "http://evil.example"}), 403)
    assert "not a JSON number" in _error(client.post("/evaluate", content=nan, headers=json_), 422)["message"]
    deep = b'{"preset": "thesis", "name": ' + b"[" * 100 + b"]" * 100 + b"}"
    assert "64 levels" in _error(client.post("/runs", content=deep, headers={**json_, **token}), 422)["message"]
    assert "JSON body" in _error(client.post("/runs", content=b"", headers={**json_, **token}), 422)["message"]


# -- the answers ----------------------------------------------------------------------------
def test_answers_match_their_models(service):
    client, store = service
    run_id = client.post("/runs", json=TINY).json()["id"]
    assert work_once(store, "w", 10.0) == RunStatus.SUCCEEDED
    schema = client.get("/openapi.json").json()["components"]["schemas"]
    view = client.get(f"/runs/{run_id}").json()
    assert set(view) == set(schema["RunView"]["properties"]) and view["status"] == "succeeded"
    listed = client.get("/runs?status=succeeded").json()
    assert listed["total"] == 1 and listed["runs"] == [view]
    front = client.get(f"/runs/{run_id}/front").json()
    assert set(front) == set(schema["FrontPage"]["properties"]) and front["front"]
    assert front["front"] == store.front(run_id)  # the rows as stored, numbers not rewritten
    history = client.get(f"/runs/{run_id}/history").json()
    assert history["history"] == store.history(run_id)  # no key added or dropped
    assert set(client.get("/presets").json()) == set(schema["PresetList"]["properties"])
    assert client.get("/health").json() == {"status": "ok", "queued": 0, "running": 0}
    smg = client.post("/evaluate", json={"preset": "reference", "frequencies": False}).json()
    assert set(smg) == {"design", "results"}  # no `robot` for the SMG, as before
    assert set(smg["results"][0]) == {"pose", "reachable", "reason", "K", "kappa_t", "kappa_r", "frequencies_hz"}


# -- one status enum ----------------------------------------------------------------------
def test_one_status_enum_for_store_api_and_workers(service):
    client, store = service
    assert [s.value for s in RunStatus] == ["queued", "running", "succeeded", "failed", "cancelled"]
    assert all(isinstance(s, str) for s in RunStatus)  # a StrEnum: the stored and sent words are unchanged
    run_id = client.post("/runs", json=TINY).json()["id"]
    info = store.get_run(run_id)
    assert info.status is RunStatus.QUEUED and not info.status.terminal
    assert client.get(f"/runs?status={RunStatus.QUEUED}").json()["total"] == 1
    _error(client.get("/runs?status=done"), 422)
    assert client.post(f"/runs/{run_id}/cancel", json={}).json()["status"] == RunStatus.CANCELLED
    assert store.get_run(run_id).status is RunStatus.CANCELLED and RunStatus.CANCELLED.terminal
    with store.engine.connect() as c:  # stored as the plain word
        from sqlalchemy import text

        assert c.execute(text("SELECT status FROM runs")).scalar() == "cancelled"


# -- process titles -----------------------------------------------------------------------
def _cmdline(pid: int) -> bytes:
    with open(f"/proc/{pid}/cmdline", "rb") as f:
        return f.read().rstrip(b"\0")


def _comm(pid: int) -> str:
    with open(f"/proc/{pid}/comm") as f:
        return f.read().strip()


def test_the_server_and_its_workers_carry_readable_titles(tmp_path):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    with served(url, 2, tmp_path) as (base, proc):
        assert _cmdline(proc.pid).startswith(b"smg serve 127.0.0.1:") and _comm(proc.pid) == "smg serve"

        def workers():
            found = [c for c in children(proc.pid) if _cmdline(c).startswith(b"smg worker ")]
            return found if len(found) == 2 else None

        pids = wait_until(workers, 60, what="two titled workers")
        assert all(_comm(p) == "smg worker" for p in pids)
        import urllib.request

        req = urllib.request.Request(base + "/runs", data=json.dumps(TINY).encode(), method="POST",
                                     headers={"content-type": "application/json"})
        with urllib.request.urlopen(req, timeout=30) as r:
            run_id = json.load(r)["id"]

        def finished():
            with urllib.request.urlopen(f"{base}/runs/{run_id}", timeout=30) as r:
                info = json.load(r)
            return info if info["status"] == "succeeded" else None

        info = wait_until(finished, 120, what="the run")
        # the title names the worker id the run records: a run leads to its process
        assert f"smg worker {info['worker']}".encode() in [_cmdline(p) for p in pids]
