"""Fitting a hidden person, judged against the simulator's own seed-to-seed noise floor.

A synthetic person (the internal model with `TRUTH` in place of the defaults) drives one
target record. Then, each a `pavsig compare` score against that target (``raw`` is the mean
excess before the floor at 0, which still ranks runs the floored score ties):

- **floor**: the truth's own configuration at other seeds: how close a perfect fit can come;
- **pairs**: two other seeds of the truth against each other (the seed-to-seed noise floor
  without the target);
- **fitted_runs**: the configuration `pavsig calibrate TARGET --fit ...` wrote, at other seeds;
- **defaults**: the model's defaults at those seeds (where the fit started).

The fit is reported per key with its best-tenth `spread`, its `interval` over the points the
score cannot tell from the best (pavsig_bench/calibrate_interval.py), and whether it is within
20 % of the truth or the truth inside that interval. It also reports the pause term's
sensitivity: the target statistic (the fraction of legs the kinematic detector flags) against
``human.pause_probability``, beside the fraction of legs in which the model actually paused
(its ``operator_state``): how much of the pausing the term sees, and so how well it can
identify that key.

Run: ``python studies/person_fit.py --out results/person-fit [--motions 50] [--seeds 5]
[--budget 120] [--fit-seeds 2] [--jobs 2] [--json]``. The tables are docs/compare.md's
("Fitting a person").
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from pavsig_sim.core.config import Config, load_config, with_values

TRUTH: dict[str, float] = {
    "human.reaction_time_s": 0.27,
    "human.reversal_s": 0.25,
    "human.timing_cv": 0.25,
    "human.pause_probability": 0.6,
}
TARGET_SEED = 7
EVAL_SEED_BASE = 2000  # seeds of the judged runs: neither the target's nor the fit's (1000+)
PAUSE_GRID = (0.0, 0.3, 0.6, 1.0)


def _record(cfg: Config) -> Any:
    from pavsig_bench.calibrate import simulate_in_memory

    return simulate_in_memory(cfg)


def _score(a: Any, b: Any) -> tuple[float, float]:
    from pavsig_bench.compare import compare_records

    cmp, _, _ = compare_records(a, b, n_boot=0)
    return cmp.score, cmp.raw_score


def _stats(values: list[float]) -> dict[str, float]:
    x = np.asarray(values, dtype=float)
    return {
        "mean": float(np.mean(x)),
        "min": float(np.min(x)),
        "max": float(np.max(x)),
    }


def pause_sensitivity(base: Config, seeds: list[int]) -> list[dict[str, float]]:
    """Per pause_probability: the detector's pause fraction and the model's own (means over
    `seeds`)."""
    from pavsig_bench.compare import leg_table
    from pavsig_sim.core.rules import rising_edges

    rows = []
    for p in PAUSE_GRID:
        seen, true = [], []
        for s in seeds:
            rec = _record(with_values(base, {"human.pause_probability": p, "seed": s}))
            tab = leg_table(rec)
            seen.append(float(np.nanmean(tab.values["pause"])))
            onsets = rising_edges(rec.columns["operator_state"] == "pause")
            true.append(len(onsets) / max(1, len(tab)))
        rows.append(
            {
                "pause_probability": p,
                "detected": float(np.mean(seen)),
                "model_paused": float(np.mean(true)),
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=Path, help="folder for the target and fit")
    ap.add_argument("--motions", type=int, default=50)
    ap.add_argument("--seeds", type=int, default=5, help="judged runs per configuration")
    ap.add_argument("--budget", type=int, default=120, help="calibrate --budget")
    ap.add_argument("--fit-seeds", type=int, default=2, help="calibrate --seeds (from 1000)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if args.motions < 2 or args.seeds < 2 or min(args.budget, args.fit_seeds, args.jobs) < 1:
        print(
            "person_fit: --motions >= 2, --seeds >= 2, --budget, --fit-seeds, --jobs >= 1",
            file=sys.stderr,
        )
        return 2
    from pavsig_sim.loop.run import simulate

    args.out.mkdir(parents=True, exist_ok=True)
    base = with_values(Config(), {"operator.kind": "human", "trial.motions": args.motions})
    truth = with_values(base, TRUTH)
    target_dir = args.out / "target"
    if not (target_dir / "summary.json").exists():
        simulate(with_values(truth, {"seed": TARGET_SEED}), target_dir)
    from pavsig_sim.core.records import read_record

    target = read_record(target_dir)
    fitted_toml = args.out / "fitted.toml"
    if not fitted_toml.exists():
        fit = [a for k in TRUTH for a in ("--fit", k)]
        cmd = [
            sys.executable,
            "-m",
            "pavsig_bench",
            "calibrate",
            str(target_dir),
            *fit,
            "--budget",
            str(args.budget),
            "--batch",
            "12",
            "--seeds",
            str(args.fit_seeds),
            "--jobs",
            str(args.jobs),
            "--out",
            str(fitted_toml),
            "--json",
            "--quiet",
        ]
        ran = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if ran.returncode != 0:
            print(ran.stderr.strip(), file=sys.stderr)
            return 1
        (args.out / "fit.json").write_text(ran.stdout)
    fit_res = json.loads((args.out / "fit.json").read_text())
    fitted = load_config(fitted_toml)
    seeds = [EVAL_SEED_BASE + i for i in range(args.seeds)]
    result: dict[str, Any] = {
        "truth": TRUTH,
        "fitted": fit_res["fitted"],
        "spread": fit_res["spread"],
        "interval": fit_res.get("interval", {}),
        "indistinguishable": fit_res.get("indistinguishable"),
        "trials": fit_res["trials"],
    }
    for name, cfg in (("floor", truth), ("fitted_runs", fitted), ("defaults", base)):
        scores = [_score(_record(with_values(cfg, {"seed": s})), target) for s in seeds]
        result[name] = {
            "score": _stats([a for a, _ in scores]),
            "raw": _stats([b for _, b in scores]),
        }
    pairs = [
        _score(
            _record(with_values(truth, {"seed": a})), _record(with_values(truth, {"seed": a + 1}))
        )
        for a in range(3000, 3000 + 2 * args.seeds, 2)
    ]
    result["pairs"] = {"score": _stats([a for a, _ in pairs]), "raw": _stats([b for _, b in pairs])}
    result["pause_sensitivity"] = pause_sensitivity(truth, seeds[:3])
    if args.json:
        print(json.dumps(result, sort_keys=True))
        return 0
    print("key                        truth    fitted   +- spread   error   interval          goal")
    for k, v in TRUTH.items():
        got, iv = result["fitted"][k], result["interval"].get(k)
        inside = iv is not None and iv[0] <= v <= iv[1]
        goal = "within 20 %" if abs(got - v) <= 0.2 * v else "in interval" if inside else "MISSED"
        ivs = "none" if iv is None else f"[{iv[0]:.3f}, {iv[1]:.3f}]"
        print(
            f"{k:26s} {v:7.3f} {got:9.3f} {result['spread'][k]:9.3f} {100 * (got - v) / v:+6.0f} %"
            f"   {ivs:17s} {goal}"
        )
    print(f"({result['trials']} trials; {result['indistinguishable']} points indistinguishable)")
    print("compare vs target        score mean [min, max]      raw mean [min, max]")
    for name in ("floor", "pairs", "fitted_runs", "defaults"):
        s, r = result[name]["score"], result[name]["raw"]
        print(
            f"{name:10s} {s['mean']:8.3f} [{s['min']:.3f}, {s['max']:.3f}]   "
            f"{r['mean']:+8.3f} [{r['min']:+.3f}, {r['max']:+.3f}]"
        )
    print("pause_probability  detected pause fraction  model paused (legs)")
    for row in result["pause_sensitivity"]:
        print(
            f"{row['pause_probability']:17.1f} {row['detected']:24.3f} {row['model_paused']:20.3f}"
        )
    return (
        0 if all(math.isfinite(result[n]["raw"]["mean"]) for n in ("floor", "fitted_runs")) else 1
    )


if __name__ == "__main__":
    sys.exit(main())
