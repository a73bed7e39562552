"""The leg-spread study (studies/leg_spread.py): its scalar spread statistic is 0 for a run
against itself and grows with the person's timing noise, and the script runs scaled down."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

from pavsig_bench.calibrate import simulate_in_memory
from pavsig_sim.core.config import Config, with_values
from studies import leg_spread

ROOT = Path(__file__).resolve().parents[1]


def test_the_spread_statistic_is_zero_on_itself_and_sees_timing_noise() -> None:
    """Against itself: z_sd 0 and the compare term at or below its noise floor; a person with
    four times the timing noise (same seed) has wider legs."""
    base = with_values(Config(), {"operator.kind": "human", "trial.motions": 12, "seed": 5})
    a = simulate_in_memory(base)
    self_stats = leg_spread.leg_stats(a, a)
    assert self_stats["z_sd"] == 0.0 and self_stats["term"] <= 0.0
    assert self_stats["spread_term"] <= 0.0
    noisy = simulate_in_memory(with_values(base, {"human.timing_cv": 0.4}))
    quiet = simulate_in_memory(with_values(base, {"human.timing_cv": 0.1}))
    n, q = leg_spread.leg_stats(noisy, a), leg_spread.leg_stats(quiet, a)
    assert n["leg_sd_s"] > q["leg_sd_s"], (n, q)


def test_the_study_runs_scaled_down() -> None:
    """--seeds 2 --motions 3 --json: every configuration at both seed groups, finite stats."""
    ran = subprocess.run(
        [sys.executable, "-m", "studies.leg_spread", "--seeds", "2", "--motions", "3", "--json"],
        capture_output=True, text=True, cwd=ROOT, timeout=600, check=False,
    )  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    res = json.loads(ran.stdout)
    assert set(res["configs"]) == {"truth", "fitted", "timing_cv only", "reversal_s only"}
    for by in res["configs"].values():
        assert [len(by[g]) for g in ("fit seeds", "other seeds")] == [2, 2]
        rows = [r for rows in by.values() for r in rows]
        assert all(r["leg_sd_s"] > 0 and r["z_sd"] >= 0 for r in rows)
        assert all(math.isfinite(r["spread_term"]) for r in rows)
