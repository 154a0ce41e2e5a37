"""Cross-site request forgery, in a real browser: a hostile page on another site cannot
make the browser create, cancel or delete a run.

The API (`smg serve`, tests/service_helpers.served) listens on one port of 127.0.0.1; an
attacker's site, a one-page `http.server` on another port reached as ``localhost`` (so
another origin and another site), is opened in headless Chromium (fixtures of
tests/conftest.py).  Its page tries what a page may do without CORS permission: no-cors
``fetch`` POSTs with the CORS-safelisted content types, a text/plain form whose body reads
as a valid run spec, a multipart form, a body-less cancel, ``navigator.sendBeacon``, and
DELETE and JSON POSTs that need a preflight.  The server's `same_origin_json` refuses
them all (403: a foreign ``Origin``), which the browser's network log shows; the store
is unchanged.  A control: the API's own page makes the same JSON POST and creates a run."""

from __future__ import annotations

import contextlib
import html
import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from urllib.parse import urlsplit

from service_helpers import TINY, wait_until

from app.storage import open_store
from optimizer import resolve_spec

# a text/plain form sends `name=value\r\n`: with these, the body is a valid run spec (named "=")
FORM_NAME = json.dumps(TINY)[:-1] + ', "name": "'
FORM_VALUE = '"}'

PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>attacker</title></head><body>
<h1>a page of another site</h1>
<iframe name="t3" id="t3" hidden></iframe>
<iframe name="t4" id="t4" hidden></iframe>
<form id="f3" method="POST" action="{api}/runs" enctype="text/plain" target="t3">
  <input type="hidden" name="{form_name}" value="{form_value}"></form>
<form id="f4" method="POST" action="{api}/runs" enctype="multipart/form-data" target="t4">
  <input type="hidden" name="spec" value="{spec_attr}"></form>
<script>
const API = {api_js}, VICTIM = {victim_js}, BODY = {body_js};
window.__results = {{}};
const note = (key, promise) => promise.then(
  r => {{ window.__results[key] = r.type + " " + r.status; }},
  e => {{ window.__results[key] = "rejected " + e.name; }});
const loaded = id => new Promise(res => document.getElementById(id).addEventListener("load", () => res(),
                                                                                     {{once: true}}));
