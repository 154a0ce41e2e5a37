"""Stored cross-site scripting: data from the store is shown as text, never run as markup.

Runs are planted directly in the store with script payloads in everything the page may
show: run names, errors, ids, spec fields, the keys and values of front rows and history
records.  A real browser (Debian's chromium, driven by Selenium; fixtures of
tests/conftest.py) opens the page, selects every run, hovers and clicks every point of
every front; nothing may execute, no element may be injected, and every payload must be
visible literally.  The page and its files carry a strict Content-Security-Policy that
blocks inline script; mutating requests send JSON with its Content-Type (and the API
token when one is set)."""

from __future__ import annotations

import json
import urllib.error
import urllib.request
from html.parser import HTMLParser

import pytest
from service_helpers import wait_until
from sqlalchemy import update

from app.storage import open_store
from app.storage.models import Run

IMG = '<img src=x onerror="window.__pwned=1">'
SVG = '<svg onload="window.__pwned=1">'
SCRIPT = '"><script>window.__pwned=1</script>'
JS_URL = "javascript:window.__pwned=1"
TEXTAREA = "</textarea><b id=injected>injected</b>"
PAYLOADS = [IMG, SVG, SCRIPT, JS_URL, TEXTAREA]
# run ids with payloads: one path segment of /runs/{id} each (no "/")
ID_IMG = "<img src=x onerror=window.__pwned=1>"
ID_JS = JS_URL
ID_B = '"><b id=injected>x'

CSP = ("default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; "
       "base-uri 'none'; form-action 'self'; frame-ancestors 'none'")
MEDIA = {"/": "text/html", "/static/app.js": "text/javascript", "/static/app.css": "text/css",
         "/favicon.ico": "image/svg+xml"}

# Before any script of the page runs (a DevTools script, outside the page's CSP): record every
# element added to the document after the parser's own (with any attribute that could run
# script or load something), and every CSP violation.
WATCH = r"""
window.__log = []; window.__violations = [];
const parsed = new WeakSet();
document.addEventListener("readystatechange", () => {  // "interactive": parsed, before the deferred script
  if (document.readyState === "interactive") document.querySelectorAll("*").forEach(e => parsed.add(e));
});
document.addEventListener("securitypolicyviolation",
  e => window.__violations.push(e.violatedDirective + " " + e.blockedURI));
const risky = el => [...el.attributes].map(a => [a.name.toLowerCase(), a.value]).filter(([n, v]) =>
  n.startsWith("on") || n === "style" || n === "srcdoc" ||
  (["href", "src", "xlink:href", "action", "formaction"].includes(n) && !v.startsWith("blob:")));
const note = el => window.__log.push({el, tag: el.localName, risky: risky(el).map(([n, v]) => n + "=" + v)});
new MutationObserver(muts => {
  for (const m of muts) {
    if (m.type === "attributes") { if (m.target.nodeType === 1) note(m.target); continue; }
    for (const n of m.addedNodes) {
      if (n.nodeType !== 1) continue;
      note(n);
      n.querySelectorAll("*").forEach(note);
    }
  }
}).observe(document, {childList: true, subtree: true, attributes: true});
window.__report = () => {
  const added = new Set(), bad = [];
  for (const r of window.__log) {
    if (parsed.has(r.el)) continue;
    added.add(r.tag);
    for (const x of r.risky) bad.push(r.tag + " " + x);
  }
  return {added: [...added].sort(), risky: bad};
};
"""
# what the page itself creates (the download link is an <a href="blob:...">; the new-run form's
# objective rows, the runs' "compare" ticks, the plots' groups and lines, the fronts' legend)
ALLOWED = {"tr", "td", "th", "span", "progress", "button", "dt", "dd", "a", "line", "text", "circle", "title",
           "option", "select", "input", "div", "li", "g", "polyline", "path"}
# what the markup of index.html holds
STATIC = {"html", "head", "meta", "title", "link", "script", "body", "header", "h1", "h2", "h3", "form", "label",
          "input", "button", "div", "table", "thead", "tbody", "tr", "th", "section", "dl", "svg", "noscript", "a",
          "span", "select", "textarea", "fieldset", "legend", "ul"}
# the page's own plots (a design's drawing, when one is inspected, is imported into #drawing)
PLOTS = {"plot", "convergence", "parallel", "cycle-plot"}


