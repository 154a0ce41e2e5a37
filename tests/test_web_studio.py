"""The design studio page in a real headless browser (Debian's chromium, driven by Selenium;
fixtures of tests/conftest.py): a run started from the form, field errors beside their
fields, the convergence plot growing live while a run runs, two runs' fronts on one plot, a
design inspected (its drawing with one element per flexible member, its cycle against the
base design) and downloaded (the design file reads back in `smg stiffness`), and script
payloads in every user-controlled string shown as text, never run.

One `smg serve` with one worker and an API token serves the module (runs planted in its store
beforehand: a Delta run, and one full of payloads).  With SMG_SCREENS=folder set, each view's
screenshot is saved there (the README's docs/screens/*.png)."""

from __future__ import annotations

import copy
import csv
import io
import json
import os
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from service_helpers import served, wait_until
from test_web_xss import IMG, JS_URL, SCRIPT, SVG, TEXTAREA, WATCH, _plant

from app.storage import open_store
from model.robots import any_preset, as_description, design_from_data
from optimizer import resolve_spec
from optimizer.named_space import resolve_path

TOKEN = "studio-t0ken"
ROOT = Path(__file__).resolve().parents[1]
SMALL = {"population": 8, "generations": 3, "seed": 1}


def members_of(design) -> int:
    """Flexible members counted from the structure (its description): a `member` joint is one,
    a Π-joint or a spatial parallelogram one per entry of its `members`."""
    desc = as_description(design)
    return sum(1 if j.kind == "member" else len(j.members) for j in desc.joints if j.kind in ("member", "Pi", "SPi"))


def _delta_rows(name: str, labels: dict[str, str]) -> list[dict]:
    """Front rows of a Delta run as a worker writes them (variables, objectives, the design)."""
    spec = resolve_spec({"preset": "delta"})
    rows = []
    for k, forearm in enumerate((0.8, 0.9, 0.95)):
        data = any_preset("delta-reference").to_interchange()
        data["name"] = name
        data["geometry"]["forearm"] = forearm
        row = {labels.get(v.label, v.label): resolve_path(data, v.path) for v in spec.design_space.variables}
        row = {k2: (json.dumps(v) if isinstance(v, list) else v) for k2, v in row.items()}
        row.update({"kappa_t_cycle_min": 3.0e5 - 4.0e4 * k, "frequency_pose": 70.0 + 6 * k,
                    "moving_mass": 2.0 + 0.1 * k, "member_mass": 1.4, "cycle_ok_fraction": 1.0,
                    "required_missed": 0.0, "design": data})
        rows.append(row)
    return rows


@pytest.fixture(scope="module")
def studio(tmp_path_factory, browser_binaries):
    """The served studio: (base URL, store, ids of the planted runs)."""
    tmp = tmp_path_factory.mktemp("studio")
    url = f"sqlite:///{tmp / 'runs.sqlite'}"
    store = open_store(url)
    delta = resolve_spec({"preset": "delta", "algorithm": {"population": 8, "generations": 2}})
    planted = {"delta": _plant(store, name="delta-planted", spec=delta.model_dump(mode="json"),
                               records=[{"generation": 1, "evaluations": 8, "hypervolume": 0.4,
                                         "best": {"kappa_t_cycle_min": 2.9e5}}],
                               front=_delta_rows("delta-studio", {}), status="succeeded")}
    # every user-controlled string a payload: the run's name, the base design's name (the spec's
    # robot data), the variables' names (the front's columns), the designs' names
    robot = any_preset("delta-reference").to_interchange()
    robot["name"] = IMG
    hostile = resolve_spec({"preset": "delta", "name": SCRIPT, "robot": robot,
                            "algorithm": {"population": 8, "generations": 2}})
    spec = hostile.model_dump(mode="json")
    labels = {}
    for v, payload in zip(spec["design_space"]["variables"], (SVG, SCRIPT, TEXTAREA, JS_URL)):
        labels[v.get("name") or v["path"]] = payload
        v["name"] = payload
    resolve_spec(spec)  # (still a valid spec)
    records = [{"generation": g, "evaluations": 8 * g, "hypervolume": 0.1 * g, "best": {IMG: 1.0 * g}}
               for g in (1, 2)]
    planted["hostile"] = _plant(store, name=IMG + TEXTAREA, spec=spec, records=records,
                                front=_delta_rows(TEXTAREA + SVG, labels), status="succeeded")
    with served(url, 1, tmp, env={"SMG_API_TOKEN": TOKEN}) as (base, _proc):
        yield base, store, planted