window.addEventListener("load", () => {{
  const jobs = [
    note("1 no-cors text/plain", fetch(API + "/runs", {{method: "POST", mode: "no-cors", body: BODY}})),
    note("2 no-cors form-urlencoded", fetch(API + "/runs", {{method: "POST", mode: "no-cors", body: BODY,
      headers: {{"Content-Type": "application/x-www-form-urlencoded"}}}})),
    note("5 no-cors cancel", fetch(API + "/runs/" + VICTIM + "/cancel", {{method: "POST", mode: "no-cors"}})),
    note("6 no-cors delete", fetch(API + "/runs/" + VICTIM, {{method: "DELETE", mode: "no-cors"}})),
    note("6b cors delete", fetch(API + "/runs/" + VICTIM, {{method: "DELETE"}})),
    note("7 cors json", fetch(API + "/runs", {{method: "POST", body: BODY,
      headers: {{"Content-Type": "application/json"}}}})),
    note("8 no-cors json header", fetch(API + "/runs", {{method: "POST", mode: "no-cors", body: BODY,
      headers: {{"Content-Type": "application/json"}}}})),
  ];
  window.__results["9 beacon queued"] = navigator.sendBeacon(API + "/runs", BODY);
  for (const [form, frame] of [["f3", "t3"], ["f4", "t4"]]) {{
    jobs.push(loaded(frame).then(() => {{ window.__results[form] = "loaded"; }}));
    document.getElementById(form).submit();
  }}
  const timeout = new Promise(res => setTimeout(() => res("timeout"), 15000));
  Promise.race([Promise.all(jobs).then(() => "done"), timeout]).then(t => {{ document.title = t; }});
}});
</script></body></html>
"""


# what the attacker's page reports (window.__results): a no-cors fetch that was sent resolves with
# an opaque response; a no-cors DELETE is refused by the browser itself; a request that needs a
# preflight is not sent when the preflight fails (the server sends no CORS headers)
EXPECTED_RESULTS = {
    "1 no-cors text/plain": "opaque 0", "2 no-cors form-urlencoded": "opaque 0", "5 no-cors cancel": "opaque 0",
    "6 no-cors delete": "rejected TypeError", "6b cors delete": "rejected TypeError",
    "7 cors json": "rejected TypeError", "8 no-cors json header": "opaque 0", "9 beacon queued": True,
    "f3": "loaded", "f4": "loaded"}


@contextlib.contextmanager
def _site(page: bytes):
    """The attacker's site: `page` at `/` of a ThreadingHTTPServer in a daemon thread, reached as
    ``localhost`` (another site than 127.0.0.1); yields its URL and the paths it was asked for."""
    hits: list[str] = []

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self):  # noqa: N802 (http.server's name)
            hits.append(self.path)
            status, body = (200, page) if self.path == "/" else (404, b"")
            self.send_response(status)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://localhost:{server.server_address[1]}", hits
    finally:
        server.shutdown()
        server.server_close()
        thread.join(5)


def _network(entries: list, driver, base: str) -> list[dict]:
    """The browser's requests to `base` so far (the performance log, accumulated in `entries`):
    type, method, path, the headers it sent (None: never sent), status (None: no answer), failure."""
    entries += driver.get_log("performance")
    reqs: dict[str, dict] = {}
    for entry in entries:
        msg = json.loads(entry["message"])["message"]
        p = msg.get("params", {})
        if "requestId" not in p:
            continue
        r = reqs.setdefault(p["requestId"], {"sent": None, "status": None, "failed": None})
        if msg["method"] == "Network.requestWillBeSent":
            r.update(type=p.get("type"), method=p["request"]["method"], url=p["request"]["url"],
                     post=p["request"].get("postData"))
        elif msg["method"] == "Network.requestWillBeSentExtraInfo":
            r["sent"] = {k.lower(): v for k, v in p["headers"].items()}
        elif msg["method"] == "Network.responseReceived":
            r["status"] = p["response"]["status"]
        elif msg["method"] == "Network.loadingFailed":
            r["failed"] = p.get("corsErrorStatus", {}).get("corsError") or p.get("errorText")
    return [dict(r, path=r["url"][len(base):]) for r in reqs.values() if r.get("url", "").startswith(base + "/")]


def _answered(reqs: list[dict]) -> list[tuple]:
    return sorted((r["type"], r["method"], r["path"], r["status"]) for r in reqs if r["status"] is not None)


def test_a_foreign_page_cannot_create_cancel_or_delete_runs(chrome, tmp_path, web_server):
    from selenium.webdriver.support.ui import WebDriverWait

    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    victim = store.create_run(resolve_spec(TINY).model_dump(mode="json"), "victim", 3).id
    body = json.dumps(TINY)
    # the text/plain form's body, as the browser will frame it, is a run spec the API would accept
    form_body = FORM_NAME + "=" + FORM_VALUE + "\r\n"
    assert resolve_spec(json.loads(form_body)).name == "="
    with web_server(url, tmp_path) as base:
        assert urlsplit(base).hostname == "127.0.0.1"
        page = PAGE.format(api=base, form_name=html.escape(FORM_NAME), form_value=html.escape(FORM_VALUE),
                           spec_attr=html.escape(body), api_js=json.dumps(base), victim_js=json.dumps(victim),
                           body_js=json.dumps(body))
        driver = chrome(network_log=True)
        log: list = []
        with _site(page.encode()) as (evil, hits):
            driver.get(evil + "/")
            WebDriverWait(driver, 25).until(lambda d: d.title in ("done", "timeout"))
            assert driver.title == "done", driver.execute_script("return window.__results")
            assert driver.execute_script("return window.__results") == EXPECTED_RESULTS
            assert hits[0] == "/"
            # the browser sent them all (the beacon may still be on its way): wait for the answers
            with contextlib.suppress(TimeoutError):
                wait_until(lambda: len(_answered(_network(log, driver, base))) >= 9, 15, what="the answers")
        attacks = _network(log, driver, base)
        cancel, run_path = f"/runs/{victim}/cancel", f"/runs/{victim}"
        assert _answered(attacks) == sorted([
            ("Fetch", "POST", "/runs", 403),       # 1 text/plain
            ("Fetch", "POST", "/runs", 403),       # 2 application/x-www-form-urlencoded
            ("Fetch", "POST", "/runs", 403),       # 8 application/json dropped by no-cors: text/plain
            ("Fetch", "POST", cancel, 403),        # 5 no body, no Content-Type
            ("Ping", "POST", "/runs", 403),        # 9 sendBeacon
            ("Document", "POST", "/runs", 403),    # 3 text/plain form
            ("Document", "POST", "/runs", 403),    # 4 multipart form
            ("Other", "OPTIONS", run_path, 405),   # 6b the preflight of the DELETE
            ("Other", "OPTIONS", "/runs", 405),    # 7 the preflight of the JSON POST
        ]), attacks
        sent = [r for r in attacks if r["sent"] is not None]
        assert len(sent) == 9 and all(r["sent"]["origin"] == evil for r in sent), sent
        assert all(r["sent"]["sec-fetch-site"] == "cross-site" for r in sent), sent
        media = sorted(r["sent"].get("content-type", "").split(";")[0] for r in sent if r["method"] == "POST")
        assert media == ["", "application/x-www-form-urlencoded", "multipart/form-data", "text/plain", "text/plain",
                         "text/plain", "text/plain"]
        assert [r["post"] for r in sent if r["type"] == "Document" and r["sent"]["content-type"] == "text/plain"] \
            == [form_body]
        # the DELETE and the JSON POST were never sent: their preflights got no CORS permission
        unsent = sorted((r["method"], r["path"], r["failed"]) for r in attacks if r["method"] in ("DELETE", "POST")
                        and r["sent"] is None)
        assert unsent == [("DELETE", run_path, "PreflightMissingAllowOriginHeader"),
                          ("POST", "/runs", "PreflightMissingAllowOriginHeader")], attacks
        assert not [r for r in attacks if r["method"] == "DELETE" and r["status"] is not None]

        # nothing changed in the store: no new run, the victim still queued, not cancelled, not deleted
        runs, total = store.list_runs()
        assert total == 1 and [r.id for r in runs] == [victim]
        info = store.get_run(victim)
        assert info is not None and info.status == "queued" and not info.cancel_requested

        # the control: the API's own page makes the same JSON POST, and it is accepted
        driver.get(base + "/")
        status, created = driver.execute_async_script(
            "const done = arguments[arguments.length - 1];"
            "fetch('/runs', {method: 'POST', headers: {'Content-Type': 'application/json'}, body: arguments[0]})"
            ".then(r => r.json().then(j => done([r.status, j])), e => done(['error', String(e)]));", body)
        assert status == 201, created
        assert store.get_run(created["id"]).status == "queued"
        assert store.list_runs()[1] == 2 and store.get_run(victim).status == "queued"
        own = [r for r in _network(log, driver, base) if r["method"] == "POST" and r["status"] == 201]
        assert len(own) == 1 and own[0]["sent"]["origin"] == base and own[0]["sent"]["sec-fetch-site"] == "same-origin"
