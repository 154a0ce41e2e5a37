"""The web page at `/`: runs with live progress and, per run, an interactive Pareto front.

Self-contained (inline CSS and JavaScript, the front drawn as SVG): nothing is fetched from
outside the server.  Hovering a point shows its design; clicking downloads it as JSON.
"""

INDEX_HTML = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>smg-design runs</title>
<style>
 body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
 h1 { font-size: 1.4em; margin-bottom: .2em; }
 table { border-collapse: collapse; width: 100%; margin: .8em 0; }
 th, td { text-align: left; padding: .3em .6em; border-bottom: 1px solid #ddd; font-size: .92em; }
 tr.run { cursor: pointer; } tr.run:hover { background: #f2f6ff; } tr.selected { background: #e2ebff; }
 .bar { width: 120px; height: 10px; background: #eee; display: inline-block; vertical-align: middle; }
 .bar > span { display: block; height: 100%; background: #3a7; }
 .status-running { color: #06c; } .status-failed { color: #c00; } .status-succeeded { color: #070; }
 #front { display: flex; gap: 1.5em; align-items: flex-start; }
 #detail { font-family: ui-monospace, monospace; font-size: .85em; white-space: pre; min-width: 22em; }
 circle.pt { cursor: pointer; } circle.pt:hover { stroke: #000; stroke-width: 2; }
</style>
</head>
<body>
<h1>smg-design: optimisation runs</h1>
<div id="summary">loading…</div>
<table id="runs"><thead><tr><th>run</th><th>name</th><th>status</th><th>progress</th><th>generation</th>
<th>evaluations</th><th>hypervolume</th><th>created</th></tr></thead><tbody></tbody></table>
<h2 id="front-title">Pareto front</h2>
<div id="front"><svg id="plot" width="640" height="420" role="img" aria-label="Pareto front"></svg>
<div id="detail">select a run, then hover a point</div></div>
<script>
"use strict";
let selected = null;
let frontRows = [];
const fmt = (v, d = 4) => (v === null || v === undefined) ? "–" : (typeof v === "number" ? Number(v.toPrecision(d)).toString() : String(v));
async function getJSON(url) { const r = await fetch(url); if (!r.ok) throw new Error(url + ": " + r.status); return r.json(); }
async function refreshRuns() {
  try {
    const data = await getJSON("/runs?limit=100");
    document.getElementById("summary").textContent = data.total + " run(s)";
    const body = document.querySelector("#runs tbody");
    body.innerHTML = "";
    for (const run of data.runs) {
      const tr = document.createElement("tr");
      tr.className = "run" + (run.id === selected ? " selected" : "");
      tr.dataset.id = run.id;
      const pct = Math.round(100 * (run.progress || 0));
      tr.innerHTML = `<td>${run.id.slice(0, 8)}</td><td>${run.name}</td><td class="status-${run.status}">${run.status}</td>` +
        `<td><span class="bar"><span style="width:${pct}%"></span></span> ${pct}%</td><td>${run.generation}/${run.generations}</td>` +
        `<td>${run.evaluations}</td><td>${fmt(run.hypervolume)}</td><td>${run.created_at.replace("T", " ").slice(0, 19)}</td>`;
      tr.addEventListener("click", () => { selected = run.id; refreshRuns(); refreshFront(); });
      body.appendChild(tr);
    }
  } catch (e) { document.getElementById("summary").textContent = "error: " + e.message; }
}
function showDetail(i) {
  const r = frontRows[i];
  document.getElementById("detail").textContent = "design " + i + " (click to download)\\n" +
    Object.entries(r).map(([k, v]) => k.padEnd(20) + " " + fmt(v, 6)).join("\\n");
}
function download(i) {
  const blob = new Blob([JSON.stringify({run: selected, member: i, design: frontRows[i]}, null, 1)], {type: "application/json"});
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = "design-" + selected.slice(0, 8) + "-" + i + ".json";
  document.body.appendChild(a); a.click(); a.remove();
  document.getElementById("detail").dataset.downloaded = String(i);
}
async function refreshFront() {
  if (!selected) return;
  const data = await getJSON("/runs/" + selected + "/front");
  frontRows = data.front;
  document.getElementById("front-title").textContent = "Pareto front of run " + selected.slice(0, 8) +
    " (" + frontRows.length + " designs, generation " + data.generation + ")";
  const svg = document.getElementById("plot");
  const W = 640, H = 420, m = {l: 70, r: 20, t: 15, b: 45};
  const xs = frontRows.map(r => r.kappa_t_pose), ys = frontRows.map(r => r.kappa_r_pose);
  const lo = a => Math.min(...a), hi = a => Math.max(...a);
  const pad = (a, b) => (b - a) * 0.08 || Math.abs(a) * 0.05 || 1;
  const x0 = lo(xs) - pad(lo(xs), hi(xs)), x1 = hi(xs) + pad(lo(xs), hi(xs));
  const y0 = lo(ys) - pad(lo(ys), hi(ys)), y1 = hi(ys) + pad(lo(ys), hi(ys));
  const sx = v => m.l + (v - x0) / (x1 - x0) * (W - m.l - m.r), sy = v => H - m.b - (v - y0) / (y1 - y0) * (H - m.t - m.b);
  const s = frontRows.map(r => r.sii || 0), s0 = lo(s), s1 = hi(s);
  const colour = v => { const t = s1 > s0 ? (v - s0) / (s1 - s0) : 0.5; return `hsl(${260 - 200 * t}, 70%, 45%)`; };
  let html = `<line x1="${m.l}" y1="${H - m.b}" x2="${W - m.r}" y2="${H - m.b}" stroke="#444"/>` +
    `<line x1="${m.l}" y1="${m.t}" x2="${m.l}" y2="${H - m.b}" stroke="#444"/>` +
    `<text x="${W / 2}" y="${H - 8}" text-anchor="middle" font-size="13">κ_t at the reference pose [N]</text>` +
    `<text x="16" y="${H / 2}" text-anchor="middle" font-size="13" transform="rotate(-90 16 ${H / 2})">κ_r [N·m]</text>` +
    `<text x="${m.l}" y="${H - m.b + 16}" font-size="11">${fmt(x0)}</text><text x="${W - m.r}" y="${H - m.b + 16}" font-size="11" text-anchor="end">${fmt(x1)}</text>` +
    `<text x="${m.l - 4}" y="${H - m.b}" font-size="11" text-anchor="end">${fmt(y0)}</text><text x="${m.l - 4}" y="${m.t + 10}" font-size="11" text-anchor="end">${fmt(y1)}</text>`;
  frontRows.forEach((r, i) => {
    html += `<circle class="pt" data-index="${i}" cx="${sx(r.kappa_t_pose)}" cy="${sy(r.kappa_r_pose)}" r="6" fill="${colour(r.sii || 0)}">` +
      `<title>design ${i}: κ_t ${fmt(r.kappa_t_pose)} N, κ_r ${fmt(r.kappa_r_pose)} N·m, SII ${fmt(r.sii)}</title></circle>`;
  });
  svg.innerHTML = html;
  svg.querySelectorAll("circle.pt").forEach(c => {
    const i = Number(c.dataset.index);
    c.addEventListener("mouseenter", () => showDetail(i));
    c.addEventListener("click", () => download(i));
  });
}
refreshRuns();
setInterval(() => { refreshRuns(); refreshFront(); }, 2000);
</script>
</body>
</html>
"""
