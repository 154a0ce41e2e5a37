// The design studio (app/static/index.html), served under a strict Content-Security-Policy.
//
// Views: a form that starts a run (over the run presets, with its spec as editable JSON), the
// runs table (cancel, delete, "compare" ticks), the selected run's fields, its front and the
// ticked runs' fronts on one plot (axes chosen from their columns), the inspection of a design
// (its values with units, its drawing at the reference pose, its stiffness and lowest
// frequency along the test cycle against the run's base design, downloads), a parallel-
// coordinates view of the front's design variables, and the convergence (hypervolume and the
// best of each objective per generation, live from the run's event stream) with the history.
//
// Everything the server sends (run names, errors, ids, spec fields, design names, keys and
// values of front rows and history records) is data: it reaches the page only through
// textContent, plain attributes (setAttribute / dataset / properties) and encodeURIComponent
// in URLs -- never innerHTML, outerHTML, insertAdjacentHTML, document.write, event-handler,
// style or href attributes.  The one piece of markup taken from the server, a design's
// drawing, is parsed as XML (DOMParser, image/svg+xml: a document that runs nothing), checked
// to be an <svg> document, stripped of anything but drawing elements and plain attributes,
// and only then imported into the page.
"use strict";

(() => {
  const SVG_NS = "http://www.w3.org/2000/svg";
  const TOKEN_KEY = "smg-api-token";
  const STATUSES = new Set(["queued", "running", "succeeded", "failed", "cancelled"]);
  const TERMINAL = new Set(["succeeded", "failed", "cancelled"]);
  const POLL_MS = 2000;
  const HISTORY_ROWS = 50;
  const CYCLE_SAMPLES = 101;
  const PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];

  let selected = null;        // the selected run's id
  let drawnKey = null;        // which state of the selected run the views show
  const rowsById = new Map(); // run id -> its <tr>
  const runsById = new Map(); // run id -> its last RunView
  const compared = new Set(); // ids of the runs ticked for comparison
  const fronts = new Map();   // run id -> {key, front, generation}
  const bases = new Map();    // run id -> Promise of its GET /runs/{id}/base-design (or {error})
  let history = [];           // the selected run's history records
  let axisX = null, axisY = null;  // the fronts plot's columns (null: the defaults)
  let inspected = null;       // {run, index, row}
  let inspectSeq = 0;         // ignores answers to an inspection that is no longer shown
  let presets = {};           // run presets (GET /presets)
  let library = {};           // the objective library (GET /objectives)

  // -- small helpers ---------------------------------------------------------------------
  const $ = (id) => document.getElementById(id);

  function el(tag, className, text) {
    const e = document.createElement(tag);
    if (className) e.className = className;
    if (text !== undefined && text !== null) e.textContent = String(text);
    return e;
  }

  function svg(tag, attrs, text) {
    const e = document.createElementNS(SVG_NS, tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, String(v));  // our own names and numbers
    if (text !== undefined) e.textContent = String(text);
    return e;
  }

  function setText(node, text) {
    const t = String(text);
    if (node.textContent !== t) node.textContent = t;
  }

  const isNum = (v) => typeof v === "number" && Number.isFinite(v);
  const isObj = (v) => v !== null && typeof v === "object" && !Array.isArray(v);

  function fmt(v, digits = 4) {
    if (v === null || v === undefined) return "–";
    if (typeof v === "number") return Number.isFinite(v) ? Number(v.toPrecision(digits)).toString() : String(v);
    if (typeof v === "string") return v;
    if (typeof v === "boolean") return String(v);
    try { return JSON.stringify(v); } catch (e) { return String(v); }
  }

  const str = (v) => (typeof v === "string" ? v : (v === null || v === undefined ? "" : String(v)));
  const short = (id) => str(id).slice(0, 8);
  const safeName = (id) => short(id).replace(/[^A-Za-z0-9_-]/g, "_");
  const when = (t) => (t ? str(t).replace("T", " ").slice(0, 19) : "–");
  const runUrl = (id, suffix = "") => "/runs/" + encodeURIComponent(str(id)) + suffix;
  const clone = (v) => JSON.parse(JSON.stringify(v));

  function message(text, ok = false) {
    const m = $("message");
    m.textContent = text || "";
    m.classList.toggle("ok", ok);
  }

  // -- the API ---------------------------------------------------------------------------
  class ApiFailure extends Error {
    constructor(status, text, field) {
      super(text);
      this.status = status;
      this.field = field;
    }
  }

  async function failure(r, prefix = "") {
    let text = r.status + " " + r.statusText, field = null;
    try {
      const body = await r.json();
      if (body && body.error && body.error.message !== undefined) {
        text = r.status + ": " + str(body.error.message);
        field = typeof body.error.field === "string" ? body.error.field : null;
      }
    } catch (e) { /* not JSON */ }
    return new ApiFailure(r.status, prefix + text, field);
  }

  async function getJSON(url) {
    const r = await fetch(url, {headers: {"Accept": "application/json"}, cache: "no-store"});
    if (!r.ok) throw await failure(r, url + ": ");
    return r.json();
  }

  async function getText(url) {
    const r = await fetch(url, {cache: "no-store"});
    if (!r.ok) throw await failure(r, url + ": ");
    return r.text();
  }

  function token() {
    try { return sessionStorage.getItem(TOKEN_KEY) || ""; } catch (e) { return ""; }
  }

  // Mutating requests: always a JSON body with its Content-Type (the server's CSRF check),
  // and the API token when one is set.
  async function send(method, url, body, accept = "application/json") {
    const headers = {"Content-Type": "application/json", "Accept": accept};
    const t = token();
    if (t) headers["Authorization"] = "Bearer " + t;
    const r = await fetch(url, {method, headers, body: JSON.stringify(body === undefined ? {} : body),
      cache: "no-store", credentials: "same-origin"});
    if (!r.ok) throw await failure(r);
    return r;
  }

  async function mutate(method, url, body) {
    const r = await send(method, url, body);
    return r.status === 204 ? null : r.json();
  }

  function saveFile(text, type, name) {
    const blob = new Blob([text], {type});
    const url = URL.createObjectURL(blob);
    const a = document.createElement("a");
    a.href = url;  // a blob: URL of our own making
    a.download = name;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 60000);
  }

  // -- the token form --------------------------------------------------------------------
  function showToken() {
    $("token-form").classList.toggle("has-token", token() !== "");
  }

  function setupToken() {
    $("token-form").addEventListener("submit", (ev) => {
      ev.preventDefault();
      const t = $("token").value.trim();
      if (!/^[\x21-\x7e]*$/.test(t)) { message("the API token may only contain printable ASCII characters"); return; }
      try {
        if (t) sessionStorage.setItem(TOKEN_KEY, t); else sessionStorage.removeItem(TOKEN_KEY);
      } catch (e) { message("this browser does not allow session storage: " + e.message); return; }
      $("token").value = "";
      showToken();
      message(t ? "API token set for this browser tab" : "API token cleared", true);
    });
    $("token-clear").addEventListener("click", () => {
      try { sessionStorage.removeItem(TOKEN_KEY); } catch (e) { /* nothing stored */ }
      $("token").value = "";
      showToken();
      message("API token cleared", true);
    });
    showToken();
  }

  // -- units -----------------------------------------------------------------------------
  // A front column's unit: from the run's base-design answer (its columns), else from the
  // objective library by name (name, or name_mode).
  const knownColumns = new Map();  // column -> {kind, unit, sense}

  function unitOf(col) {
    const c = knownColumns.get(col);
    if (c && c.unit) return c.unit;
    for (const [name, q] of Object.entries(library)) {
      if (col === name || (col.startsWith(name + "_") && (q.modes || []).includes(col.slice(name.length + 1)))) {
        return str(q.unit);
      }
    }
    return "";
  }

  const withUnit = (col) => (unitOf(col) ? col + " [" + unitOf(col) + "]" : col);

  function baseOf(id) {  // the run's base design and its front's columns, fetched once
    if (!bases.has(id)) {
      bases.set(id, getJSON(runUrl(id, "/base-design")).then((info) => {
        for (const c of Array.isArray(info.columns) ? info.columns : []) {
          if (c && typeof c.column === "string" && !knownColumns.has(c.column)) knownColumns.set(c.column, c);
        }
        return info;
      }, (e) => ({error: e.message})));
    }
    return bases.get(id);
  }

  function columnsOfKind(info, kind) {
    return info && Array.isArray(info.columns)
      ? info.columns.filter((c) => c && c.kind === kind && typeof c.column === "string").map((c) => c.column) : [];
  }

  // -- the new-run form ------------------------------------------------------------------
  const form = {
    preset: () => $("f-preset"), name: () => $("f-name"), population: () => $("f-population"),
    generations: () => $("f-generations"), seed: () => $("f-seed"), json: () => $("spec-json"),
  };

  const byVariables = (spec) => isObj(spec) && isObj(spec.design_space) && Array.isArray(spec.design_space.variables);

  function numberOf(input) {  // a number input's value: a number, or undefined when empty
    const v = input.value.trim();
    if (v === "") return undefined;
    const n = Number(v);
    return Number.isFinite(n) ? n : v;  // (a non-number is sent as typed: the server names the field)
  }

  function option(value, text) {
    const o = el("option", null, text === undefined ? value : text);
    o.value = value;
    return o;
  }

  function quantitySelect(names, chosen, field) {
    const s = el("select", "q-name");
    for (const n of names) s.appendChild(option(n, n + (library[n] ? " [" + str(library[n].unit) + "]" : "")));
    if (chosen !== undefined && !names.includes(chosen)) s.appendChild(option(str(chosen)));
    s.value = chosen === undefined ? names[0] : str(chosen);
    s.dataset.field = field;
    return s;
  }

  function modeSelect(name, chosen, field) {
    const s = el("select", "q-mode");
    const modes = library[name] ? library[name].modes : [];
    s.appendChild(option("", "default"));
    for (const m of modes) s.appendChild(option(m));
    if (chosen && !modes.includes(chosen)) s.appendChild(option(str(chosen)));
    s.value = chosen ? str(chosen) : "";
    s.dataset.field = field;
    return s;
  }

  function quantityNames(spec) {
    const all = Object.keys(library);
    return byVariables(spec) ? all : all.filter((n) => library[n].thesis);
  }

  function objectiveRow(spec, i, o, limit) {
    const where = (limit ? "constraints.limits." : "objectives.") + i;
    const row = el("div", "q-row " + (limit ? "limit" : "objective"));
    row.dataset.index = String(i);
    const name = quantitySelect(quantityNames(spec), isObj(o) ? o.name : undefined, where + ".name");
    const mode = modeSelect(name.value, isObj(o) ? o.mode : undefined, where + ".mode");
    name.addEventListener("change", () => {
      mode.replaceWith(modeSelect(name.value, undefined, where + ".mode"));
      row._mode = row.querySelector("select.q-mode");
    });
    row.append(name, mode);
    row._name = name;
    row._mode = mode;
    if (limit) {
      for (const bound of ["min", "max"]) {
        const input = el("input", "q-" + bound);
        input.type = "number";
        input.step = "any";
        input.placeholder = bound;
        input.dataset.field = where + "." + bound;
        if (isObj(o) && o[bound] !== undefined && o[bound] !== null) input.value = str(o[bound]);
        row.appendChild(input);
        row["_" + bound] = input;
      }
    }
    const remove = el("button", "remove", "remove");
    remove.type = "button";
    remove.addEventListener("click", () => { row.remove(); formChanged(); });
    const err = el("span", "field-error");
    err.dataset.for = where;
    row.append(remove, err);
    return row;
  }

  function setValue(input, v) {
    input.value = v === undefined || v === null ? "" : str(v);
  }

  // Show a spec in the form's fields (the JSON box is the whole spec).
  function formFromSpec(spec) {
    if (!isObj(spec)) return;
    const a = isObj(spec.algorithm) ? spec.algorithm : {};
    setValue(form.name(), spec.name);
    setValue(form.population(), a.population);
    setValue(form.generations(), a.generations);
    setValue(form.seed(), a.seed);
    const objectives = Array.isArray(spec.objectives) ? spec.objectives : [];
    $("objective-rows").replaceChildren(...objectives.map((o, i) => objectiveRow(spec, i, o, false)));
    const c = isObj(spec.constraints) ? spec.constraints : {};
    $("f-cycle-reachable").checked = c.cycle_reachable !== false;
    setValue($("f-workspace-ratio"), "workspace_min_ratio" in c ? c.workspace_min_ratio : 0.9);
    setValue($("f-frequency-min"), c.frequency_min_hz);
    const limits = Array.isArray(c.limits) ? c.limits : [];
    $("limit-rows").replaceChildren(...limits.map((o, i) => objectiveRow(spec, i, o, true)));
    const vars = byVariables(spec);
    document.querySelectorAll(".named-only").forEach((e) => { e.hidden = vars; });
    document.querySelectorAll(".variables-only").forEach((e) => { e.hidden = !vars; });
  }

  function parseJSONBox() {
    const text = form.json().value;
    try {
      const spec = JSON.parse(text);
      if (!isObj(spec)) return {error: "the run spec must be a JSON object"};
      return {spec};
    } catch (e) {
      return {error: "not valid JSON: " + e.message};
    }
  }

  let lastGood = {};

  // The form's fields written into the spec of the JSON box (its other fields kept as edited).
  function specFromForm() {
    const parsed = parseJSONBox();
    const spec = parsed.spec ? parsed.spec : clone(lastGood);
    const set = (obj, key, v) => { if (v === undefined) delete obj[key]; else obj[key] = v; };
    const name = form.name().value;
    set(spec, "name", name === "" ? undefined : name);
    spec.algorithm = isObj(spec.algorithm) ? spec.algorithm : {};
    set(spec.algorithm, "population", numberOf(form.population()));
    set(spec.algorithm, "generations", numberOf(form.generations()));
    set(spec.algorithm, "seed", numberOf(form.seed()));
    const old = Array.isArray(spec.objectives) ? spec.objectives : [];
    spec.objectives = [...$("objective-rows").children].map((row, i) => {
      const o = isObj(old[i]) && old[i].name === row._name.value ? old[i] : {};
      const out = {...o, name: row._name.value};
      if (row._mode.value) out.mode = row._mode.value; else delete out.mode;
      return out;
    });
    spec.constraints = isObj(spec.constraints) ? spec.constraints : {};
    const c = spec.constraints;
    c.cycle_reachable = $("f-cycle-reachable").checked;
    if (byVariables(spec)) {
      const oldLimits = Array.isArray(c.limits) ? c.limits : [];
      const limits = [...$("limit-rows").children].map((row, i) => {
        const o = isObj(oldLimits[i]) && oldLimits[i].name === row._name.value ? oldLimits[i] : {};
        const out = {...o, name: row._name.value};
        if (row._mode.value) out.mode = row._mode.value; else delete out.mode;
        set(out, "min", numberOf(row._min));
        set(out, "max", numberOf(row._max));
        return out;
      });
      set(c, "limits", limits.length || "limits" in c ? limits : undefined);
    } else {
      const ratio = numberOf($("f-workspace-ratio"));
      c.workspace_min_ratio = ratio === undefined ? null : ratio;
      set(c, "frequency_min_hz", numberOf($("f-frequency-min")));
    }
    return spec;
  }

  function writeJSON(spec) {
    lastGood = clone(spec);
    form.json().value = JSON.stringify(spec, null, 2);
    showJSONError("");
  }

  function showJSONError(text) {
    const e = $("json-error");
    setText(e, text);
    form.json().classList.toggle("invalid", Boolean(text));
  }

  function formChanged() {
    clearFieldErrors();
    writeJSON(specFromForm());
  }

  function presetChanged() {
    const name = form.preset().value;
    const spec = clone(isObj(presets[name]) ? presets[name] : {});
    formFromSpec(spec);
    writeJSON(spec);
    clearFieldErrors();
  }

  function clearFieldErrors() {
    document.querySelectorAll("#run-form .field-error").forEach((e) => { e.textContent = ""; });
    document.querySelectorAll("#run-form .invalid").forEach((e) => e.classList.remove("invalid"));
  }

  // The error beside the field it names: the span for the field itself or the nearest field
  // above it (objectives.1.mode: its objective's row), else the first field under it
  // (algorithm: the population), else the JSON box.
  function showFieldError(field, text) {
    const spans = [...document.querySelectorAll("#run-form .field-error")].filter((s) => s.dataset.for);
    let best = null;
    if (field) {
      for (const s of spans) {
        const f = s.dataset.for;
        if ((field === f || field.startsWith(f + ".")) && (!best || f.length > best.dataset.for.length)) best = s;
      }
      if (!best) best = spans.find((s) => s.dataset.for.startsWith(field + ".")) || null;
    }
    const target = best || $("json-error");
    setText(target, text);
    target.classList.add("shown");
    if (best) {
      const input = document.querySelector(`#run-form [data-field="${CSS.escape(best.dataset.for)}"]`)
        || (best.parentElement && best.parentElement.querySelector("input, select"));
      if (input) input.classList.add("invalid");
    } else {
      form.json().classList.add("invalid");
    }
    return target;
  }

  async function submitRun(ev) {
    ev.preventDefault();
    clearFieldErrors();
    showJSONError("");
    const parsed = parseJSONBox();
    if (parsed.error) { showJSONError(parsed.error); return; }
    const button = $("submit-run");
    button.disabled = true;
    try {
      const created = await mutate("POST", "/runs", parsed.spec);
      message("run " + short(created.id) + " queued", true);
      selected = null;
      select(str(created.id));
    } catch (e) {
      if (e.status === 422 || e.status === 413) showFieldError(e.field, e.message);
      else message("the run was not started: " + e.message);
    } finally {
      button.disabled = false;
    }
  }

  async function setupForm() {
    try {
      const [p, o] = await Promise.all([getJSON("/presets"), getJSON("/objectives")]);
      presets = isObj(p.runs) ? p.runs : {};
      library = isObj(o.objectives) ? o.objectives : {};
    } catch (e) {
      message("the presets could not be loaded: " + e.message);
    }
    const names = Object.keys(presets);
    form.preset().replaceChildren(...names.map((n) => {
      const spec = presets[n];
      const robot = isObj(spec) && typeof spec.robot === "string" ? spec.robot : "SMG";
      return option(n, n + " (" + robot + ")");
    }));
    if (names.includes("thesis")) form.preset().value = "thesis";
    form.preset().addEventListener("change", presetChanged);
    $("reset-spec").addEventListener("click", presetChanged);
    for (const id of ["f-name", "f-population", "f-generations", "f-seed", "f-workspace-ratio", "f-frequency-min"]) {
      $(id).addEventListener("input", formChanged);
    }
    for (const id of ["objective-rows", "limit-rows"]) {
      $(id).addEventListener("change", formChanged);
      $(id).addEventListener("input", formChanged);
    }
    $("f-cycle-reachable").addEventListener("change", formChanged);
    $("add-objective").addEventListener("click", () => {
      const spec = specFromForm();
      $("objective-rows").appendChild(objectiveRow(spec, $("objective-rows").children.length, undefined, false));
      formChanged();
    });
    $("add-limit").addEventListener("click", () => {
      const spec = specFromForm();
      $("limit-rows").appendChild(objectiveRow(spec, $("limit-rows").children.length, {max: 1}, true));
      formChanged();
    });
    form.json().addEventListener("input", () => {
      const parsed = parseJSONBox();
      if (parsed.error) { showJSONError(parsed.error); return; }
      showJSONError("");
      lastGood = clone(parsed.spec);
      formFromSpec(parsed.spec);
    });
    $("run-form").addEventListener("submit", submitRun);
    presetChanged();
  }

  // -- the runs table --------------------------------------------------------------------
  function makeRow(id) {
    const tr = el("tr", "run");
    tr.dataset.id = id;
    const cells = {};
    for (const name of ["compare", "id", "name", "status", "progress", "generation", "evaluations", "hypervolume",
      "created", "actions"]) {
      cells[name] = el("td", name);
      tr.appendChild(cells[name]);
    }
    cells.id.title = id;
    const tick = el("input", "compare");
    tick.type = "checkbox";
    tick.title = "show this run's front on the plot";
    tick.checked = compared.has(id);
    tick.addEventListener("click", (ev) => ev.stopPropagation());
    tick.addEventListener("change", () => {
      if (tick.checked) compared.add(id); else compared.delete(id);
      updateFronts();
    });
    cells.compare.addEventListener("click", (ev) => ev.stopPropagation());
    cells.compare.appendChild(tick);
    const status = el("span", "status");
    const error = el("span", "error");
    cells.status.append(status, error);
    const bar = el("progress", "bar");
    bar.max = 100;
    bar.value = 0;
    const pct = el("span", "pct");
    cells.progress.append(bar, " ", pct);
    const cancel = el("button", "cancel", "cancel");
    cancel.type = "button";
    const del = el("button", "delete", "delete");
    del.type = "button";
    cells.actions.append(cancel, del);
    cancel.addEventListener("click", (ev) => { ev.stopPropagation(); cancelRun(id, cancel); });
    del.addEventListener("click", (ev) => { ev.stopPropagation(); deleteRun(id, del); });
    tr.addEventListener("click", () => select(id));
    tr._parts = {cells, status, error, bar, pct, cancel, del, tick};
    return tr;
  }

  function fillRow(tr, run) {
    const p = tr._parts;
    setText(p.cells.id, short(run.id));
    setText(p.cells.name, str(run.name));
    const status = str(run.status);
    setText(p.status, status);
    p.status.className = "status " + (STATUSES.has(status) ? "status-" + status : "status-unknown");
    setText(p.error, str(run.error));
    p.error.hidden = !run.error;
    let frac = Number(run.progress);
    frac = Number.isFinite(frac) ? Math.min(1, Math.max(0, frac)) : 0;
    const pct = Math.round(100 * frac);
    p.bar.value = pct;
    setText(p.pct, pct + "%");
    setText(p.cells.generation, fmt(run.generation) + "/" + fmt(run.generations));
    setText(p.cells.evaluations, fmt(run.evaluations, 12));
    setText(p.cells.hypervolume, fmt(run.hypervolume));
    setText(p.cells.created, when(run.created_at));
    const done = TERMINAL.has(status);
    p.cancel.disabled = done || Boolean(run.cancel_requested);
    setText(p.cancel, run.cancel_requested && !done ? "cancelling…" : "cancel");
    tr.classList.toggle("selected", run.id === selected);
  }

  function renderRuns(data) {
    const runs = Array.isArray(data.runs) ? data.runs.filter((r) => r && typeof r.id === "string") : [];
    setText($("summary"), fmt(data.total) + " run(s)" + (runs.length < data.total ? ", the newest " + runs.length
      + " shown" : ""));
    const body = document.querySelector("#runs tbody");
    const seen = new Set();
    runs.forEach((run, i) => {
      seen.add(run.id);
      runsById.set(run.id, run);
      let tr = rowsById.get(run.id);
      if (!tr) {
        tr = makeRow(run.id);
        rowsById.set(run.id, tr);
      }
      fillRow(tr, run);
      if (body.children[i] !== tr) body.insertBefore(tr, body.children[i] || null);  // move only when out of place
    });
    for (const [id, tr] of rowsById) {
      if (!seen.has(id)) {
        tr.remove();
        rowsById.delete(id);
        runsById.delete(id);
        if (compared.delete(id)) fronts.delete(id);
      }
    }
    return runs;
  }

  async function cancelRun(id, button) {
    button.disabled = true;
    try {
      const run = await mutate("POST", runUrl(id, "/cancel"));
      message("run " + short(id) + ": " + str(run && run.status) + (run && run.cancel_requested ? " (cancel requested)"
        : ""), true);
    } catch (e) {
      button.disabled = false;
      message("cancel of run " + short(id) + " failed: " + e.message);
    }
    refresh();
  }

  // Delete asks twice (a second click within 5 s), without a modal dialog.
  async function deleteRun(id, button) {
    if (!button.classList.contains("armed")) {
      button.classList.add("armed");
      button.textContent = "really delete?";
      setTimeout(() => { button.classList.remove("armed"); button.textContent = "delete"; }, 5000);
      return;
    }
    button.disabled = true;
    try {
      await mutate("DELETE", runUrl(id));
      message("run " + short(id) + " deleted", true);
      compared.delete(id);
      fronts.delete(id);
      if (selected === id) deselect();
    } catch (e) {
      message("delete of run " + short(id) + " failed: " + e.message);
    } finally {
      button.disabled = false;
      button.classList.remove("armed");
      button.textContent = "delete";
    }
    refresh();
  }

  // -- the selected run ------------------------------------------------------------------
  function select(id) {
    if (selected === id) return;
    selected = id;
    drawnKey = null;
    history = [];
    axisX = axisY = null;
    setText($("detail"), "hover a point of the front");
    for (const [rid, tr] of rowsById) tr.classList.toggle("selected", rid === id);
    refresh();
  }

  function deselect() {
    selected = null;
    drawnKey = null;
    history = [];
    stopWatching();
    $("run-info").hidden = true;
    $("run-fields").dataset.shown = "";
    setText($("detail"), "select a run, then hover a point");
    setText($("history-title"), "History");
    setText($("convergence-title"), "Convergence");
    setText($("parallel-title"), "Design variables of the front");
    $("convergence").replaceChildren();
    $("parallel").replaceChildren();
    document.querySelector("#history thead tr").replaceChildren();
    document.querySelector("#history tbody").replaceChildren();
    updateFronts();
  }

  function showInfo(run) {
    const fields = [
      ["id", run.id], ["name", run.name], ["status", run.status], ["error", run.error],
      ["generation", fmt(run.generation) + " of " + fmt(run.generations)], ["evaluations", fmt(run.evaluations, 12)],
      ["hypervolume", fmt(run.hypervolume, 6)], ["attempts", fmt(run.attempts)], ["worker", run.worker],
      ["created", when(run.created_at)], ["started", when(run.started_at)], ["finished", when(run.finished_at)],
      ["updated", when(run.updated_at)],
    ];
    const dl = $("run-fields");
    const key = JSON.stringify(fields);
    if (dl.dataset.shown === key) return;  // unchanged: leave the nodes (and any selection of their text) alone
    dl.dataset.shown = key;
    const nodes = [];
    for (const [label, value] of fields) {
      if (label === "error" && !value) continue;
      nodes.push(el("dt", null, label), el("dd", "field-" + label, value === null || value === undefined ? "–"
        : fmt(value)));
    }
    dl.replaceChildren(...nodes);
    $("run-info").hidden = false;
  }

  const stateKey = (run) => JSON.stringify([run.id, run.status, run.generation, run.updated_at]);

  async function frontOf(run) {  // the run's front, fetched again only when the run has changed
    const key = stateKey(run);
    const have = fronts.get(run.id);
    if (have && have.key === key) return have;
    const data = await getJSON(runUrl(run.id, "/front"));
    const entry = {key, front: Array.isArray(data.front) ? data.front : [], generation: data.generation};
    fronts.set(run.id, entry);
    return entry;
  }

  async function refreshSelected(runs) {
    const id = selected;
    if (id === null) return;
    let run = runs.find((r) => r.id === id);
    if (!run) {  // older than the listed page, or deleted
      try {
        run = await getJSON(runUrl(id));
        runsById.set(id, run);
      } catch (e) {
        if (e.status === 404 && selected === id) { deselect(); message("run " + short(id) + " no longer exists"); }
        return;
      }
    }
    if (selected !== id) return;
    showInfo(run);
    watch(run);
    const key = stateKey(run);
    if (key === drawnKey) return;
    const [, hist] = await Promise.all([frontOf(run), getJSON(runUrl(id, "/history"))]);
    if (selected !== id) return;
    history = Array.isArray(hist.history) ? hist.history : [];
    drawnKey = key;
    drawHistory(id, history);
    drawConvergence(id, history);
    await updateFronts();
    baseOf(id).then(() => { if (selected === id) { drawConvergence(id, history); updateFronts(); } });
  }

  // -- live progress: the selected run's event stream ------------------------------------
  let events = null, eventsFor = null;

  function stopWatching() {
    if (events) events.close();
    events = null;
    eventsFor = null;
    delete $("convergence").dataset.live;
  }

  function watch(run) {
    if (TERMINAL.has(str(run.status))) {
      if (eventsFor === run.id) stopWatching();
      return;
    }
    if (eventsFor === run.id && events) return;
    stopWatching();
    const id = run.id;
    eventsFor = id;
    events = new EventSource(runUrl(id, "/events"));
    $("convergence").dataset.live = "1";
    const update = (ev, end) => {
      if (selected !== id) return;
      let view = null;
      try { view = JSON.parse(ev.data); } catch (e) { /* ignored */ }
      if (view && typeof view.id === "string" && rowsById.has(view.id)) {
        runsById.set(view.id, view);
        fillRow(rowsById.get(view.id), view);
      }
      if (end) stopWatching();
      refresh();
    };
    events.addEventListener("progress", (ev) => update(ev, false));
    events.addEventListener("end", (ev) => update(ev, true));
    events.addEventListener("error", () => {
      if (events && events.readyState === EventSource.CLOSED) stopWatching();  // polling goes on
    });
  }

  // -- the fronts plot (the selected run and the ticked ones) ---------------------------
  function plotted() {  // [{id, entry}] of the runs on the plot, the selected one first
    const ids = [];
    if (selected !== null) ids.push(selected);
    for (const id of rowsById.keys()) if (compared.has(id) && !ids.includes(id)) ids.push(id);
    return ids.filter((id) => fronts.has(id)).map((id) => ({id, entry: fronts.get(id)}));
  }

  async function updateFronts() {
    const want = [...compared].filter((id) => runsById.has(id));
    await Promise.all(want.map((id) => frontOf(runsById.get(id)).catch(() => null)));
    const infos = await Promise.all(plotted().map(({id}) => baseOf(id)));
    drawFronts(infos);
    drawParallel();
  }

  function numericColumns(series) {
    const cols = [];
    const seen = new Set();
    for (const {entry} of series) {
      for (const r of entry.front) {
        if (!isObj(r)) continue;
        for (const [k, v] of Object.entries(r)) {
          if (k !== "design" && isNum(v) && !seen.has(k)) { seen.add(k); cols.push(k); }
        }
      }
    }
    return cols;
  }

  function chooseAxes(cols, infos) {
    const objectives = [];
    for (const info of infos) for (const c of columnsOfKind(info, "objective")) if (!objectives.includes(c)) {
      objectives.push(c);
    }
    const usable = objectives.filter((c) => cols.includes(c));
    const defaults = usable.length >= 2 ? usable
      : (cols.includes("kappa_t_pose") && cols.includes("kappa_r_pose") ? ["kappa_t_pose", "kappa_r_pose"] : cols);
    const ordered = [...usable, ...cols.filter((c) => !usable.includes(c))];
    const x = cols.includes(axisX) ? axisX : defaults[0];
    let y = cols.includes(axisY) ? axisY : defaults.find((c) => c !== x);
    if (y === undefined) y = x;
    return {ordered, x, y};
  }

  function fillAxisSelect(select, ordered, chosen) {
    const key = JSON.stringify(ordered.map(withUnit));
    if (select.dataset.options !== key) {
      select.dataset.options = key;
      select.replaceChildren(...ordered.map((c) => option(c, withUnit(c))));
    }
    if (chosen !== undefined) select.value = chosen;
  }

  function scale(values, lo, hi) {
    let a = Math.min(...values), b = Math.max(...values);
    const pad = (b - a) * 0.08 || Math.abs(a) * 0.05 || 1;
    a -= pad;
    b += pad;
    return (v) => lo + (v - a) / (b - a) * (hi - lo);
  }

  function ticks(values) {
    const a = Math.min(...values), b = Math.max(...values);
    return a === b ? [a] : [a, (a + b) / 2, b];
  }

  function tickText(v, values) {  // enough digits to tell the ticks of a narrow range apart
    const a = Math.min(...values), b = Math.max(...values);
    const span = b - a, size = Math.max(Math.abs(a), Math.abs(b));
    const digits = span > 0 && size > 0 ? Math.min(12, Math.max(4, Math.ceil(Math.log10(size / span)) + 2)) : 4;
    return fmt(v, digits);
  }

  function drawFronts(infos) {
    const series = plotted();
    const plot = $("plot");
    const W = 640, H = 420, m = {l: 78, r: 20, t: 15, b: 48};
    const cols = numericColumns(series);
    const {ordered, x, y} = chooseAxes(cols, infos || []);
    fillAxisSelect($("axis-x"), ordered, x);
    fillAxisSelect($("axis-y"), ordered, y);
    const sel = series.find((s) => s.id === selected);
    if (sel) {
      const n = sel.entry.front.length;
      const skipped = n - sel.entry.front.filter((r) => isObj(r) && isNum(r[x]) && isNum(r[y])).length;
      setText($("front-title"), "Pareto front of run " + short(selected) + " (" + n + " design(s)"
        + (skipped ? ", " + skipped + " not plottable" : "") + ", generation " + fmt(sel.entry.generation) + ")"
        + (series.length > 1 ? " and " + (series.length - 1) + " compared run(s)" : ""));
    } else {
      setText($("front-title"), series.length ? "Pareto fronts of " + series.length + " run(s)" : "Pareto front");
    }
    const nodes = [
      svg("line", {class: "axis", x1: m.l, y1: H - m.b, x2: W - m.r, y2: H - m.b}),
      svg("line", {class: "axis", x1: m.l, y1: m.t, x2: m.l, y2: H - m.b}),
      svg("text", {class: "label", x: (W + m.l) / 2, y: H - 8, "text-anchor": "middle"}, x ? withUnit(x) : ""),
      svg("text", {class: "label", x: 16, y: H / 2, "text-anchor": "middle", transform: `rotate(-90 16 ${H / 2})`},
        y ? withUnit(y) : ""),
    ];
    const pts = [];
    series.forEach((s, k) => s.entry.front.forEach((r, i) => {
      if (isObj(r) && isNum(r[x]) && isNum(r[y])) pts.push({k, id: s.id, i, r});
    }));
    const legend = [];
    if (pts.length) {
      const sx = scale(pts.map((p) => p.r[x]), m.l, W - m.r), sy = scale(pts.map((p) => p.r[y]), H - m.b, m.t);
      for (const v of ticks(pts.map((p) => p.r[x]))) {
        nodes.push(svg("line", {class: "tick", x1: sx(v), y1: H - m.b, x2: sx(v), y2: H - m.b + 5}),
          svg("text", {x: sx(v), y: H - m.b + 18, "text-anchor": "middle"}, tickText(v, pts.map((p) => p.r[x]))));
      }
      for (const v of ticks(pts.map((p) => p.r[y]))) {
        nodes.push(svg("line", {class: "tick", x1: m.l - 5, y1: sy(v), x2: m.l, y2: sy(v)}),
          svg("text", {x: m.l - 7, y: sy(v) + 4, "text-anchor": "end"}, tickText(v, pts.map((p) => p.r[y]))));
      }
      const groups = series.map((s, k) => {
        const g = svg("g", {class: "series", "data-series": String(k)});
        g.dataset.run = s.id;
        return g;
      });
      for (const p of pts) {
        const c = svg("circle", {class: "pt", cx: sx(p.r[x]), cy: sy(p.r[y]), r: p.id === selected ? 6 : 5,
          fill: PALETTE[p.k % PALETTE.length], tabindex: 0});
        c.dataset.index = String(p.i);
        c.dataset.run = p.id;
        if (inspected && inspected.run === p.id && inspected.index === p.i) c.classList.add("inspected");
        c.appendChild(svg("title", {}, "design " + p.i + " of run " + short(p.id) + ": " + x + " " + fmt(p.r[x])
          + ", " + y + " " + fmt(p.r[y])));
        c.addEventListener("mouseenter", () => showDetail(p.id, p.i));
        c.addEventListener("focus", () => showDetail(p.id, p.i));
        c.addEventListener("click", () => inspect(p.id, p.i));
        c.addEventListener("keydown", (ev) => {
          if (ev.key === "Enter" || ev.key === " ") { ev.preventDefault(); inspect(p.id, p.i); }
        });
        groups[p.k].appendChild(c);
      }
      nodes.push(...groups);
    } else {
      nodes.push(svg("text", {x: W / 2, y: H / 2, "text-anchor": "middle", class: "label"},
        series.some((s) => s.entry.front.length) ? "no plottable designs" : "no designs yet"));
    }
    series.forEach((s, k) => {
      const run = runsById.get(s.id);
      const li = el("li", "legend-item");
      li.dataset.run = s.id;
      li.append(el("span", "swatch c" + (k % PALETTE.length)),
        el("span", null, short(s.id) + " " + str(run && run.name) + " (" + s.entry.front.length + ")"));
      legend.push(li);
    });
    $("legend").replaceChildren(...legend);
    plot.replaceChildren(...nodes);
  }

  function rowOf(id, i) {
    const entry = fronts.get(id);
    return entry && i in entry.front ? entry.front[i] : undefined;
  }

  function showDetail(id, i) {
    const r = rowOf(id, i);
    if (!isObj(r)) return;
    const lines = ["design " + i + " of run " + short(id) + " (click to inspect)"];
    for (const [k, v] of Object.entries(r)) {
      if (k === "design" && isObj(v)) lines.push(k.padEnd(20) + " " + str(v.name) + " (design data)");
      else lines.push(k.padEnd(20) + " " + fmt(v, 6));
    }
    $("detail").textContent = lines.join("\n");
  }

  // -- inspecting a design ---------------------------------------------------------------
  const SVG_TAGS = new Set(["svg", "g", "path", "line", "polyline", "polygon", "circle", "ellipse", "rect", "text",
    "tspan", "title", "desc"]);

  function scrub(node) {  // only drawing elements and plain attributes are kept
    for (const child of [...node.children]) {
      if (child.namespaceURI !== SVG_NS || !SVG_TAGS.has(child.localName)) child.remove();
      else scrub(child);
    }
    for (const a of [...node.attributes]) {
      const n = a.name.toLowerCase();
      if (n.startsWith("on") || n === "style" || n.endsWith("href") || n === "src" || n.startsWith("xmlns:")) {
        node.removeAttribute(a.name);
      }
    }
  }

  function svgFromServer(text) {
    const doc = new DOMParser().parseFromString(text, "image/svg+xml");
    const root = doc.documentElement;
    if (!root || root.namespaceURI !== SVG_NS || root.localName !== "svg"
      || doc.getElementsByTagName("parsererror").length) {
      throw new Error("the drawing is not an SVG document");
    }
    scrub(root);
    const node = document.importNode(root, true);
    node.setAttribute("class", "drawing");
    return node;
  }

  function inspect(id, i) {
    const row = rowOf(id, i);
    if (!isObj(row)) return;
    const seq = ++inspectSeq;
    inspected = {run: id, index: i, row};
    const box = $("inspect");
    box.hidden = false;
    box.dataset.run = id;
    box.dataset.member = String(i);
    delete box.dataset.downloaded;
    box.dataset.drawing = "loading";
    box.dataset.cycle = "loading";
    const design = isObj(row.design) ? row.design : null;
    setText($("inspect-title"), "Design " + i + " of run " + short(id) + (design ? ": " + str(design.name) : ""));
    $("dl-design").disabled = !design;
    document.querySelectorAll("circle.pt.inspected").forEach((c) => c.classList.remove("inspected"));
    document.querySelectorAll("#plot circle.pt").forEach((c) => {
      if (c.dataset.run === id && c.dataset.index === String(i)) c.classList.add("inspected");
    });
    drawParallel();
    showValues(row, null);
    baseOf(id).then((info) => { if (seq === inspectSeq) showValues(row, info); });
    $("cycle-plot").replaceChildren();
    setText($("cycle-title"), "Along the test cycle, against the base design");
    if (!design) {
      $("drawing").replaceChildren(el("span", "muted", "this front row carries no design data"));
      box.dataset.drawing = box.dataset.cycle = "none";
      return;
    }
    $("drawing").replaceChildren(el("span", "muted", "drawing…"));
    send("POST", "/draw", {design}, "image/svg+xml").then((r) => r.text()).then((text) => {
      if (seq !== inspectSeq) return;
      $("drawing").replaceChildren(svgFromServer(text));
      box.dataset.drawing = "ok";
    }).catch((e) => {
      if (seq !== inspectSeq) return;
      $("drawing").replaceChildren(el("span", "error", "no drawing: " + e.message));
      box.dataset.drawing = "error";
    });
    const mine = send("POST", "/cycle", {design, samples: CYCLE_SAMPLES}).then((r) => r.json());
    const base = baseOf(id).then((info) => {
      if (info.error || !isObj(info.design)) return {error: info.error || "no base design"};
      return baseCycle(id, info.design);
    });
    Promise.all([mine, base]).then(([a, b]) => {
      if (seq !== inspectSeq) return;
      drawCycle(a, b.error ? null : b, str(design.name));
      box.dataset.cycle = "ok";
    }).catch((e) => {
      if (seq !== inspectSeq) return;
      $("cycle-plot").replaceChildren(svg("text", {x: 20, y: 30, class: "label"}, "no cycle: " + e.message));
      box.dataset.cycle = "error";
    });
  }

  const baseCycles = new Map();  // run id -> Promise of its base design's cycle

  function baseCycle(id, design) {
    if (!baseCycles.has(id)) {
      const p = send("POST", "/cycle", {design, samples: CYCLE_SAMPLES}).then((r) => r.json());
      p.catch(() => baseCycles.delete(id));
      baseCycles.set(id, p);
    }
    return baseCycles.get(id);
  }

  function showValues(row, info) {
    const kinds = new Map();
    if (info && Array.isArray(info.columns)) for (const c of info.columns) if (c) kinds.set(c.column, c);
    const groups = {variable: [], objective: [], constraint: [], derived: [], other: []};
    for (const [k, v] of Object.entries(row)) {
      if (k === "design") continue;
      const c = kinds.get(k);
      groups[c && groups[c.kind] ? c.kind : "other"].push([k, v, c]);
    }
    const titles = {variable: "design variables", objective: "objectives", constraint: "constraints",
      derived: "derived", other: info ? "other columns" : "columns"};
    const body = [];
    for (const [kind, items] of Object.entries(groups)) {
      if (!items.length) continue;
      const head = el("tr", "group");
      const th = el("th", null, titles[kind]);
      th.colSpan = 3;
      head.appendChild(th);
      body.push(head);
      for (const [k, v, c] of items) {
        const tr = el("tr", "value " + kind);
        tr.dataset.column = k;
        const sense = c && c.sense ? (c.sense === "max" ? " ↑" : " ↓") : "";
        tr.append(el("td", "name", k + sense), el("td", "num", fmt(v, 6)), el("td", "unit", (c && c.unit) || unitOf(k)));
        body.push(tr);
      }
    }
    document.querySelector("#inspect-values tbody").replaceChildren(...body);
  }

  function segments(xs, ys, sx, sy) {  // a path through the finite points, broken at the others
    let d = "", pen = false;
    xs.forEach((t, j) => {
      const v = ys[j];
      if (isNum(t) && isNum(v)) {
        d += (pen ? " L " : " M ") + sx(t).toFixed(1) + " " + sy(v).toFixed(1);
        pen = true;
      } else {
        pen = false;
      }
    });
    return d.trim();
  }

  function drawCycle(mine, base, name) {
    const plot = $("cycle-plot");
    const W = 640, PH = 140, m = {l: 78, r: 16, t: 22, b: 20};
    const panels = [["kappa_t", "κ_t [N]"], ["kappa_r", "κ_r [N·m]"], ["frequency", "lowest frequency [Hz]"]];
    const nodes = [];
    const t = Array.isArray(mine.t) ? mine.t : [];
    panels.forEach(([key, label], p) => {
      const top = p * PH + 8;
      const a = Array.isArray(mine[key]) ? mine[key] : [];
      const b = base && Array.isArray(base[key]) ? base[key] : [];
      const all = [...a, ...b].filter(isNum);
      const g = svg("g", {class: "cycle-panel"});
      g.dataset.quantity = key;
      g.appendChild(svg("text", {class: "label", x: m.l, y: top + 14}, label));
      g.appendChild(svg("line", {class: "axis", x1: m.l, y1: top + PH - m.b, x2: W - m.r, y2: top + PH - m.b}));
      g.appendChild(svg("line", {class: "axis", x1: m.l, y1: top + m.t, x2: m.l, y2: top + PH - m.b}));
      if (all.length && t.length) {
        const sx = scale([Math.min(...t), Math.max(...t)], m.l, W - m.r);
        const sy = scale(all, top + PH - m.b, top + m.t);
        for (const v of ticks(all)) {
          g.appendChild(svg("text", {x: m.l - 6, y: sy(v) + 4, "text-anchor": "end"}, tickText(v, all)));
        }
        if (b.length) g.appendChild(svg("path", {class: "cyc-base", d: segments(t, b, sx, sy), fill: "none"}));
        g.appendChild(svg("path", {class: "cyc-design", d: segments(t, a, sx, sy), fill: "none"}));
        if (p === panels.length - 1) {
          for (const v of ticks(t)) {
            g.appendChild(svg("text", {x: sx(v), y: top + PH - m.b + 14, "text-anchor": "middle"}, fmt(v) + " s"));
          }
        }
      } else {
        g.appendChild(svg("text", {x: W / 2, y: top + PH / 2, "text-anchor": "middle"}, "out of reach"));
      }
      nodes.push(g);
    });
    const ly = panels.length * PH + 14;
    nodes.push(svg("line", {class: "cyc-design", x1: m.l, y1: ly, x2: m.l + 24, y2: ly}),
      svg("text", {x: m.l + 30, y: ly + 4}, name || "this design"),
      svg("line", {class: "cyc-base", x1: m.l + 260, y1: ly, x2: m.l + 284, y2: ly}),
      svg("text", {x: m.l + 290, y: ly + 4}, base ? "base: " + str(base.design) : "base design unavailable"));
    plot.replaceChildren(...nodes);
    setText($("cycle-title"), "Along the test cycle (" + t.length + " instants), against the base design");
  }

  function setupInspect() {
    const box = $("inspect");
    $("dl-design").addEventListener("click", () => {
      if (!inspected || !isObj(inspected.row.design)) return;
      saveFile(JSON.stringify(inspected.row.design, null, 1), "application/json",
        "design-" + safeName(inspected.run) + "-" + inspected.index + ".json");
      box.dataset.downloaded = "design";
    });
    $("dl-row").addEventListener("click", () => {
      if (!inspected) return;
      saveFile(JSON.stringify({run: inspected.run, member: inspected.index, row: inspected.row}, null, 1),
        "application/json", "row-" + safeName(inspected.run) + "-" + inspected.index + ".json");
      box.dataset.downloaded = "row";
    });
    for (const [id, format, type] of [["dl-front-csv", "csv", "text/csv"], ["dl-front-json", "json",
      "application/json"]]) {
      $(id).addEventListener("click", async () => {
        if (!inspected) return;
        const run = inspected.run;
        try {
          const text = await getText(runUrl(run, "/front?format=" + format));
          saveFile(text, type, "front-" + safeName(run) + "." + format);
          box.dataset.downloaded = "front-" + format;
        } catch (e) {
          message("the front of run " + short(run) + " could not be downloaded: " + e.message);
        }
      });
    }
  }

  // -- parallel coordinates of the selected run's front ----------------------------------
  function drawParallel() {
    const plot = $("parallel");
    const entry = selected !== null ? fronts.get(selected) : null;
    if (!entry) { plot.replaceChildren(); return; }
    const rows = entry.front.filter(isObj);
    const infoPromise = bases.get(selected);
    const finish = (info) => {
      if (!fronts.has(selected) || fronts.get(selected) !== entry) return;
      let vars = columnsOfKind(info, "variable");
      const objs = columnsOfKind(info, "objective");
      const present = (c) => rows.some((r) => r[c] !== undefined && r[c] !== null);
      if (!vars.length) {  // without the spec: every numeric column but the plotted objectives
        vars = numericColumns([{entry}]).filter((c) => !objs.includes(c));
      }
      const axes = [...vars.filter(present).map((c) => [c, "variable"]), ...objs.filter(present).map((c) => [c,
        "objective"])];
      setText($("parallel-title"), "Design variables of the front of run " + short(selected) + " (" + rows.length
        + " design(s), " + vars.filter(present).length + " variable(s))");
      const W = 960, H = 320, m = {l: 50, r: 50, t: 40, b: 40};
      const nodes = [];
      if (!axes.length || !rows.length) {
        nodes.push(svg("text", {x: W / 2, y: H / 2, "text-anchor": "middle", class: "label"}, "no designs yet"));
        plot.replaceChildren(...nodes);
        return;
      }
      const step = axes.length > 1 ? (W - m.l - m.r) / (axes.length - 1) : 0;
      const ax = axes.map(([c, kind], k) => {
        const x = axes.length > 1 ? m.l + k * step : W / 2;
        const vals = rows.map((r) => r[c]);
        const nums = vals.filter(isNum);
        let pos;
        let labels;
        if (nums.length === vals.filter((v) => v !== undefined && v !== null).length && nums.length) {
          const lo = Math.min(...nums), hi = Math.max(...nums);
          pos = (v) => (isNum(v) ? H - m.b - (hi > lo ? (v - lo) / (hi - lo) : 0.5) * (H - m.t - m.b) : null);
          labels = [[lo, fmt(lo)], [hi, fmt(hi)]];
        } else {  // choices (e.g. a layup): evenly spaced, in order of appearance
          const distinct = [...new Set(vals.filter((v) => v !== undefined && v !== null).map(fmt))];
          const at = (s) => H - m.b - (distinct.length > 1 ? distinct.indexOf(s) / (distinct.length - 1) : 0.5)
            * (H - m.t - m.b);
          pos = (v) => (v === undefined || v === null ? null : at(fmt(v)));
          labels = distinct.map((s) => [s, s]);
        }
        const g = svg("g", {class: "pc-axis " + kind});
        g.dataset.column = c;
        g.appendChild(svg("line", {class: "axis", x1: x, y1: m.t, x2: x, y2: H - m.b}));
        const name = c.length > 18 ? "…" + c.slice(-17) : c;
        const t = svg("text", {class: "pc-label", x, y: m.t - 22, "text-anchor": "middle"}, name);
        t.appendChild(svg("title", {}, withUnit(c)));
        g.appendChild(t);
        if (unitOf(c)) g.appendChild(svg("text", {class: "pc-unit", x, y: m.t - 9, "text-anchor": "middle"},
          "[" + unitOf(c) + "]"));
        for (const [v, text] of labels.slice(0, 8)) {
          const y = pos(v);
          if (y !== null) g.appendChild(svg("text", {class: "pc-tick", x: x + 4, y: y + 3}, text.slice(0, 24)));
        }
        return {x, pos, c, g};
      });
      entry.front.forEach((r, i) => {
        if (!isObj(r)) return;
        const pts = [];
        for (const a of ax) {
          const y = a.pos(r[a.c]);
          if (y !== null) pts.push(a.x.toFixed(1) + "," + y.toFixed(1));
        }
        const line = svg("polyline", {class: "pc-line", points: pts.join(" "), fill: "none"});
        line.dataset.index = String(i);
        if (inspected && inspected.run === selected && inspected.index === i) line.classList.add("inspected");
        line.appendChild(svg("title", {}, "design " + i + " (click to inspect)"));
        line.addEventListener("click", () => inspect(selected, i));
        line.addEventListener("mouseenter", () => showDetail(selected, i));
        nodes.push(line);
      });
      const active = nodes.filter((n) => n.classList.contains("inspected"));
      plot.replaceChildren(...nodes.filter((n) => !active.includes(n)), ...active, ...ax.map((a) => a.g));
    };
    if (infoPromise) infoPromise.then(finish); else finish(null);
  }

  // -- convergence: hypervolume and each objective's best, per generation -----------------
  function drawConvergence(id, records) {
    const plot = $("convergence");
    const series = [["hypervolume", records.map((r) => (isObj(r) ? [r.generation, r.hypervolume] : [null, null]))]];
    const bestKeys = [];
    for (const r of records) {
      if (isObj(r) && isObj(r.best)) for (const k of Object.keys(r.best)) if (!bestKeys.includes(k)) bestKeys.push(k);
    }
    for (const k of bestKeys) {
      series.push(["best " + k, records.map((r) => (isObj(r) && isObj(r.best) ? [r.generation, r.best[k]]
        : [null, null]))]);
    }
    const cols = Math.min(series.length, 3), PW = 320, PH = 190;
    const rowsN = Math.ceil(series.length / cols);
    const W = cols * PW, H = rowsN * PH;
    plot.setAttribute("width", String(W));
    plot.setAttribute("height", String(H));
    plot.setAttribute("viewBox", `0 0 ${W} ${H}`);
    setText($("convergence-title"), "Convergence of run " + short(id) + " (" + records.length + " generation(s))");
    const nodes = [];
    series.forEach(([name, pairs], s) => {
      const ox = (s % cols) * PW, oy = Math.floor(s / cols) * PH;
      const m = {l: 62, r: 14, t: 24, b: 30};
      const g = svg("g", {class: "conv-panel"});
      g.dataset.series = s === 0 ? "hypervolume" : "best." + bestKeys[s - 1];
      const key = s === 0 ? "" : bestKeys[s - 1];
      const unit = key ? unitOf(key) : "";
      g.appendChild(svg("text", {class: "label", x: ox + m.l, y: oy + 15}, name + (unit ? " [" + unit + "]" : "")));
      g.appendChild(svg("line", {class: "axis", x1: ox + m.l, y1: oy + PH - m.b, x2: ox + PW - m.r,
        y2: oy + PH - m.b}));
      g.appendChild(svg("line", {class: "axis", x1: ox + m.l, y1: oy + m.t, x2: ox + m.l, y2: oy + PH - m.b}));
      const good = pairs.filter(([gen, v]) => isNum(gen) && isNum(v));
      if (good.length) {
        const sx = scale(good.map((p) => p[0]), ox + m.l, ox + PW - m.r);
        const sy = scale(good.map((p) => p[1]), oy + PH - m.b, oy + m.t);
        for (const v of ticks(good.map((p) => p[1]))) {
          g.appendChild(svg("text", {x: ox + m.l - 5, y: sy(v) + 4, "text-anchor": "end"},
            tickText(v, good.map((p) => p[1]))));
        }
        for (const v of ticks(good.map((p) => p[0]))) {
          g.appendChild(svg("text", {x: sx(v), y: oy + PH - m.b + 14, "text-anchor": "middle"}, fmt(v)));
        }
        g.appendChild(svg("polyline", {class: "conv-line", fill: "none",
          points: good.map(([gen, v]) => sx(gen).toFixed(1) + "," + sy(v).toFixed(1)).join(" ")}));
        for (const [gen, v] of good) {
          const c = svg("circle", {class: "conv-pt", cx: sx(gen), cy: sy(v), r: 2.5});
          c.appendChild(svg("title", {}, "generation " + fmt(gen) + ": " + fmt(v, 6)));
          g.appendChild(c);
        }
      } else {
        g.appendChild(svg("text", {x: ox + PW / 2, y: oy + PH / 2, "text-anchor": "middle"}, "no data yet"));
      }
      nodes.push(g);
    });
    plot.dataset.points = String(series[0][1].filter(([gen, v]) => isNum(gen) && isNum(v)).length);
    plot.replaceChildren(...nodes);
  }

  // -- the history, as a table -----------------------------------------------------------
  function flatten(record) {  // a Map: nested objects become "key.subkey" columns
    const out = new Map();
    if (!record || typeof record !== "object") return out;
    for (const [k, v] of Object.entries(record)) {
      if (v && typeof v === "object" && !Array.isArray(v)) {
        for (const [k2, v2] of Object.entries(v)) out.set(k + "." + k2, v2);
      } else {
        out.set(k, v);
      }
    }
    return out;
  }

  function drawHistory(id, records0) {
    const records = records0.map(flatten);
    const shown = records.slice(-HISTORY_ROWS).reverse();
    const columns = [];
    const known = new Set();
    for (const rec of shown) {
      for (const k of rec.keys()) {
        if (!known.has(k)) { known.add(k); columns.push(k); }
      }
    }
    setText($("history-title"), "History of run " + short(id) + " (" + records.length + " generation(s)"
      + (records.length > shown.length ? ", the last " + shown.length + " shown" : "") + ")");
    document.querySelector("#history thead tr").replaceChildren(...columns.map((c) => el("th", null, c)));
    document.querySelector("#history tbody").replaceChildren(...shown.map((rec) => {
      const tr = el("tr");
      for (const c of columns) tr.appendChild(el("td", null, rec.has(c) ? fmt(rec.get(c), 6) : ""));
      return tr;
    }));
  }

  // -- polling ---------------------------------------------------------------------------
  let busy = false, again = false;

  async function refresh() {
    if (busy) { again = true; return; }
    busy = true;
    try {
      do {
        again = false;
        try {
          const data = await getJSON("/runs?" + new URLSearchParams({limit: "100"}));
          const runs = renderRuns(data);
          await refreshSelected(runs);
          const stale = [...compared].some((id) => runsById.has(id)
            && (!fronts.has(id) || fronts.get(id).key !== stateKey(runsById.get(id))));
          if (stale) await updateFronts();
        } catch (e) {
          setText($("summary"), "error: " + e.message);
        }
      } while (again);
    } finally {
      busy = false;
    }
  }

  function loop() {
    refresh().finally(() => setTimeout(loop, POLL_MS));
  }

  function start() {
    setupToken();
    setupInspect();
    for (const [id, set] of [["axis-x", (v) => { axisX = v; }], ["axis-y", (v) => { axisY = v; }]]) {
      $(id).addEventListener("change", () => { set($(id).value); updateFronts(); });
    }
    setupForm();
    loop();
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