def _plant(store, *, name, spec, records=(), front=None, status=None, error=None, run_id=None):
    """A run as a worker leaves it: its generations' records and front, then its final status."""
    run = store.create_run(spec, name, 3)
    if run_id is not None:  # a hostile id (the store makes UUIDs; an id is data all the same)
        with store.engine.begin() as c:
            c.execute(update(Run).where(Run.id == run.id).values(id=run_id))
    rid = run_id or run.id
    if records or status in ("running", "succeeded", "failed"):
        claim = store.claim("xss-worker", 600.0)
        assert claim is not None and claim.run.id == rid
        for rec in records:  # (a bool, or "recorded"/"cancel"/"lost")
            assert store.record_generation(rid, "xss-worker", 600.0, rec, front or []) not in (False, "lost")
        if status in ("succeeded", "failed", "cancelled"):
            assert store.finish(rid, "xss-worker", status, error)
    return rid


def _front():
    rows = [{"kappa_t_pose": 1000.0 + 250 * i, "kappa_r_pose": 90.0 - 20 * i, "sii": 0.3 * i, "l0": 0.5 + i,
             IMG: SVG, "name": SCRIPT, TEXTAREA: JS_URL, SVG: [IMG, {SCRIPT: TEXTAREA}]} for i in range(3)]
    rows.append({"kappa_t_pose": IMG, "kappa_r_pose": SCRIPT, "sii": SVG, TEXTAREA: TEXTAREA})  # not plottable
    return rows


def _records():
    return [{"generation": g, "evaluations": 12 * g, "hypervolume": 0.5 + g, "non_dominated": 3,
             "best": {IMG: 1.5 * g, TEXTAREA: SCRIPT}, SVG: JS_URL, "note": TEXTAREA} for g in (1, 2)]


@pytest.fixture
def hostile(tmp_path, web_server):
    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    spec = {"name": SVG, "preset": SCRIPT, "objectives": [{"name": IMG}, {"name": TEXTAREA}],
            "algorithm": {"population": 4, "generations": 3, "seed": JS_URL}}
    runs = {
        "failed": _plant(store, name=IMG, spec=spec, records=_records(), front=_front(), status="failed",
                         error=TEXTAREA + " " + IMG),
        "id_img": _plant(store, name=SCRIPT, spec=spec, records=_records(), front=_front(), status="succeeded",
                         run_id=ID_IMG),
        "id_b": _plant(store, name=TEXTAREA, spec=spec, records=_records()[:1], front=_front()[:2],
                       status="running", run_id=ID_B),
        "id_js": _plant(store, name=SVG, spec=spec, records=_records(), front=_front(), status="failed",
                        error=SCRIPT + JS_URL + SVG, run_id=ID_JS),
        "queued": _plant(store, name=JS_URL, spec=spec),
    }
    with web_server(url, tmp_path) as base:
        yield base, store, runs


def _get(url):
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, dict(r.headers), r.read()
    except urllib.error.HTTPError as e:
        return e.code, dict(e.headers), e.read()


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def test_page_files_carry_a_strict_csp_and_hold_no_inline_code(hostile):
    base, _store, _runs = hostile
    for path, media in MEDIA.items():
        status, headers, body = _get(base + path)
        assert status == 200, path
        assert headers["content-security-policy"] == CSP, path
        assert headers["x-content-type-options"] == "nosniff", path
        assert headers["referrer-policy"] == "no-referrer", path
        assert headers["content-type"].split(";")[0].strip() == media, path
        assert body, path
    # only the fixed names: nothing else under /static, no traversal
    for path in ("/static/index.html", "/static/favicon.svg", "/static/..%2Fweb.py",
                 "/static/%2e%2e/api.py", "/static/../web.py", "/app.js"):
        assert _get(base + path)[0] in (404, 405), path
    # the markup: no inline script, style or handler; the script and the styles from this origin
    tags = _Tags()
    tags.feed(_get(base + "/")[2].decode())
    scripts = [a for t, a in tags.tags if t == "script"]
    assert scripts == [{"src": "/static/app.js", "defer": None}]
    assert not [t for t, _a in tags.tags if t == "style"]
    assert not [(t, k) for t, a in tags.tags for k in a if k.startswith("on") or k == "style"]
    assert {t for t, _a in tags.tags} <= STATIC
    js = "\n".join(line for line in _get(base + "/static/app.js")[2].decode().splitlines()
                   if not line.strip().startswith("//"))  # the code, without its comment lines
    for sink in ("innerHTML", "outerHTML", "insertAdjacentHTML", "document.write", "eval(", "new Function",
                 "setAttribute(\"style", "setAttribute(\"on", ".style."):
        assert sink not in js, sink


