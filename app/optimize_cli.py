"""`smg optimize`: run the optimiser locally with a progress bar and write the results.

Files in --out: `front.csv` (one row per front member: design parameters, objectives in
natural units, constraint values, sii), `front.json` (the same, the spec, the hypervolume
reference point and the history), `history.csv` (per generation), `pareto.png` (κ_t
against κ_r, SII as colour, the reference design marked) and `checkpoint.pkl` every
`checkpoint_every` generations (resume with --resume).  Every file is written to a
temporary name and renamed, so nothing is left half-written.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from optimizer import OptimizationRun, RunResult
from optimizer.evaluation import objective_label

__all__ = ["run_optimization", "write_results"]


def _atomic_write(path: Path, data: bytes | str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    if isinstance(data, str):
        tmp.write_text(data, encoding="utf-8")
    else:
        tmp.write_bytes(data)
    tmp.replace(path)


def _json_safe(x):
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.ndarray):
        return _json_safe(x.tolist())
    return x


def _pareto_png(res: RunResult, path: Path, reference: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = res.rows()
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    if rows:
        kt = np.array([r["kappa_t_pose"] for r in rows])
        kr = np.array([r["kappa_r_pose"] for r in rows])
        sii = np.array([r["sii"] for r in rows])
        sc = ax.scatter(kt, kr, c=sii, cmap="viridis", s=28, label="Pareto front")
        fig.colorbar(sc, ax=ax, label="SII (against the reference design)")
    ax.scatter([reference["kappa_t_pose"]], [reference["kappa_r_pose"]], marker="*", s=220, c="red",
               label="reference design")
    ax.set_xlabel("κ_t at the reference pose [N]")
    ax.set_ylabel("κ_r at the reference pose [N·m]")
    objs = ", ".join(objective_label(o) for o in res.spec.objectives)
    ax.set_title(f"{res.spec.name}: front of {len(rows)} designs (objectives: {objs})")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    tmp.replace(path)


def write_results(res: RunResult, out: Path, reference: dict) -> None:
    """front.csv, front.json, history.csv and pareto.png in `out`."""
    rows = res.rows()
    cols = list(rows[0]) if rows else ["l0", "theta2_deg", "theta3_deg", "w_II", "a_II", "sii"]
    lines = [cols] + [[("" if r.get(c) is None else r.get(c)) for c in cols] for r in rows]
    import io

    buf = io.StringIO()
    w = csv.writer(buf)
    for line in lines:
        w.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in line])
    _atomic_write(out / "front.csv", buf.getvalue())
    hist_cols = ["generation", "evaluations", "hypervolume", "non_dominated", "feasible", "elapsed_s"]
    best_cols = [f"best_{objective_label(o)}" for o in res.spec.objectives]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(hist_cols + best_cols)
    for h in res.history:
        w.writerow([h[c] for c in hist_cols] + [h["best"][objective_label(o)] for o in res.spec.objectives])
    _atomic_write(out / "history.csv", buf.getvalue())
    doc = {"spec": res.spec.model_dump(mode="json"), "front": rows,
           "hypervolume_reference": res.hypervolume_reference, "history": res.history,
           "reference_design": reference}
    _atomic_write(out / "front.json", json.dumps(_json_safe(doc), indent=1))
    _pareto_png(res, out / "pareto.png", reference)


def run_optimization(run: OptimizationRun, out: Path, progress: bool = True) -> RunResult:
    """Run to the end with a progress bar (generation, evaluations, hypervolume, ETA),
    checkpointing into `out`, then write the results."""
    from tqdm import tqdm

    out.mkdir(parents=True, exist_ok=True)
    total = run.spec.algorithm.generations
    bar = tqdm(total=total, initial=run.generation, unit="gen", disable=not progress, dynamic_ncols=True)

    def on_gen(rec):
        bar.update(1)
        bar.set_postfix(evals=rec["evaluations"], hv=f"{rec['hypervolume']:.4g}", front=rec["non_dominated"])

    try:
        res = run.run(on_gen, lambda state: _atomic_write(out / "checkpoint.pkl", state))
    finally:
        bar.close()
    _atomic_write(out / "checkpoint.pkl", run.state())
    write_results(res, out, run.problem.ctx.reference)
    return res
