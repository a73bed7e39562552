"""The evaluated points a calibration's score cannot tell from its best, and per fitted leaf
the interval they span (docs/compare.md, "Uncertainty", argues the definition).

Every point is scored at the same n seeds. The score's seed-to-seed noise sigma is the pooled
within-point sd of the per-seed scores, over every point all of whose seeds scored (N points,
N(n-1) degrees of freedom). A point p is indistinguishable from the best point b when
mean(p) - mean(b) <= t(1 - LEVEL, N(n-1)) * sigma * sqrt(2/n): the one-sided test, at LEVEL,
of "p scores worse than b" does not reject. The standard error treats the two means as
independent; the shared seeds make them positively correlated, so the true error of the
difference is smaller and the set is, if anything, too large (conservative). With one seed per
point there is no noise estimate, and no interval is given (None), not an invented one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from scipy.stats import t as student_t  # type: ignore[import-untyped]

LEVEL = 0.05  # one-sided level of "worse than the best"


@dataclass(frozen=True)
class Indistinguishable:
    """The points the score cannot tell from the best, and the noise that decided it."""

    points: list[tuple[Any, ...]]  # best first, then the others in their evaluation order
    noise_sd: float  # pooled sd of one seed's score (the score's units)
    threshold: float  # largest mean-score excess over the best still indistinguishable


def pooled_noise_sd(scores: Sequence[Sequence[float]]) -> tuple[float, int]:
    """The pooled within-point sd of the per-seed scores and its degrees of freedom, over the
    points whose every seed scored (finite); (nan, 0) when there are none or one seed each."""
    ss, df = 0.0, 0
    for per in scores:
        if len(per) < 2 or not all(math.isfinite(v) for v in per):
            continue
        m = math.fsum(per) / len(per)
        ss += math.fsum((v - m) ** 2 for v in per)
        df += len(per) - 1
    return (math.sqrt(ss / df), df) if df else (math.nan, 0)


def indistinguishable(
    scores: dict[tuple[Any, ...], list[float]], best: tuple[Any, ...]
) -> Indistinguishable | None:
    """The points of `scores` (per-seed scores at the same seeds) whose mean is not
    distinguishable from that of `best` (module doc); None with one seed per point or no
    finite point to pool the noise from."""
    sd, df = pooled_noise_sd(list(scores.values()))
    n = len(scores[best])
    if df == 0 or not math.isfinite(sum(scores[best])):
        return None
    threshold = float(student_t.ppf(1 - LEVEL, df)) * sd * math.sqrt(2 / n)
    mean_b = math.fsum(scores[best]) / n
    near = [
        p
        for p, per in scores.items()
        if p != best and math.isfinite(sum(per)) and math.fsum(per) / n - mean_b <= threshold
    ]
    return Indistinguishable([best, *near], sd, threshold)


def leaf_interval(values: Sequence[Any], categorical: bool) -> list[Any]:
    """One leaf over the indistinguishable points: [lo, hi] for a number, the distinct
    values (in their first order) for a choice or a flag."""
    if categorical:
        return list(dict.fromkeys(values))
    return [float(min(values)), float(max(values))]