def _select_and_explore(driver, wait, run_id):
    """Click the run's row, wait for its front and history, hover and click every point."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    row = next(r for r in driver.find_elements(By.CSS_SELECTOR, "tr.run") if r.get_attribute("data-id") == run_id)
    row.click()
    text = lambda d, css: d.execute_script("const e = document.querySelector(arguments[0]); "
                                           "return e ? e.textContent : null", css)
    wait.until(lambda d: text(d, "#run-fields .field-id") == run_id)
    wait.until(lambda d: text(d, "#history-title").startswith("History of run " + run_id[:8]))
    wait.until(lambda d: text(d, "#front-title").startswith("Pareto front of run " + run_id[:8]))
    details = []
    for k in range(len(driver.find_elements(By.CSS_SELECTOR, "circle.pt"))):
        point = driver.find_elements(By.CSS_SELECTOR, "circle.pt")[k]
        index = point.get_attribute("data-index")
        ActionChains(driver).move_to_element(point).perform()
        wait.until(lambda d, i=index: d.find_element(By.ID, "detail").text.startswith(f"design {i} "))
        details.append(driver.find_element(By.ID, "detail").text)
        point.click()  # inspects the design; its front row is one of the inspection's downloads
        wait.until(lambda d, i=index: d.find_element(By.ID, "inspect").get_attribute("data-member") == i
                   and d.find_element(By.ID, "inspect").get_attribute("data-run") == run_id)
        driver.find_element(By.ID, "dl-row").click()
        wait.until(lambda d: d.find_element(By.ID, "inspect").get_attribute("data-downloaded") == "row")
    return details


def _assert_nothing_ran(driver):
    from selenium.webdriver.common.by import By

    assert driver.execute_script("return window.__pwned") is None
    assert driver.find_elements(By.ID, "injected") == []
    assert driver.find_elements(By.CSS_SELECTOR, "img, iframe, object, embed, textarea:not(#spec-json), b, svg svg, "
                                                 "style") == []
    scripts = driver.execute_script("return [...document.scripts].map(s => s.getAttribute('src'))")
    assert scripts == ["/static/app.js"]
    assert {e.get_attribute("id") for e in driver.find_elements(By.CSS_SELECTOR, "svg")} == PLOTS
    report = driver.execute_script("return window.__report()")
    assert set(report["added"]) <= ALLOWED, set(report["added"]) - ALLOWED
    assert report["risky"] == []
    assert driver.execute_script("return window.__violations") == []
    handlers = driver.execute_script(
        "return [...document.querySelectorAll('*')].flatMap(e => [...e.attributes].map(a => a.name))"
        ".filter(n => n.startsWith('on') || n === 'style')")
    assert handlers == []
    assert driver.find_elements(By.CSS_SELECTOR, "a[href^='javascript'], [href*='pwned'], [src*='pwned']") == []


def test_stored_payloads_are_shown_as_text_and_never_run(chrome, hostile, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    base, store, runs = hostile
    downloads = tmp_path / "downloads"
    driver = chrome(downloads)
    driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": WATCH})
    driver.get(base + "/")
    wait = WebDriverWait(driver, 30)
    wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "tr.run")) == len(runs))
    ids = {r.get_attribute("data-id") for r in driver.find_elements(By.CSS_SELECTOR, "tr.run")}
    assert ids == set(runs.values())  # the ids reach the page intact, as data

    # the runs table shows names and errors literally
    table = driver.find_element(By.ID, "runs").text
    for p in (IMG, SVG, SCRIPT, JS_URL, TEXTAREA):
        assert p in table, p
    assert ID_IMG[:8] in table and ID_B[:8] in table
    _assert_nothing_ran(driver)

    for key in ("failed", "id_img", "id_b", "id_js", "queued"):
        run_id = runs[key]
        details = _select_and_explore(driver, wait, run_id)
        info = store.get_run(run_id)
        fields = driver.find_element(By.ID, "run-fields").text
        assert run_id in fields and info.name in fields
        if info.error:
            assert info.error in fields
        history = driver.find_element(By.ID, "history").text
        front = store.front(run_id)
        plotted = [r for r in front if isinstance(r["kappa_t_pose"], float)]
        assert len(details) == len(plotted)
        if store.history(run_id):
            for p in (f"best.{IMG}", f"best.{TEXTAREA}", SCRIPT, SVG, JS_URL, TEXTAREA):
                assert p in history, (key, p)
        for d in details:  # every key and string value of the front row, literally
            for p in (IMG, SVG, SCRIPT, JS_URL, TEXTAREA):
                assert p in d, (key, p)
        _assert_nothing_ran(driver)

    # the downloads: the hostile strings come back intact as JSON data, under a harmless file name
    files = wait_until(lambda: sorted(downloads.glob("row-*.json")) if len(
        list(downloads.glob("row-*.json"))) >= 11 else None, 30, what="the downloads")
    got = [json.loads(f.read_text()) for f in files]
    assert {g["run"] for g in got} == {runs["failed"], runs["id_img"], runs["id_b"], runs["id_js"]}
    for g in got:
        assert g["row"] == store.front(g["run"])[g["member"]]
    assert all(set(f.name) <= set("abcdefghijklmnopqrstuvwxyz0123456789_-.") for f in files), [f.name for f in files]

    # live updates re-render without running anything: rename a run to yet another payload
    with store.engine.begin() as c:
        c.execute(update(Run).where(Run.id == runs["queued"]).values(name=SVG + TEXTAREA))
    wait.until(lambda d: SVG + TEXTAREA in d.find_element(By.ID, "runs").text)
    _assert_nothing_ran(driver)

    # the browser enforces the CSP: an inline script added to the page is refused
    assert driver.execute_script(
        "const s = document.createElement('script'); s.textContent = 'window.__inline = 1';"
        "document.body.appendChild(s); return window.__inline") is None
    wait.until(lambda d: any("script-src" in v for v in d.execute_script("return window.__violations")))
    driver.save_screenshot(str(tmp_path.parent / "web-xss.png"))


def test_cancel_and_delete_send_json_and_the_token(chrome, tmp_path, web_server):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    url = f"sqlite:///{tmp_path / 'runs.sqlite'}"
    store = open_store(url)
    spec = {"name": IMG}
    victim = _plant(store, name=IMG, spec=spec, run_id=ID_B)   # queued: cancelled at once
    doomed = _plant(store, name=TEXTAREA, spec=spec, run_id=ID_IMG)
    with web_server(url, tmp_path, token="s3cret-token") as base:
        driver = chrome(network_log=True)
        driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": WATCH})
        driver.get(base + "/")
        wait = WebDriverWait(driver, 30)
        wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "tr.run")) == 2)

        def row(run_id):
            return next(r for r in driver.find_elements(By.CSS_SELECTOR, "tr.run")
                        if r.get_attribute("data-id") == run_id)

        # without the token: refused, and the refusal is shown (as text)
        row(victim).find_element(By.CSS_SELECTOR, "button.cancel").click()
        wait.until(lambda d: "401" in d.find_element(By.ID, "message").text)
        assert store.get_run(victim).status == "queued"
        # with the token (kept in sessionStorage, not in the page)
        driver.find_element(By.ID, "token").send_keys("s3cret-token")
        driver.find_element(By.ID, "token-save").click()
        assert driver.execute_script("return sessionStorage.getItem('smg-api-token')") == "s3cret-token"
        assert driver.find_element(By.ID, "token").get_attribute("value") == ""
        row(victim).find_element(By.CSS_SELECTOR, "button.cancel").click()
        wait.until(lambda d: "cancelled" in row(victim).text)
        assert store.get_run(victim).status == "cancelled"
        # delete asks twice
        row(doomed).find_element(By.CSS_SELECTOR, "button.delete").click()
        wait.until(lambda d: row(doomed).find_element(By.CSS_SELECTOR, "button.delete").text == "really delete?")
        assert store.get_run(doomed) is not None
        row(doomed).find_element(By.CSS_SELECTOR, "button.delete").click()
        wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "tr.run")) == 1)
        assert store.get_run(doomed) is None
        _assert_nothing_ran(driver)

        # what the browser sent: every mutating request is JSON, with its Content-Type
        sent = []
        for entry in driver.get_log("performance"):
            msg = json.loads(entry["message"])["message"]
            if msg["method"] == "Network.requestWillBeSent":
                req = msg["params"]["request"]
                if req["method"] not in ("GET", "HEAD", "OPTIONS"):
                    sent.append(req)
        assert [(r["method"], r["url"][len(base):]) for r in sent] == [
            ("POST", "/runs/%22%3E%3Cb%20id%3Dinjected%3Ex/cancel"),
            ("POST", "/runs/%22%3E%3Cb%20id%3Dinjected%3Ex/cancel"),
            ("DELETE", "/runs/%3Cimg%20src%3Dx%20onerror%3Dwindow.__pwned%3D1%3E")]
        for i, r in enumerate(sent):
            headers = {k.lower(): v for k, v in r["headers"].items()}
            assert headers["content-type"] == "application/json"
            assert json.loads(r.get("postData", "")) == {}
            assert (headers.get("authorization") == "Bearer s3cret-token") == (i > 0)
