"""`smg optimize`: run the optimiser locally with a progress bar and write the results.

Files in --out: `front.csv` (one row per front member: design parameters, objectives in
natural units, constraint values, sii; for a design space by variables the columns carry
their units), `front.json` (the same, the spec, the hypervolume reference point and the
history; for a design space by variables each member also carries its complete `design`,
the file `smg stiffness` reads, and the columns' units), `history.csv` (per generation),
`pareto.png` (κ_t against κ_r, SII as colour, the reference design marked; for a design
space by variables the first two objectives) and `checkpoint.json` every
`checkpoint_every` generations and at the end (resume with ``--resume DIR/checkpoint.json``;
a data-only JSON document, see optimizer.checkpoint).  Every file is written to a
temporary name and renamed, so nothing is left half-written.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from optimizer import OptimizationRun, RunResult
from optimizer.quantities import objective_column

from .files import atomic_write, csv_cell, json_safe
from .plots import objectives_png, pareto_png

__all__ = ["run_optimization", "write_results", "CHECKPOINT_FILE"]

#: The checkpoint's name in the output folder.
CHECKPOINT_FILE = "checkpoint.json"


def write_results(res: RunResult, out: Path, reference: dict) -> None:
    """front.csv, front.json, history.csv and pareto.png in `out`."""
    rows = res.rows()
    general = res.spec.by_variables
    if general:
        from optimizer.robot_evaluation import robot_front_columns

        cols = robot_front_columns(res.spec)
        units = res.units()
        header = [f"{c} [{units[c]}]" if c in units else c for c in cols]
    else:
        cols = [c for c in rows[0] if c != "design"] if rows else ["l0", "theta2_deg", "theta3_deg", "w_II", "a_II",
                                                                  "sii"]
        header = cols
    lines = [[("" if r.get(c) is None else r.get(c)) for c in cols] for r in rows]
    import io

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow([csv_cell(h) for h in header])
    for line in lines:
        w.writerow([f"{v:.10g}" if isinstance(v, float) else csv_cell(v) for v in line])
    atomic_write(out / "front.csv", buf.getvalue())
    hist_cols = ["generation", "evaluations", "hypervolume", "non_dominated", "feasible", "elapsed_s"]
    best_cols = [f"best_{objective_column(res.spec, o)}" for o in res.spec.objectives]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(hist_cols + best_cols)
    for h in res.history:
        w.writerow([h[c] for c in hist_cols] + [h["best"][objective_column(res.spec, o)] for o in res.spec.objectives])
    atomic_write(out / "history.csv", buf.getvalue())
    doc = {"spec": res.spec.model_dump(mode="json"), "front": rows,
           "hypervolume_reference": res.hypervolume_reference, "history": res.history,
           "reference_design": reference}
    if general:
        doc["units"] = res.units()
    atomic_write(out / "front.json", json.dumps(json_safe(doc), indent=1))
    objs = ", ".join(objective_column(res.spec, o) for o in res.spec.objectives)
    title = f"{res.spec.name}: front of {len(rows)} designs (objectives: {objs})"
    if general:
        labels = [objective_column(res.spec, o) for o in res.spec.objectives]
        x, y = labels[0], labels[1] if len(labels) > 1 else labels[0]
        units = res.units()
        png = objectives_png(rows, (x, units[x]), (y, units[y]), (reference[x], reference[y]), title)
    else:
        png = pareto_png(rows, (reference["kappa_t_pose"], reference["kappa_r_pose"]), title)
    atomic_write(out / "pareto.png", png)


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
        res = run.run(on_gen, lambda state: atomic_write(out / CHECKPOINT_FILE, state))
    finally:
        bar.close()
    atomic_write(out / CHECKPOINT_FILE, run.state())
    write_results(res, out, run.problem.ctx.reference)
    return res
