"""The calibration's interval: the points its score's noise cannot tell from the best."""

from __future__ import annotations

import hashlib
import math
from typing import Any

import numpy as np
import pytest

from pavsig_bench import calibrate as cal
from pavsig_bench.calibrate_interval import indistinguishable, pooled_noise_sd
from pavsig_bench.calibrate_search import grid_search, optuna_search
from pavsig_bench.calibrate_specs import FitSpec

# A landscape sharp along x (curvature 10 per unit^2) and flat along y, on [0, 1]^2.
SPECS = (
    FitSpec("plant.backlash_deg", 0.0, 1.0, 0.2),
    FitSpec("timing.loop_period_s", 0.0, 1.0, 0.2),
)


class _Synthetic:
    """An evaluator scoring 10 (x - 0.5)^2 plus, per seed, Gaussian noise of `noise_sd`
    drawn from a generator named by the point and the seed."""

    def __init__(self, noise_sd: float, seeds: int) -> None:
        self.noise_sd, self.seeds = noise_sd, seeds
        self.scores: dict[tuple[Any, ...], list[float]] = {}

    def run(self, points: Any) -> None:
        for p in points:
            if p in self.scores:
                continue
            per = []
            for s in range(self.seeds):
                name = hashlib.sha256(f"{p!r}:{s}".encode()).digest()
                rng = np.random.default_rng(int.from_bytes(name[:8], "little"))
                per.append(10 * (p[0] - 0.5) ** 2 + self.noise_sd * float(rng.standard_normal()))
            self.scores[p] = per

    def mean(self, p: tuple[Any, ...]) -> float:
        return math.fsum(self.scores[p]) / len(self.scores[p])

    def best(self) -> tuple[Any, ...]:
        return min(self.scores, key=lambda p: (self.mean(p), p))


def _fit(noise_sd: float, seeds: int = 2, method: str = "grid") -> tuple[Any, dict[str, Any]]:
    ev = _Synthetic(noise_sd, seeds)
    start = tuple(s.start for s in SPECS)
    if method == "grid":
        grid_search(ev, SPECS, start, 11, 1, None)
    else:
        optuna_search(ev, SPECS, start, "tpe", 3, 80, 8, None)
    best = ev.best()
    interval, near = cal.intervals(SPECS, ev.scores, best)
    return near, {"interval": interval, "best": best}


def _width(iv: list[float] | None) -> float:
    assert iv is not None
    return iv[1] - iv[0]


@pytest.mark.parametrize("method", ["grid", "tpe"])
def test_a_flat_direction_gets_a_wide_interval_a_sharp_one_a_narrow_one(method) -> None:
    """At noise 0.05 per seed, the flat leaf's interval is at least 3x the sharp leaf's, which
    holds the optimum 0.5 and is a small part of its range; both hold the best point. On the
    grid, which samples the flat leaf evenly, its interval spans most of its range; TPE crowds
    its points near its best, so there only the ratio is asserted."""
    near, res = _fit(0.05, method=method)
    x, y = (res["interval"][s.key] for s in SPECS)
    assert near is not None and len(near.points) >= 3
    assert _width(y) >= 3 * _width(x), (x, y)
    assert _width(x) <= 0.4 and x[0] <= 0.5 <= x[1], x
    if method == "grid":
        assert _width(y) >= 0.7, y
    for s, v in zip(SPECS, res["best"], strict=True):
        lo, hi = res["interval"][s.key]
        assert lo <= v <= hi


def test_a_noisier_score_gives_a_wider_interval() -> None:
    """The same landscape: its sharp leaf's interval widens as the score's noise grows, and the
    pooled noise estimate follows the noise put in (within 30 %, from 121 points x 2 seeds)."""
    quiet, q = _fit(0.01)
    loud, lo = _fit(0.3)
    assert quiet is not None and loud is not None
    assert _width(lo["interval"]["plant.backlash_deg"]) > 2 * _width(
        q["interval"]["plant.backlash_deg"]
    )
    assert abs(quiet.noise_sd - 0.01) < 0.003 and abs(loud.noise_sd - 0.3) < 0.09


def test_one_seed_per_point_gives_no_interval_and_says_so() -> None:
    """With one seed per point the noise cannot be estimated: no interval for any leaf (not
    an invented one), and the text says why."""
    near, res = _fit(0.05, seeds=1)
    assert near is None and all(v is None for v in res["interval"].values())
    assert pooled_noise_sd([[0.1], [0.2]]) == (pytest.approx(math.nan, nan_ok=True), 0)
    k = SPECS[0].key
    result = cal.CalibrationResult(
        fitted={k: 0.5}, spread={k: 0.1}, seed_spread={k: math.nan}, per_seed={},
        score_before=1.0, score_after=0.0, trials=3, wall_time_s=0.0, seeds=[1000],
        interval={k: None},
    )  # fmt: skip
    assert "no interval" in cal.spread_text(SPECS[0], result)
    assert "not estimated" in cal.interval_text(result)


def test_a_point_that_failed_a_seed_is_never_indistinguishable() -> None:
    """A point one of whose seeds could not be scored (inf) is left out of the set and of the
    noise estimate, however low its other seed scored."""
    scores = {(0.5,): [0.0, 0.02], (0.6,): [0.01, 0.03], (0.1,): [-5.0, math.inf]}
    near = indistinguishable(scores, (0.5,))
    assert near is not None and near.points == [(0.5,), (0.6,)]
    assert near.noise_sd == pytest.approx(math.sqrt(4 * 0.01**2 / 2))  # 2 points, 1 df each
