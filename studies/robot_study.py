"""A robot study from its run preset, reproducible by one command:

    python -m studies.robot_study delta        (or orthoglide; --quick for a short run)

Runs the preset (NSGA-II, its population and generations, one core), then writes under
docs/studies/: `<preset>-front.png` (the front: the first objective against the third, the
second as colour, the base design marked), `<preset>-cycle.png` (κ_t, κ_r and the lowest
frequency along the test cycle of the chosen design against the base design), `<preset>.json`
(the figures quoted in docs/studies/<preset>.md) and `<preset>-chosen.json` (the chosen
design's file, which `smg stiffness` reads).  The chosen design: the lightest front member
that is at least as good as the base design in every objective (else the member with the
largest κ_t per kilogram).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from model.robots import design_from_data, frequencies, stiffness  # noqa: E402
from optimizer import OptimizationRun, resolve_spec  # noqa: E402
from optimizer.quantities import objective_column  # noqa: E402
from optimizer.spec import OBJECTIVES  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "docs" / "studies"


def _choose(rows, spec, reference) -> int:
    cols = [(objective_column(spec, o), OBJECTIVES[o.name][1]) for o in spec.objectives]
    good = [i for i, r in enumerate(rows) if all(s * (r[c] - reference[c]) >= 0 for c, s in cols)]
    mass = next((c for c, _ in cols if "mass" in c), None)
    if good and mass:
        return min(good, key=lambda i: rows[i][mass])
    first = cols[0][0]
    return max(range(len(rows)), key=lambda i: rows[i][first] / max(rows[i].get(mass or first, 1.0), 1e-12))


def _cycle(design, samples=101):
    s = stiffness([design], cycle=samples)
    f = frequencies([design], cycle=samples)
    t = np.linspace(0, 0.5, samples)
    return t, s.kappa_t[0], s.kappa_r[0], f.frequencies_hz[0, :, 0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", choices=["delta", "orthoglide"])
    ap.add_argument("--quick", action="store_true", help="population 20, 10 generations (a smoke run)")
    args = ap.parse_args(argv)
    over = {"preset": args.preset}
    if args.quick:
        over["algorithm"] = {"population": 20, "generations": 10}
    spec = resolve_spec(over)
    t0 = time.perf_counter()
    run = OptimizationRun(spec)
    res = run.run()
    seconds = time.perf_counter() - t0
    rows = res.rows()
    ref = run.problem.ctx.reference
    i = _choose(rows, spec, ref)
    chosen = rows[i]
    base = run.problem.space.base
    OUT.mkdir(parents=True, exist_ok=True)
    tag = args.preset + ("-quick" if args.quick else "")
    labels = [objective_column(spec, o) for o in spec.objectives]
    units = res.units()
    fig, ax = plt.subplots(figsize=(7.5, 5))
    sc = ax.scatter([r[labels[2]] for r in rows], [r[labels[0]] for r in rows], c=[r[labels[1]] for r in rows],
                    s=24, cmap="viridis")
    fig.colorbar(sc, ax=ax, label=f"{labels[1]} [{units[labels[1]]}]")
    ax.scatter([ref[labels[2]]], [ref[labels[0]]], marker="*", s=240, c="red", label="base design")
    ax.scatter([chosen[labels[2]]], [chosen[labels[0]]], marker="D", s=80, facecolors="none", edgecolors="k",
               label="chosen design")
    ax.set_xlabel(f"{labels[2]} [{units[labels[2]]}]")
    ax.set_ylabel(f"{labels[0]} [{units[labels[0]]}]")
    ax.set_title(f"{spec.name}: {len(rows)} designs on the front ({spec.algorithm.population} × "
                 f"{spec.algorithm.generations})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / f"{tag}-front.png", dpi=110)
    plt.close(fig)
    d_chosen = design_from_data(chosen["design"])
    t, kt0, kr0, f0 = _cycle(base)
    _, kt1, kr1, f1 = _cycle(d_chosen)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7), sharex=True)
    for a, (y0, y1, lab) in zip(axes, ((kt0, kt1, "κ_t [N]"), (kr0, kr1, "κ_r [N·m]"), (f0, f1, "f1 [Hz]"))):
        a.plot(t, y0, label="base design")
        a.plot(t, y1, label="chosen design")
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    axes[0].legend()
    axes[-1].set_xlabel("t [s] along the test cycle")
    fig.tight_layout()
    fig.savefig(OUT / f"{tag}-cycle.png", dpi=110)
    plt.close(fig)

    def span(col):
        v = [r[col] for r in rows if isinstance(r.get(col), (int, float))]
        return [min(v), max(v)] if v else None

    variables = [v.label for v in spec.design_space.variables]
    summary = {
        "preset": spec.name, "seconds": round(seconds, 1), "front": len(rows),
        "population": spec.algorithm.population, "generations": spec.algorithm.generations,
        "base": {k: v for k, v in ref.items()},
        "objectives": {c: span(c) for c in labels},
        "constraints": {c: span(c) for c in ("member_mass", "stress", "required_missed") if span(c)},
        "variables": {v: (span(v) if span(v) else sorted({r[v] for r in rows})) for v in variables},
        "dominating_the_base": sum(all(OBJECTIVES[o.name][1] * (r[objective_column(spec, o)]
                                                                 - ref[objective_column(spec, o)]) >= 0
                                       for o in spec.objectives) for r in rows),
        "chosen": {k: chosen[k] for k in variables + labels + ["member_mass", "stress"] if k in chosen},
        "cycle": {"base": {"kappa_t_min": float(np.nanmin(kt0)), "kappa_t_min_at_s": float(t[np.nanargmin(kt0)]),
                           "kappa_r_min": float(np.nanmin(kr0)), "f1_min": float(np.nanmin(f0))},
                  "chosen": {"kappa_t_min": float(np.nanmin(kt1)), "kappa_t_min_at_s": float(t[np.nanargmin(kt1)]),
                             "kappa_r_min": float(np.nanmin(kr1)), "f1_min": float(np.nanmin(f1))}},
    }
    (OUT / f"{tag}.json").write_text(json.dumps(summary, indent=1, default=float) + "\n")
    (OUT / f"{tag}-chosen.json").write_text(json.dumps(chosen["design"], indent=1) + "\n")
    print(json.dumps(summary, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
