"""Does a statistic of scalar timing separate ``human.timing_cv`` from ``human.reversal_s``?

studies/person_fit.py fits the hidden person's `timing_cv` 44 % high at 50 motions. This
study takes that fit's optimum (`FITTED`, or ``--fitted TOML``), the truth, and the truth with
only one of the two keys moved to the optimum, simulates each at the fit's seeds (1000, 1001)
and at other seeds (2000 on), and reports per configuration, against person_fit's target (the
truth at seed 7):

- ``leg_sd_s`` / ``leg_cv``: the sd and the coefficient of variation of the leg durations
  (both directions pooled);
- ``term``: the excess of compare's ``leg_duration_s`` term (mean of both directions), what
  the fit sees of the leg durations today;
- ``z_sd``: |ln(sd / target sd)| over its normal-theory standard error,
  sqrt(1 / (2 (n - 1)) + 1 / (2 (n_target - 1))): a scalar statistic of the spread;
- ``spread_term``: the excess of compare's ``leg_spread`` term (mean of both directions),
  the term compare adopted from that statistic (per direction, Bonett's standard error).

And its profile: ``z_sd`` at the fit's seeds over `CV_GRID`, the other keys at the optimum or
at the truth (does the spread pin ``timing_cv`` whatever ``reversal_s`` is?).

Run: ``python -m studies.leg_spread [--seeds 5] [--motions 50] [--fitted TOML] [--json]``.
The table is docs/compare.md's ("Fitting a person", timing_cv).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from pavsig_sim.core.config import Config, leaves, load_config, with_values
from studies.person_fit import TARGET_SEED, TRUTH

#: The optimum of `python studies/person_fit.py --out results/person-fit --motions 50 --seeds 5
#: --budget 120 --jobs 2` before compare had its `leg_spread` term (docs/compare.md, "Fitting a
#: person"): the fit whose `timing_cv` this study explains.
FITTED: dict[str, float] = {
    "human.reaction_time_s": 0.275,
    "human.reversal_s": 0.217,
    "human.timing_cv": 0.360,
    "human.pause_probability": 0.620,
}
FIT_SEEDS = (1000, 1001)
CV_GRID = (0.15, 0.2, 0.25, 0.3, 0.36, 0.45)


def leg_stats(rec: Any, target: Any) -> dict[str, float]:
    """The spread of `rec`'s leg durations, and what compare and a scalar term make of it
    against `target`'s."""
    from pavsig_bench.compare import compare_records

    cmp, ta, tb = compare_records(target, rec, n_boot=0)
    a, b = (t.values["leg_duration_s"] for t in (ta, tb))
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    sd_a, sd_b = float(np.std(a, ddof=1)), float(np.std(b, ddof=1))
    se = math.sqrt(1 / (2 * (a.size - 1)) + 1 / (2 * (b.size - 1)))
    term = [d.excess for d in cmp.distances if d.metric == "leg_duration_s"]
    spread = [d.excess for d in cmp.distances if d.metric == "leg_spread"]
    return {
        "leg_sd_s": sd_b,
        "leg_cv": sd_b / float(np.mean(b)),
        "term": math.fsum(term) / len(term),
        "z_sd": abs(math.log(sd_b / sd_a)) / se,
        "spread_term": math.fsum(spread) / len(spread),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="other seeds (2000 on)")
    ap.add_argument("--motions", type=int, default=50)
    ap.add_argument("--fitted", type=Path, default=None, help="a fitted TOML (default: FITTED)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.seeds < 2 or args.motions < 2:
        print("leg_spread: --seeds >= 2, --motions >= 2", file=sys.stderr)
        return 2
    from pavsig_bench.calibrate import simulate_in_memory

    base = with_values(Config(), {"operator.kind": "human", "trial.motions": args.motions})
    fitted = FITTED
    if args.fitted is not None:
        cfg = load_config(args.fitted)
        fitted = {k: float(leaves(cfg)[k]) for k in TRUTH}
    configs = {
        "truth": TRUTH,
        "fitted": fitted,
        "timing_cv only": {**TRUTH, "human.timing_cv": fitted["human.timing_cv"]},
        "reversal_s only": {**TRUTH, "human.reversal_s": fitted["human.reversal_s"]},
    }
    target = simulate_in_memory(with_values(base, {**TRUTH, "seed": TARGET_SEED}))
    groups = {"fit seeds": list(FIT_SEEDS), "other seeds": [2000 + i for i in range(args.seeds)]}
    result: dict[str, Any] = {"target": leg_stats(target, target), "configs": {}}
    for name, values in configs.items():
        result["configs"][name] = {
            g: [
                leg_stats(simulate_in_memory(with_values(base, {**values, "seed": s})), target)
                for s in seeds
            ]
            for g, seeds in groups.items()
        }
    result["profile"] = {
        around: {
            str(cv): math.fsum(
                leg_stats(
                    simulate_in_memory(
                        with_values(base, {**values, "human.timing_cv": cv, "seed": s})
                    ),
                    target,
                )["z_sd"]
                for s in FIT_SEEDS
            )
            / len(FIT_SEEDS)
            for cv in CV_GRID
        }
        for around, values in (("optimum", fitted), ("truth", TRUTH))
    }
    if args.json:
        print(json.dumps(result, sort_keys=True))
        return 0
    t = result["target"]
    print(f"target (truth, seed {TARGET_SEED}): leg sd {t['leg_sd_s']:.3f} s, cv {t['leg_cv']:.3f}")
    print(
        "config           seeds        leg sd (s)      leg cv          term           z_sd"
        "            spread_term"
    )
    for name, by in result["configs"].items():
        for g, rows in by.items():
            cells = []
            for k in ("leg_sd_s", "leg_cv", "term", "z_sd", "spread_term"):
                x = np.array([r[k] for r in rows])
                cells.append(f"{np.mean(x):+.3f} [{np.min(x):+.2f},{np.max(x):+.2f}]")
            print(f"{name:16s} {g:12s} " + "  ".join(cells))
    print("z_sd at the fit's seeds by timing_cv: " + "  ".join(f"{cv:g}" for cv in CV_GRID))
    for around, row in result["profile"].items():
        print(f"  others at the {around:8s} " + "  ".join(f"{z:.2f}" for z in row.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