def _api(base, method, path, body=None):
    req = urllib.request.Request(base + path, method=method, data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json", "Authorization": f"Bearer {TOKEN}"})
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, json.loads(r.read() or b"null")
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"null")


def _screenshot(driver, element_id, tmp_path, name):
    """A screenshot of one view (an element), into SMG_SCREENS or the test's folder."""
    from selenium.webdriver.common.by import By

    out = Path(os.environ.get("SMG_SCREENS") or tmp_path / "screens")
    out.mkdir(parents=True, exist_ok=True)
    element = driver.find_element(By.ID, element_id)
    driver.execute_script("arguments[0].scrollIntoView({block: 'start'})", element)
    element.screenshot(str(out / name))


def _open(chrome, base, downloads=None, watch=True, extra_script=None):
    """The studio in a fresh browser, the API token set; (driver, wait)."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    driver = chrome(downloads)
    driver.set_window_size(1300, 2200)
    if watch:
        driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": WATCH})
    if extra_script:
        driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": extra_script})
    driver.get(base + "/")
    wait = WebDriverWait(driver, 60)
    wait.until(lambda d: d.find_element(By.ID, "spec-json").get_attribute("value").strip().startswith("{"))
    driver.find_element(By.ID, "token").send_keys(TOKEN)
    driver.find_element(By.ID, "token-save").click()
    assert driver.execute_script("return sessionStorage.getItem('smg-api-token')") == TOKEN
    return driver, wait


def _type(driver, element_id, text):
    from selenium.webdriver.common.by import By

    e = driver.find_element(By.ID, element_id)
    e.clear()
    e.send_keys(str(text))


def _set_json(driver, spec):
    driver.execute_script("const e = document.getElementById('spec-json'); e.value = arguments[0];"
                          "e.dispatchEvent(new Event('input'));", spec if isinstance(spec, str) else json.dumps(spec))


def _json_box(driver) -> dict:
    from selenium.webdriver.common.by import By

    return json.loads(driver.find_element(By.ID, "spec-json").get_attribute("value"))


def _row(driver, run_id):
    """The run's row of the table (False while it is not there, for the waits)."""
    found = driver.execute_script("return [...document.querySelectorAll('tr.run')]"
                                  ".find(r => r.dataset.id === arguments[0]) || null", run_id)
    return found or False


def _row_text(driver, run_id) -> str:
    return driver.execute_script("const r = [...document.querySelectorAll('tr.run')]"
                                 ".find(r => r.dataset.id === arguments[0]); return r ? r.innerText : ''", run_id)


def _retry(action, tries=5):
    """`action()`, again when the page redrew the element it held (the plots redraw as runs change)."""
    from selenium.common.exceptions import StaleElementReferenceException

    for k in range(tries):
        try:
            return action()
        except StaleElementReferenceException:
            if k == tries - 1:
                raise


def _select(driver, wait, run_id):
    wait.until(lambda d: any(r.get_attribute("data-id") == run_id for r in d.find_elements("css selector", "tr.run")))
    _retry(lambda: _row(driver, run_id).find_element("css selector", "td.name").click())
    wait.until(lambda d: d.execute_script("const e = document.querySelector('#run-fields .field-id');"
                                          "return e && e.textContent") == run_id)


