// The runs page (app/static/index.html), served under a strict Content-Security-Policy.
//
// Everything the server sends (run names, errors, ids, keys and values of front rows and
// history records) is data: it reaches the page only through textContent, plain
// attributes (setAttribute / dataset / properties) and encodeURIComponent in URLs --
// never innerHTML, outerHTML, insertAdjacentHTML, document.write, event-handler, style
// or href attributes.
"use strict";

(() => {
  const SVG_NS = "http://www.w3.org/2000/svg";
  const TOKEN_KEY = "smg-api-token";
  const STATUSES = new Set(["queued", "running", "succeeded", "failed", "cancelled"]);
  const TERMINAL = new Set(["succeeded", "failed", "cancelled"]);
  const POLL_MS = 2000;
  const HISTORY_ROWS = 50;

  let selected = null;      // the selected run's id
  let frontRows = [];       // its front, as the server sent it (index = member)
  let drawnKey = null;      // which state of which run the plot and history show
  const rowsById = new Map();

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

  function fmt(v, digits = 4) {
    if (v === null || v === undefined) return "–";
    if (typeof v === "number") return Number.isFinite(v) ? Number(v.toPrecision(digits)).toString() : String(v);
    if (typeof v === "string") return v;
    if (typeof v === "boolean") return String(v);
    try { return JSON.stringify(v); } catch (e) { return String(v); }
  }

  const str = (v) => (typeof v === "string" ? v : (v === null || v === undefined ? "" : String(v)));
  const short = (id) => str(id).slice(0, 8);
  const when = (t) => (t ? str(t).replace("T", " ").slice(0, 19) : "–");
  const runUrl = (id, suffix = "") => "/runs/" + encodeURIComponent(str(id)) + suffix;

  function message(text, ok = false) {
    const m = $("message");
    m.textContent = text || "";
    m.classList.toggle("ok", ok);
  }

  // -- the API ---------------------------------------------------------------------------
  async function errorText(r) {
    try {
      const body = await r.json();
      if (body && body.error && body.error.message !== undefined) return r.status + ": " + str(body.error.message);
    } catch (e) { /* not JSON */ }
    return r.status + " " + r.statusText;
  }

  async function getJSON(url) {
    const r = await fetch(url, {headers: {"Accept": "application/json"}, cache: "no-store"});
    if (!r.ok) {
      const err = new Error(url + ": " + await errorText(r));
      err.status = r.status;
      throw err;
    }
    return r.json();
  }

  function token() {
    try { return sessionStorage.getItem(TOKEN_KEY) || ""; } catch (e) { return ""; }
  }

  // Mutating requests: always a JSON body with its Content-Type (the server's CSRF check),
  // and the API token when one is set.
  async function mutate(method, url) {
    const headers = {"Content-Type": "application/json", "Accept": "application/json"};
    const t = token();
    if (t) headers["Authorization"] = "Bearer " + t;
    const r = await fetch(url, {method, headers, body: "{}", cache: "no-store", credentials: "same-origin"});
    if (!r.ok) throw new Error(await errorText(r));
    return r.status === 204 ? null : r.json();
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

  // -- the runs table --------------------------------------------------------------------
  function makeRow(id) {
    const tr = el("tr", "run");
    tr.dataset.id = id;
    const cells = {};
    for (const name of ["id", "name", "status", "progress", "generation", "evaluations", "hypervolume", "created",
      "actions"]) {
      cells[name] = el("td", name);
      tr.appendChild(cells[name]);
    }
    cells.id.title = id;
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
    tr._parts = {cells, status, error, bar, pct, cancel, del};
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
    frontRows = [];
    setText($("detail"), "hover a point of the front");
    delete $("detail").dataset.downloaded;
    for (const [rid, tr] of rowsById) tr.classList.toggle("selected", rid === id);
    refresh();
  }

  function deselect() {
    selected = null;
    drawnKey = null;
    frontRows = [];
    $("run-info").hidden = true;
    $("plot").replaceChildren();
    setText($("front-title"), "Pareto front");
    setText($("detail"), "select a run, then hover a point");
    setText($("history-title"), "History");
    document.querySelector("#history thead tr").replaceChildren();
    document.querySelector("#history tbody").replaceChildren();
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

  async function refreshSelected(runs) {
    const id = selected;
    if (id === null) return;
    let run = runs.find((r) => r.id === id);
    if (!run) {  // older than the listed page, or deleted
      try {
        run = await getJSON(runUrl(id));
      } catch (e) {
        if (e.status === 404 && selected === id) { deselect(); message("run " + short(id) + " no longer exists"); }
        return;
      }
    }
    if (selected !== id) return;
    showInfo(run);
    const key = JSON.stringify([run.id, run.status, run.generation, run.updated_at]);
    if (key === drawnKey) return;
    const [front, history] = await Promise.all([getJSON(runUrl(id, "/front")), getJSON(runUrl(id, "/history"))]);
    if (selected !== id) return;
    drawFront(id, front);
    drawHistory(id, history);
    drawnKey = key;
  }

  // -- the front, as SVG -----------------------------------------------------------------
  function showDetail(i) {
    const r = frontRows[i];
    if (!r || typeof r !== "object") return;
    const lines = ["design " + i + " (click to download)"];
    for (const [k, v] of Object.entries(r)) lines.push(k.padEnd(20) + " " + fmt(v, 6));
    $("detail").textContent = lines.join("\n");
  }

  function download(i) {
    if (selected === null || !(i in frontRows)) return;
    const blob = new Blob([JSON.stringify({run: selected, member: i, design: frontRows[i]}, null, 1)],
      {type: "application/json"});
    const url = URL.createObjectURL(blob);
    const a = document.createElement("a");
    a.href = url;  // a blob: URL of our own making
    a.download = "design-" + short(selected).replace(/[^A-Za-z0-9_-]/g, "_") + "-" + i + ".json";
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 60000);
    $("detail").dataset.downloaded = String(i);
  }

  function drawFront(id, data) {
    frontRows = Array.isArray(data.front) ? data.front : [];
    const plot = $("plot");
    const W = 640, H = 420, m = {l: 70, r: 20, t: 15, b: 45};
    const pts = [];
    frontRows.forEach((r, i) => {
      if (r && typeof r === "object" && isNum(r.kappa_t_pose) && isNum(r.kappa_r_pose)) pts.push(i);
    });
    const skipped = frontRows.length - pts.length;
    setText($("front-title"), "Pareto front of run " + short(id) + " (" + frontRows.length + " design(s)"
      + (skipped ? ", " + skipped + " not plottable" : "") + ", generation " + fmt(data.generation) + ")");
    const nodes = [
      svg("line", {class: "axis", x1: m.l, y1: H - m.b, x2: W - m.r, y2: H - m.b}),
      svg("line", {class: "axis", x1: m.l, y1: m.t, x2: m.l, y2: H - m.b}),
      svg("text", {class: "label", x: W / 2, y: H - 8, "text-anchor": "middle"}, "κ_t at the reference pose [N]"),
      svg("text", {class: "label", x: 16, y: H / 2, "text-anchor": "middle", transform: `rotate(-90 16 ${H / 2})`},
        "κ_r [N·m]"),
    ];
    if (pts.length) {
      const xs = pts.map((i) => frontRows[i].kappa_t_pose), ys = pts.map((i) => frontRows[i].kappa_r_pose);
      const lo = (a) => Math.min(...a), hi = (a) => Math.max(...a);
      const pad = (a, b) => (b - a) * 0.08 || Math.abs(a) * 0.05 || 1;
      const x0 = lo(xs) - pad(lo(xs), hi(xs)), x1 = hi(xs) + pad(lo(xs), hi(xs));
      const y0 = lo(ys) - pad(lo(ys), hi(ys)), y1 = hi(ys) + pad(lo(ys), hi(ys));
      const sx = (v) => m.l + (v - x0) / (x1 - x0) * (W - m.l - m.r);
      const sy = (v) => H - m.b - (v - y0) / (y1 - y0) * (H - m.t - m.b);
      const sii = (r) => (isNum(r.sii) ? r.sii : 0);
      const s = pts.map((i) => sii(frontRows[i])), s0 = lo(s), s1 = hi(s);
      const colour = (v) => {
        const t = s1 > s0 ? (v - s0) / (s1 - s0) : 0.5;
        return `hsl(${Math.round(260 - 200 * t)}, 70%, 45%)`;
      };
      nodes.push(
        svg("text", {x: m.l, y: H - m.b + 16}, fmt(x0)),
        svg("text", {x: W - m.r, y: H - m.b + 16, "text-anchor": "end"}, fmt(x1)),
        svg("text", {x: m.l - 4, y: H - m.b, "text-anchor": "end"}, fmt(y0)),
        svg("text", {x: m.l - 4, y: m.t + 10, "text-anchor": "end"}, fmt(y1)));
      for (const i of pts) {
        const r = frontRows[i];
        const c = svg("circle", {class: "pt", cx: sx(r.kappa_t_pose), cy: sy(r.kappa_r_pose), r: 6,
          fill: colour(sii(r)), tabindex: 0});
        c.dataset.index = String(i);
        c.appendChild(svg("title", {}, "design " + i + ": κ_t " + fmt(r.kappa_t_pose) + " N, κ_r "
          + fmt(r.kappa_r_pose) + " N·m, SII " + fmt(r.sii)));
        c.addEventListener("mouseenter", () => showDetail(i));
        c.addEventListener("focus", () => showDetail(i));
        c.addEventListener("click", () => download(i));
        c.addEventListener("keydown", (ev) => {
          if (ev.key === "Enter" || ev.key === " ") { ev.preventDefault(); download(i); }
        });
        nodes.push(c);
      }
    } else {
      nodes.push(svg("text", {x: W / 2, y: H / 2, "text-anchor": "middle", class: "label"},
        frontRows.length ? "no plottable designs" : "no designs yet"));
    }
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

  function drawHistory(id, data) {
    const records = (Array.isArray(data.history) ? data.history : []).map(flatten);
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
    loop();
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
