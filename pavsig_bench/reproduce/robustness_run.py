"""`pavsig reproduce --robustness` end to end: the study's sweep (designed in
:mod:`~pavsig_bench.reproduce.robustness`), every claim judged at every setting, and
ROBUSTNESS.md, robustness.json and the figures (:mod:`~pavsig_bench.reproduce.robustness_report`).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pavsig_bench.reproduce.claims import load
from pavsig_bench.reproduce.measures import CLAIM_MEASURES, DESCRIPTIVE
from pavsig_bench.reproduce.robustness import (
    ROBUSTNESS,
    ROBUSTNESS_JSON,
    SettingResult,
    judge_settings,
    robustness_sweep,
)
from pavsig_bench.reproduce.robustness_report import figures as draw
from pavsig_bench.reproduce.robustness_report import summary_json, write_report
from pavsig_bench.sweep.executors import Executor
from pavsig_bench.sweep.runner import SweepOutcome, run_sweep
from pavsig_bench.sweep.store import read_summary
from pavsig_sim.core.config import Config


@dataclass
class Robustness:
    """What one robustness run did."""

    results: list[SettingResult]
    report: Path
    outcome: SweepOutcome
    figures: list[Path]
    json: dict[str, Any]
    indicative: bool
    wall_s: float

    @property
    def summary_line(self) -> str:
        """One line for stderr."""
        lhs = [r for r in self.results if r.setting.study == "latin_hypercube"]
        return (
            f"{len(self.results)} settings ({len(lhs)} Latin-hypercube) judged in "
            f"{self.wall_s:.0f} s; see {self.report}"
        )


def _values_by_point(directory: Path, n_points: int) -> list[dict[str, list[float]]]:
    """measure -> per-seed values, for each point (finished rows only)."""
    out: list[dict[str, list[float]]] = [
        {m: [] for m in (*CLAIM_MEASURES, *DESCRIPTIVE)} for _ in range(n_points)
    ]
    for row in sorted(read_summary(directory), key=lambda r: (int(r["point"]), int(r["seed"]))):
        if row["status"] != "ok":
            continue
        for m, vals in out[int(row["point"])].items():
            text = row.get(f"m_{m}")
            vals.append(float(text) if text not in (None, "") else math.nan)
    return out


def robustness(
    base: Config,
    out: Path,
    executor: Executor,
    *,
    quick: bool = False,
    seeds: int | None = None,
    samples: int | None = None,
    base_seed: int = 0,
    progress: bool = True,
    fmt: str = "png",
    force: bool = False,
) -> Robustness:
    """Run the robustness study into `out` (resuming, or with `force` starting again), judge
    every claim at every setting, write ROBUSTNESS.md, robustness.json and the figures."""
    from pavsig_bench.outputs import figure_names

    claims = load()
    r = claims.robustness
    n_seeds = seeds if seeds is not None else (r["quick_seeds"] if quick else r["seeds"])
    sweep, p = robustness_sweep(base, claims, quick, samples, n_seeds, base_seed)
    t0 = time.monotonic()
    outcome = run_sweep(
        sweep, out, executor, records=False, progress=progress, plots=False, force=force,
        retry_failed=True,
        also_owned=(ROBUSTNESS, ROBUSTNESS_JSON, *figure_names("robustness_*", "hypotheses")),
    )  # fmt: skip
    wall = time.monotonic() - t0
    results = judge_settings(claims, p, _values_by_point(outcome.directory, len(p.points)))
    indicative = quick or n_seeds < r["seeds"]
    figs = draw(claims, results, out, fmt)
    report = write_report(
        out, claims=claims, results=results, plan=p, seeds=n_seeds, wall_s=wall,
        where=executor.description, trials=sweep.n_trials, figures=figs, indicative=indicative,
        failed=outcome.failed, resumed=outcome.skipped,
    )  # fmt: skip
    data = summary_json(claims, results, indicative=indicative, wall_s=wall,
                        trials=sweep.n_trials)  # fmt: skip
    (out / ROBUSTNESS_JSON).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return Robustness(results, report, outcome, figs, data, indicative, wall)