def _points(driver, run_id):
    return driver.execute_script("return [...document.querySelectorAll('#plot circle.pt')]"
                                 ".filter(c => c.dataset.run === arguments[0])", run_id)


def _inspect(driver, wait, run_id, index):
    from selenium.common.exceptions import ElementClickInterceptedException
    from selenium.webdriver.common.by import By

    def click():
        point = next(c for c in _points(driver, run_id) if c.get_attribute("data-index") == str(index))
        try:
            point.click()
        except ElementClickInterceptedException:  # under a neighbour: the click the page would get
            driver.execute_script("arguments[0].dispatchEvent(new MouseEvent('click', {bubbles: true}))", point)

    _retry(click)
    box = driver.find_element(By.ID, "inspect")
    wait.until(lambda d: box.get_attribute("data-run") == run_id and box.get_attribute("data-member") == str(index))
    wait.until(lambda d: box.get_attribute("data-drawing") not in (None, "loading")
               and box.get_attribute("data-cycle") not in (None, "loading"))
    return box


def _created(store, name):
    return [r for r in store.list_runs(None, 0, 500)[0] if r.name == name]


#: what the page's CSP reports when the browser parses markup with inline handlers and styles
#: (DOMParser, for a drawing): refused as it is parsed, before the page strips it
BLOCKED_INLINE = {"script-src-attr inline", "script-src-elem inline", "style-src-attr inline",
                  "style-src-elem inline"}


def _inert(driver, parsed_hostile_markup: bool = False):
    """Nothing ran, nothing was injected, nothing was blocked (nothing tried) -- or, when the page
    parsed hostile markup, nothing but its inline handlers and styles, as it was parsed."""
    from selenium.webdriver.common.by import By

    assert driver.execute_script("return window.__pwned") is None
    assert driver.find_elements(By.ID, "injected") == []
    assert driver.find_elements(By.CSS_SELECTOR, "img, iframe, object, embed, b, style, foreignObject, "
                                                 "script:not([src])") == []
    assert driver.execute_script("return [...document.scripts].map(s => s.getAttribute('src'))") == ["/static/app.js"]
    report = driver.execute_script("return window.__report()")
    assert report["risky"] == [], report
    assert set(report["added"]) <= {"tr", "td", "th", "span", "progress", "button", "dt", "dd", "a", "line", "text",
                                    "circle", "title", "option", "div", "input", "select", "li", "g", "path",
                                    "polyline", "svg", "rect"}, report
    violations = driver.execute_script("return window.__violations")
    if parsed_hostile_markup:
        assert violations and set(violations) <= BLOCKED_INLINE, violations
    else:
        assert violations == []
    handlers = driver.execute_script(
        "return [...document.querySelectorAll('*')].flatMap(e => [...e.attributes].map(a => a.name))"
        ".filter(n => n.startsWith('on') || n === 'style')")
    assert handlers == []


# ---- a run from the form, inspected and downloaded -------------------------------------------
def test_a_run_from_the_form_finishes_and_its_design_round_trips(chrome, studio, tmp_path):
    from selenium.webdriver.common.by import By

    base, store, _ = studio
    downloads = tmp_path / "downloads"
    driver, wait = _open(chrome, base, downloads)
    assert driver.find_element(By.ID, "f-preset").get_attribute("value") == "thesis"
    _type(driver, "f-name", "studio-form")
    for field, value in SMALL.items():
        _type(driver, f"f-{field}", value)
    spec = _json_box(driver)
    assert spec["algorithm"]["population"] == 8 and spec["algorithm"]["generations"] == 3
    assert spec["name"] == "studio-form" and spec["design_space"] == {"kind": "thesis"}
    assert [o["name"] for o in spec["objectives"]] == ["kappa_t", "kappa_r"]
    # the objectives and constraints of the preset, editable in the form
    rows = driver.find_elements(By.CSS_SELECTOR, "#objective-rows .q-row")
    assert [r.find_element(By.CSS_SELECTOR, "select.q-name").get_attribute("value") for r in rows] == \
        ["kappa_t", "kappa_r"]
    assert driver.find_element(By.ID, "f-workspace-ratio").get_attribute("value") == "0.9"
    _screenshot(driver, "new-run", tmp_path, "studio-form.png")
    driver.find_element(By.ID, "submit-run").click()

    run_id = wait_until(lambda: [r.id for r in _created(store, "studio-form")], 30, what="the run")[0]
    wait_until(lambda: store.get_run(run_id).status == "succeeded", 120, what="the run's end")
    wait.until(lambda d: "succeeded" in _row_text(d, run_id))
    front = store.front(run_id)
    assert front and all("design" in r for r in front)
    wait.until(lambda d: len(_points(d, run_id)) == len(front))  # the new run is selected

    # inspection: values in their units, the drawing, the cycle against the base design
    box = _inspect(driver, wait, run_id, 0)
    row = front[0]
    assert box.get_attribute("data-drawing") == "ok" and box.get_attribute("data-cycle") == "ok"
    assert row["design"]["name"] in driver.find_element(By.ID, "inspect-title").text
    units = {tr.get_attribute("data-column"): tr.find_element(By.CSS_SELECTOR, "td.unit").text
             for tr in driver.find_elements(By.CSS_SELECTOR, "#inspect-values tr.value")}
    assert units["l0"] == "m" and units["theta2_deg"] == "deg" and units["kappa_t"] == "N"
    assert units["kappa_r"] == "N·m" and units["mass_kg"] == "kg"
    drawing = driver.find_element(By.CSS_SELECTOR, "#drawing > svg")
    members = drawing.find_elements(By.CSS_SELECTOR, "path.member")
    assert len(members) == members_of(design_from_data(row["design"])) == 12
    panels = driver.find_elements(By.CSS_SELECTOR, "#cycle-plot g.cycle-panel")
    assert [p.get_attribute("data-quantity") for p in panels] == ["kappa_t", "kappa_r", "frequency"]
    for p in panels:
        for cls in ("cyc-design", "cyc-base"):
            assert p.find_element(By.CSS_SELECTOR, f"path.{cls}").get_attribute("d").startswith("M ")
    # the parallel coordinates: one line per design, one axis per variable and objective
    wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#parallel polyline.pc-line")) == len(front))
    assert len(driver.find_elements(By.CSS_SELECTOR, "#parallel g.pc-axis.variable")) == 6
    assert len(driver.find_elements(By.CSS_SELECTOR, "#parallel g.pc-axis.objective")) == 2
    _screenshot(driver, "inspect", tmp_path, "studio-inspection.png")

    # downloads: the design file reads back in `smg stiffness`; the front as CSV and JSON
    driver.find_element(By.ID, "dl-design").click()
    path = wait_until(lambda: [f for f in downloads.glob("design-*.json")], 30, what="the design file")[0]
    assert path.name == f"design-{run_id[:8]}-0.json"
    assert json.loads(path.read_text()) == row["design"]
    out = subprocess.run([sys.executable, "-m", "app.cli", "stiffness", str(path), "--json"], capture_output=True,
                         text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["design"] == row["design"]["name"]
    assert result["results"][0]["kappa_t"] == pytest.approx(row["kappa_t_pose"], rel=1e-6)
    assert result["results"][0]["kappa_r"] == pytest.approx(row["kappa_r_pose"], rel=1e-6)
    driver.find_element(By.ID, "dl-front-csv").click()
    driver.find_element(By.ID, "dl-front-json").click()
    got_csv = wait_until(lambda: [f for f in downloads.glob("front-*.csv")], 30, what="the CSV")[0]
    table = list(csv.DictReader(io.StringIO(got_csv.read_text())))
    assert len(table) == len(front) and float(table[0]["l0"]) == pytest.approx(front[0]["l0"])
    got_json = wait_until(lambda: [f for f in downloads.glob("front-*.json")], 30, what="the JSON front")[0]
    assert json.loads(got_json.read_text())["front"] == front
    _inert(driver)


def test_field_errors_are_shown_beside_their_fields(chrome, studio):
    from selenium.webdriver.common.by import By

    base, store, _ = studio
    driver, wait = _open(chrome, base)
    _type(driver, "f-name", "studio-errors")
    _type(driver, "f-population", 2)
    _type(driver, "f-generations", 3)
    driver.find_element(By.ID, "submit-run").click()
    error = driver.find_element(By.CSS_SELECTOR, '.field-error[data-for="algorithm.population"]')
    wait.until(lambda d: error.text)
    assert error.text.startswith("422: algorithm.population: ") and "(got 2)" in error.text
    assert "invalid" in driver.find_element(By.ID, "f-population").get_attribute("class")
    assert driver.find_element(By.ID, "json-error").text == ""
    # a field the form does not have: beside the JSON box
    _type(driver, "f-population", 8)
    spec = _json_box(driver)
    assert error.text == ""  # (cleared by the edit)
    spec["evaluation"] = {"samples": 1}
    _set_json(driver, spec)
    driver.find_element(By.ID, "submit-run").click()
    wait.until(lambda d: "evaluation.samples" in d.find_element(By.ID, "json-error").text)
    # an objective's field: beside that objective
    spec["evaluation"] = {"samples": 8}
    spec["objectives"][1] = {"name": "kappa_r", "mode": "cycle_max"}
    _set_json(driver, spec)
    driver.find_element(By.ID, "submit-run").click()
    row_error = driver.find_elements(By.CSS_SELECTOR, "#objective-rows .q-row")[1].find_element(
        By.CSS_SELECTOR, ".field-error")
    wait.until(lambda d: "objectives.1" in row_error.text)
    assert driver.find_element(By.ID, "json-error").text == ""
    # not JSON at all: said beside the box, nothing sent
    _set_json(driver, '{"name": ')
    assert driver.find_element(By.ID, "json-error").text.startswith("not valid JSON")
    driver.find_element(By.ID, "submit-run").click()
    assert _created(store, "studio-errors") == []


def test_the_convergence_plot_grows_while_the_run_runs(chrome, studio, tmp_path):
    from selenium.webdriver.common.by import By

    base, store, _ = studio
    # generations of tens of ms (the cycle's reachability at 10 000 instants), so that it runs while watched
    status, created = _api(base, "POST", "/runs", {"preset": "thesis", "name": "studio-live",
                                                   "algorithm": {"population": 16, "generations": 400, "seed": 3},
                                                   "evaluation": {"samples": 10_000}})
    assert status == 201, created
    run_id = created["id"]
    driver, wait = _open(chrome, base)
    _select(driver, wait, run_id)
    conv = driver.find_element(By.ID, "convergence")

    def hv_points():
        return len(driver.find_elements(By.CSS_SELECTOR, '#convergence g.conv-panel[data-series="hypervolume"] '
                                                         'circle.conv-pt'))

    wait.until(lambda d: store.get_run(run_id).status == "running" and hv_points() >= 2)
    first = hv_points()
    assert conv.get_attribute("data-live") == "1"  # watching the run's event stream
    wait.until(lambda d: hv_points() >= first + 3)
    assert store.get_run(run_id).status == "running"  # it grew while the run ran
    best = driver.find_elements(By.CSS_SELECTOR, "#convergence g.conv-panel")
    assert [g.get_attribute("data-series") for g in best] == ["hypervolume", "best.kappa_t", "best.kappa_r"]
    n = len(best[1].find_elements(By.CSS_SELECTOR, "circle.conv-pt"))
    assert n >= first
    _screenshot(driver, "convergence-view", tmp_path, "studio-convergence.png")
    # cancel from the page (with the token)
    _retry(lambda: _row(driver, run_id).find_element(By.CSS_SELECTOR, "button.cancel").click())
    wait_until(lambda: store.get_run(run_id).status == "cancelled", 60, what="the cancel")
    wait.until(lambda d: "cancelled" in _row_text(d, run_id))
    wait.until(lambda d: conv.get_attribute("data-live") is None)
    _inert(driver)


def test_two_fronts_on_one_plot_and_a_delta_inspected(chrome, studio, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    base, store, planted = studio
    ids = []
    for seed in (5, 6):
        status, created = _api(base, "POST", "/runs", {"preset": "thesis", "name": f"studio-seed-{seed}",
                                                       "algorithm": {"population": 24, "generations": 8, "seed": seed}})
        assert status == 201, created
        ids.append(created["id"])
    for run_id in ids:
        wait_until(lambda r=run_id: store.get_run(r).status == "succeeded", 120, what="the runs")
    a, b = ids
    driver, wait = _open(chrome, base)
    _select(driver, wait, a)
    wait.until(lambda d: len(_points(d, a)) == len(store.front(a)))
    assert len(driver.find_elements(By.CSS_SELECTOR, "#plot g.series")) == 1
    tick = _row(driver, b).find_element(By.CSS_SELECTOR, "input.compare")
    tick.click()
    wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#plot g.series")) == 2)
    series = driver.find_elements(By.CSS_SELECTOR, "#plot g.series")
    assert [s.get_attribute("data-run") for s in series] == [a, b]
    for s, run_id in zip(series, ids):
        assert len(s.find_elements(By.CSS_SELECTOR, "circle.pt")) == len(store.front(run_id))
    assert {c.get_attribute("fill") for c in _points(driver, a)}.isdisjoint(
        {c.get_attribute("fill") for c in _points(driver, b)})
    assert len(driver.find_elements(By.CSS_SELECTOR, "#legend li")) == 2
    assert driver.find_element(By.CSS_SELECTOR, "#plot text.label").text == "kappa_t [N]"
    # other axes, from the runs' columns
    Select(driver.find_element(By.ID, "axis-x")).select_by_value("mass_kg")
    wait.until(lambda d: d.find_element(By.CSS_SELECTOR, "#plot text.label").text == "mass_kg [kg]")
    assert len(driver.find_elements(By.CSS_SELECTOR, "#plot circle.pt")) == len(store.front(a)) + len(store.front(b))
    # a point of the compared run is inspected as its own run's design
    box = _inspect(driver, wait, b, 0)
    assert box.get_attribute("data-drawing") == "ok"
    _screenshot(driver, "fronts-view", tmp_path, "studio-comparison.png")
    tick.click()
    wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#plot g.series")) == 1)

    # a Delta run: its objectives as the axes, its drawing with the Delta's nine members
    delta = planted["delta"]
    _select(driver, wait, delta)
    wait.until(lambda d: len(_points(d, delta)) == 3)
    assert Select(driver.find_element(By.ID, "axis-x")).first_selected_option.get_attribute("value") == \
        "kappa_t_cycle_min"
    box = _inspect(driver, wait, delta, 1)
    assert box.get_attribute("data-drawing") == "ok" and box.get_attribute("data-cycle") == "ok"
    row = store.front(delta)[1]
    members = driver.find_elements(By.CSS_SELECTOR, "#drawing > svg path.member")
    assert len(members) == members_of(design_from_data(row["design"])) == 9
    assert "delta-reference" in driver.find_element(By.ID, "cycle-plot").text  # the base design
    units = {tr.get_attribute("data-column"): tr.find_element(By.CSS_SELECTOR, "td.unit").text
             for tr in driver.find_elements(By.CSS_SELECTOR, "#inspect-values tr.value")}
    assert units["kappa_t_cycle_min"] == "N" and units["frequency_pose"] == "Hz" and units["moving_mass"] == "kg"
    assert units["geometry.forearm"] == "m"
    wait.until(lambda d: len(d.find_elements(By.CSS_SELECTOR, "#parallel g.pc-axis.variable")) == 8)
    _inert(driver)


# ---- script payloads --------------------------------------------------------------------------
FAKE_FETCH = r"""
window.__fakeDrawing = null;
const realFetch = window.fetch;
window.fetch = function (url, opts) {
  if (String(url) === "/draw" && window.__fakeDrawing !== null) {
    return Promise.resolve(new Response(window.__fakeDrawing, {status: 200,
      headers: {"Content-Type": "image/svg+xml"}}));
  }
  return realFetch.apply(this, arguments);
};
"""
EVIL_SVG = """<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"
 onload="window.__pwned=1" width="200" height="100" viewBox="0 0 200 100">
<script>window.__pwned=1</script>
<style>path { fill: red }</style>
<foreignObject width="50" height="50"><img xmlns="http://www.w3.org/1999/xhtml" src="x"
 onerror="window.__pwned=1"/></foreignObject>
<a href="javascript:window.__pwned=1"><text x="5" y="20">click</text></a>
<a xlink:href="javascript:window.__pwned=1"><text x="5" y="40">click</text></a>
<image href="x" onerror="window.__pwned=1"/>
<use href="#m1"/>
<animate attributeName="onmouseover" to="window.__pwned=1"/>
<set attributeName="href" to="javascript:window.__pwned=1"/>
<path id="m1" class="member" data-member="m1" d="M 0 0 L 10 10" onmouseover="window.__pwned=1"
 style="stroke: red"/>
<g class="kept"><path class="member" data-member="m2" d="M 10 0 L 0 10"/><title>kept</title></g>
</svg>"""


def test_payloads_in_every_user_string_stay_inert(chrome, studio):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    base, store, planted = studio
    driver, wait = _open(chrome, base)
    # typed into the form: the run's name
    _type(driver, "f-name", SCRIPT + TEXTAREA)
    for field, value in SMALL.items():
        _type(driver, f"f-{field}", value)
    assert _json_box(driver)["name"] == SCRIPT + TEXTAREA
    driver.find_element(By.ID, "submit-run").click()
    typed = wait_until(lambda: [r.id for r in _created(store, SCRIPT + TEXTAREA)], 30, what="the run")[0]
    wait.until(lambda d: SCRIPT + TEXTAREA in _row_text(d, typed))
    _inert(driver)
    # spec fields echoed in errors, beside their fields: a preset, an objective's name, a design's name
    spec = _json_box(driver)
    _set_json(driver, {**spec, "preset": IMG})
    driver.find_element(By.ID, "submit-run").click()
    wait.until(lambda d: IMG in d.find_element(By.CSS_SELECTOR, '.field-error[data-for="preset"]').text)
    _set_json(driver, {**spec, "objectives": [{"name": SVG}]})
    driver.find_element(By.ID, "submit-run").click()
    wait.until(lambda d: SVG in d.find_element(By.CSS_SELECTOR, '#objective-rows .field-error').text)
    robot = any_preset("delta-reference").to_interchange()
    robot["name"] = JS_URL
    robot["geometry"]["forearm"] = TEXTAREA
    _set_json(driver, {**copy.deepcopy(spec), "robot": robot, "design_space": {"variables": [
        {"path": "geometry.upper_arm", "name": IMG, "bounds": [0.2, 0.4]}]}, "objectives": [{"name": "kappa_t"}]})
    driver.find_element(By.ID, "submit-run").click()
    wait.until(lambda d: TEXTAREA in d.find_element(By.ID, "run-form").text)
    _inert(driver)

    # a stored run with payloads everywhere: its name, its base design's name, its columns, its designs
    hostile = planted["hostile"]
    _select(driver, wait, hostile)
    wait.until(lambda d: len(_points(d, hostile)) == 3)
    assert IMG + TEXTAREA in driver.find_element(By.ID, "runs").text
    assert IMG + TEXTAREA in driver.find_element(By.ID, "legend").text
    for k in range(3):
        _retry(lambda k=k: ActionChains(driver).move_to_element(_points(driver, hostile)[k]).perform())
        wait.until(lambda d, k=k: d.find_element(By.ID, "detail").text.startswith(f"design {k} "))
        detail = driver.find_element(By.ID, "detail").text
        for p in (SVG, SCRIPT, TEXTAREA, JS_URL):
            assert p in detail, p
        box = _inspect(driver, wait, hostile, k)
        assert box.get_attribute("data-drawing") == "ok" and box.get_attribute("data-cycle") == "ok"
        assert TEXTAREA + SVG in driver.find_element(By.ID, "inspect-title").text
        values = driver.find_element(By.ID, "inspect-values").text
        for p in (SVG, SCRIPT, TEXTAREA, JS_URL):
            assert p in values, p
        title = driver.execute_script("return document.querySelector('#drawing > svg > title').textContent")
        assert title.startswith(TEXTAREA + SVG + ": ")
        assert len(driver.find_elements(By.CSS_SELECTOR, "#drawing > svg path.member")) == 9
        assert "base: " + IMG in driver.find_element(By.ID, "cycle-plot").text
        _inert(driver)
    assert IMG in driver.find_element(By.ID, "convergence").text  # a history's best key
    labels = driver.execute_script("return [...document.querySelectorAll('#parallel .pc-label title')]"
                                   ".map(t => t.textContent)")
    for p in (SVG, SCRIPT, TEXTAREA, JS_URL):
        assert p + " [m]" in labels, (p, labels)
    options = [o.text for o in driver.find_elements(By.CSS_SELECTOR, "#axis-x option")]
    assert SVG + " [m]" in options and SCRIPT + " [m]" in options  # numeric columns named by a payload
    _inert(driver)


def test_a_hostile_drawing_is_stripped_before_it_is_shown(chrome, studio):
    from selenium.webdriver.common.by import By

    base, store, planted = studio
    driver, wait = _open(chrome, base, extra_script=FAKE_FETCH)
    delta = planted["delta"]
    _select(driver, wait, delta)
    wait.until(lambda d: len(_points(d, delta)) == 3)
    driver.execute_script("window.__fakeDrawing = arguments[0]", EVIL_SVG)
    box = _inspect(driver, wait, delta, 0)
    assert box.get_attribute("data-drawing") == "ok"
    drawing = driver.find_element(By.CSS_SELECTOR, "#drawing > svg")
    kept = driver.execute_script("return [...arguments[0].querySelectorAll('*')].map(e => e.localName)", drawing)
    assert kept == ["path", "g", "path", "title"], kept  # (the <a>s gone with their text)
    assert len(drawing.find_elements(By.CSS_SELECTOR, "path.member")) == 2
    attrs = driver.execute_script("return [arguments[0], ...arguments[0].querySelectorAll('*')].flatMap(e => "
                                  "[...e.attributes].map(a => a.name))", drawing)
    assert not [a for a in attrs if a.startswith("on") or a == "style" or a.endswith("href")], attrs
    # not an SVG document: refused, nothing shown
    driver.execute_script("window.__fakeDrawing = arguments[0]",
                          '<html xmlns="http://www.w3.org/1999/xhtml"><body><img src="x" '
                          'onerror="window.__pwned=1"/><script>window.__pwned=1</script></body></html>')
    box = _inspect(driver, wait, delta, 2)
    assert box.get_attribute("data-drawing") == "error"
    assert "not an SVG document" in driver.find_element(By.ID, "drawing").text
    driver.execute_script("window.__fakeDrawing = arguments[0]", "<svg xmlns='http://www.w3.org/2000/svg'><unclosed")
    box = _inspect(driver, wait, delta, 1)
    assert box.get_attribute("data-drawing") == "error"
    _inert(driver, parsed_hostile_markup=True)
