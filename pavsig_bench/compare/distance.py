"""Distances between two runs, metric by metric, and one overall score.

Each metric of :mod:`pavsig_bench.compare.legs` gives one value per leg; for each metric and
each direction the two runs' values are compared as distributions:

- ``w1``: the Wasserstein-1 distance (the mean horizontal gap between the two empirical CDFs),
  in the metric's own unit;
- ``ks``: the Kolmogorov-Smirnov statistic (the largest vertical gap, 0..1);
- ``d``: w1 divided by the pooled within-run standard deviation (floored at the metric's
  resolution, so two identical, constant runs score 0 and not 0/0): a standardized effect size,
  comparable across metrics. Two seeds of one configuration typically give d below ~0.5;
- a bootstrap interval of the excess over the noise floor (below), from resampling legs within
  each run (legs are the unit of replication). Resampling with replacement clumps values and so
  inflates any distance; the resampled values are therefore shifted by their bias (their mean
  minus the estimate) before the 2.5 and 97.5 percentiles are taken, and the estimate is kept
  inside its interval (a plain percentile interval of a biased bootstrap can miss it: "0.00
  (95% bootstrap [0.09, 0.21])"). Read it as the spread of the estimate, not as a test (that
  is what the noise floor and a seed-to-seed baseline are for).

A spread term (``SPREAD_TERMS``: ``leg_spread``, the leg durations) is judged by its spread
alone (:func:`spread_distance`): a W1 over the pooled sd barely moves when only the sd does
(0.31 for normal samples whose sd differ by half, within the noise below), so its ``w1`` is
|ln(sd_a / sd_b)| and its ``d`` that log ratio's z statistic put on d's scale.

With a few dozen legs per run, d of two samples of *one* distribution is not 0 but typically
0.3-0.5: sampling noise. So each d is also given relative to that noise floor: ``d_null`` is the
mean d over `n_null` random relabellings of the pooled legs into two groups of the same sizes
(a permutation null), and ``excess`` = d - d_null. The overall score is the mean excess over
every (metric, direction) both runs can give, each capped at `D_CAP` so that one metric on a
different scale (a different loop rate, say) cannot swamp the others, and the mean floored at
0. Excesses are not clipped one by one, so noise cancels instead of adding up: 0 means "no
more different than two random halves of the pooled legs", and metrics that do differ stand
out instead of being averaged away with the many that do not.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from pavsig_bench.compare.legs import (
    DEFAULT_FALSE_MARGIN_TICKS,
    DEFAULT_HYSTERESIS_TICKS,
    METRICS,
    LegTable,
    leg_table,
    record_summary,
)
from pavsig_sim.core.errors import ConfigError, PavsigError
from pavsig_sim.core.records import Record

D_CAP = 10.0
MIN_LEGS = 2
DIRECTIONS = ((1, "right"), (-1, "left"))
# Resolution of each metric: the floor of its scale (same unit as the metric).
FLOORS: dict[str, float] = {
    "extreme_ticks": 1.0,
    "contact": 0.05,
    "overshoot_ticks": 1.0,
    "latency_s": 0.002,
    "dwell_s": 0.002,
    "speed_units": 0.5,
    "pred_signal": 1.0,
    "pred_visited": 1.0,
    "false_tokens": 0.05,
    "period_s": 1e-4,
    "leg_duration_s": 0.002,
    "leg_spread": 0.002,
    "stop_spread_ticks": 1.0,
    "pause": 0.05,
    "cue_latency_s": 0.002,
    "wrong_wall_cue": 0.05,
}
# The terms of the score that describe the plant and those that describe the operator (the
# person): `--weight` presets (a term in neither set counts for both).
OPERATOR_TERMS = (
    "leg_duration_s", "leg_spread", "stop_spread_ticks", "pause", "cue_latency_s",
    "wrong_wall_cue",
)  # fmt: skip
# Terms compared by their spread alone (spread_distance), not as distributions.
SPREAD_TERMS = frozenset({"leg_spread"})


def _cdf_gaps(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|F_u - F_v| on each interval between consecutive pooled values, and the widths."""
    u, v = np.sort(u), np.sort(v)
    allv = np.sort(np.concatenate([u, v]))
    cu = np.searchsorted(u, allv[:-1], side="right") / u.size
    cv = np.searchsorted(v, allv[:-1], side="right") / v.size
    return np.abs(cu - cv), np.diff(allv)


def wasserstein1(u: np.ndarray, v: np.ndarray) -> float:
    """Wasserstein-1 distance between two 1-D samples (same unit as the samples)."""
    gaps, widths = _cdf_gaps(np.asarray(u, float), np.asarray(v, float))
    return float(np.sum(gaps * widths))


def ks_statistic(u: np.ndarray, v: np.ndarray) -> float:
    """Two-sample Kolmogorov-Smirnov statistic (0..1)."""
    gaps, _ = _cdf_gaps(np.asarray(u, float), np.asarray(v, float))
    return float(gaps.max()) if gaps.size else 0.0


def spread_distance(u: np.ndarray, v: np.ndarray, floor: float) -> tuple[float, float]:
    """(|ln(sd_u / sd_v)|, its effect size on d's scale) of two samples (sd floored at
    `floor`, in the samples' unit).

    The log ratio's standard error is the pooled-kurtosis one of Bonett (2006, "Robust
    confidence interval for a ratio of standard deviations", Appl. Psychol. Meas. 30:432),
    Var(ln s^2) ~ (kurt - (n - 3) / n) / (n - 1) per sample, the kurtosis pooled over both
    samples, each centred at its own mean. It is the normal-theory 1 / (2 (n - 1)) for ln s
    when the kurtosis is 3; leg durations are skewed (a pause lengthens a few legs), and under
    heavier tails the normal-theory z would overstate every difference and make the term's
    scale depend on how often the person pauses. The z statistic grows as sqrt(n), unlike d;
    multiplied by sqrt(1/n_u + 1/n_v) it becomes the location shift, in pooled sd, that a
    two-sample comparison of these sizes would detect as surely (for normal samples about
    sqrt(2) |ln(sd ratio)|), so one weight means the same for this term as for the others."""
    nu, nv = u.size, v.size
    du, dv = u - float(np.mean(u)), v - float(np.mean(v))
    ssu, ssv = float(np.sum(du * du)), float(np.sum(dv * dv))
    sd_u = max(math.sqrt(ssu / (nu - 1)), floor)
    sd_v = max(math.sqrt(ssv / (nv - 1)), floor)
    ratio = abs(math.log(sd_u / sd_v))
    if ratio == 0.0:
        return 0.0, 0.0
    # ratio > 0: the floored sds differ, so at least one sample varies and ssu + ssv > 0.
    kurt = (nu + nv) * float(np.sum(du**4) + np.sum(dv**4)) / (ssu + ssv) ** 2
    # kurt >= 1 > (n - 3) / n (Cauchy-Schwarz), so each variance is positive.
    var = (kurt - (nu - 3) / nu) / (nu - 1) + (kurt - (nv - 3) / nv) / (nv - 1)
    z = ratio / (0.5 * math.sqrt(var))
    return ratio, z * math.sqrt(1.0 / nu + 1.0 / nv)


def standardized(metric: str, u: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """(w1, d): the Wasserstein distance and its standardized form w1 / pooled sd; for a
    spread term, :func:`spread_distance` instead."""
    if metric in SPREAD_TERMS:
        return spread_distance(u, v, FLOORS[metric])
    w1 = wasserstein1(u, v)
    sd = float(np.sqrt((np.var(u) + np.var(v)) / 2.0))
    return w1, w1 / max(sd, FLOORS[metric])


@dataclass(frozen=True)
class MetricDistance:
    """One metric in one direction: both runs' sample sizes and means, and the distances."""

    metric: str
    direction: str
    unit: str
    n_a: int
    n_b: int
    mean_a: float
    mean_b: float
    w1: float
    ks: float
    d: float
    d_null: float  # mean d of permuted labels: the sampling-noise floor
    excess: float  # d - d_null (negative: closer than noise): what enters the score
    excess_low: float  # bootstrap 2.5 % of the excess
    excess_high: float  # bootstrap 97.5 % of the excess


@dataclass
class Comparison:
    """The outcome of comparing run A with run B."""

    distances: list[MetricDistance]
    score: float
    score_low: float
    score_high: float
    skipped: list[dict[str, str]] = field(default_factory=list)
    summary_a: dict[str, Any] = field(default_factory=dict)
    summary_b: dict[str, Any] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    raw_score: float = math.nan  # the weighted mean excess before the floor at 0

    def to_dict(self) -> dict[str, Any]:
        """Plain data for JSON."""
        return asdict(self)


def pooled_walls(*tables: LegTable) -> dict[int, float]:
    """Median contact position per side over all given runs (one wall for both runs)."""
    walls = {}
    for d, _ in DIRECTIONS:
        v = np.concatenate([t.contact_positions.get(d, np.zeros(0)) for t in tables])
        if v.size:
            walls[d] = float(np.median(v))
    return walls


def shifted_interval(
    estimate: float, boots: np.ndarray, floor: float = -np.inf
) -> tuple[float, float]:
    """95 % bootstrap interval of `estimate` from resampled values `boots`, each shifted by the
    bootstrap's bias (mean of `boots` - estimate), at least `floor`, holding the estimate."""
    shifted = boots - (float(np.mean(boots)) - estimate)
    lo, hi = (max(floor, float(q)) for q in np.percentile(shifted, [2.5, 97.5]))
    est = max(floor, estimate)
    return min(lo, est), max(hi, est)


def _samples(table: LegTable, metric: str, d: int, skip_motions: int) -> np.ndarray:
    sel = (table.direction == d) & (table.motion >= skip_motions)
    x = table.values[metric][sel]
    kept: np.ndarray = x[~np.isnan(x)]
    return kept


def compare_tables(
    ta: LegTable,
    tb: LegTable,
    *,
    metrics: Sequence[str] | None = None,
    n_boot: int = 200,
    n_null: int = 50,
    rng: np.random.Generator | None = None,
    skip_motions: int = 0,
    weights: Mapping[str, float] | None = None,
) -> Comparison:
    """Distances between two leg tables (see the module doc). `n_boot` = 0 skips the
    bootstrap (calibration does, to save time), `n_null` = 0 the noise floor; `rng` drives
    both resamplings (default: a fixed seed, so the same two runs always score the same).
    `weights` (term -> weight >= 0, default 1) weight each metric's terms in the score; a
    metric of weight 0 is left out."""
    names = list(metrics) if metrics is not None else list(METRICS)
    for name in names:
        if name not in METRICS:
            raise PavsigError(f"--metric: expected one of {', '.join(METRICS)}, got {name!r}")
    w_of = check_weights(weights)
    names = [n for n in names if w_of.get(n, 1.0) > 0]
    if rng is None:
        rng = np.random.default_rng(0)
    pairs: list[tuple[str, int, str, np.ndarray, np.ndarray]] = []
    skipped: list[dict[str, str]] = []
    for name in names:
        for d, dname in DIRECTIONS:
            if name not in ta.available or name not in tb.available:
                side = "A" if name not in ta.available else "B"
                skipped.append(
                    {"metric": name, "direction": dname, "reason": f"run {side} does not record it"}
                )
                continue
            u, v = _samples(ta, name, d, skip_motions), _samples(tb, name, d, skip_motions)
            if u.size < MIN_LEGS or v.size < MIN_LEGS:
                skipped.append(
                    {
                        "metric": name,
                        "direction": dname,
                        "reason": f"too few legs with a value (A {u.size}, B {v.size})",
                    }
                )
                continue
            pairs.append((name, d, dname, u, v))

    null = np.zeros(len(pairs))
    if n_null > 0:
        prng = np.random.default_rng(0) if rng is None else rng
        for j, (name, _, _, u, v) in enumerate(pairs):
            pooled = np.concatenate([u, v])
            acc = 0.0
            for _ in range(n_null):
                perm = prng.permutation(pooled)
                acc += standardized(name, perm[: u.size], perm[u.size :])[1]
            null[j] = acc / n_null
    boots = np.full((len(pairs), max(n_boot, 0)), np.nan)
    if n_boot > 0:
        assert rng is not None
        for j, (name, _, _, u, v) in enumerate(pairs):
            for i in range(n_boot):
                bu = u[rng.integers(0, u.size, u.size)]
                bv = v[rng.integers(0, v.size, v.size)]
                boots[j, i] = standardized(name, bu, bv)[1] - null[j]
    out: list[MetricDistance] = []
    ds = []
    ws = np.asarray([w_of.get(p[0], 1.0) for p in pairs], dtype=float)
    for j, (name, _, dname, u, v) in enumerate(pairs):
        w1, dist = standardized(name, u, v)
        excess = dist - float(null[j])
        ds.append(excess)
        lo, hi = shifted_interval(excess, boots[j]) if n_boot > 0 else (np.nan, np.nan)
        out.append(
            MetricDistance(
                name,
                dname,
                METRICS[name][0],
                int(u.size),
                int(v.size),
                float(u.mean()),
                float(v.mean()),
                w1,
                ks_statistic(u, v),
                dist,
                float(null[j]),
                excess,
                float(lo),
                float(hi),
            )
        )
    if not ds:
        raise PavsigError(
            "compare: no metric has at least 2 legs with a value in both runs "
            "(are both records long enough to reverse twice each way?)"
        )
    raw = float(np.average(np.minimum(ds, D_CAP), weights=ws))
    score = max(0.0, raw)
    if n_boot > 0:
        per_boot = np.average(np.minimum(boots, D_CAP), axis=0, weights=ws)
        s_lo, s_hi = shifted_interval(raw, per_boot, floor=0.0)
    else:
        s_lo = s_hi = float("nan")
    return Comparison(
        out,
        score,
        s_lo,
        s_hi,
        skipped,
        record_summary(ta),
        record_summary(tb),
        {
            "n_boot": n_boot,
            "n_null": n_null,
            "skip_motions": skip_motions,
            "d_cap": D_CAP,
            "weights": dict(w_of),
        },  # fmt: skip
        raw,
    )


def check_weights(weights: Mapping[str, float] | None) -> dict[str, float]:
    """`weights` checked: known metric names, finite weights >= 0, not all 0."""
    out = dict(weights or {})
    for name, w in out.items():
        if name not in METRICS:
            raise ConfigError("--weight", f"a metric ({', '.join(METRICS)})", name)
        if not (math.isfinite(w) and w >= 0):
            raise ConfigError(f"--weight {name}", "a finite weight >= 0", w)
    if out and all(out.get(n, 1.0) == 0 for n in METRICS):
        raise ConfigError("--weight", "at least one metric with a weight > 0", "all 0")
    return out


def parse_weights(items: Sequence[str]) -> dict[str, float]:
    """`--weight NAME=W` (repeatable); NAME may also be `plant` or `operator`, the metrics
    of that side (OPERATOR_TERMS, or all the others)."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            w = float(value)
        except ValueError:
            raise ConfigError("--weight", "NAME=WEIGHT", item) from None
        if not sep:
            raise ConfigError("--weight", "NAME=WEIGHT", item)
        name = name.strip()
        plant = tuple(m for m in METRICS if m not in OPERATOR_TERMS)
        side = {"operator": OPERATOR_TERMS, "plant": plant}.get(name)
        for n in side or (name,):
            out[n] = w
    return check_weights(out)


def compare_records(
    a: Record,
    b: Record,
    *,
    metrics: Sequence[str] | None = None,
    n_boot: int = 200,
    n_null: int = 50,
    rng: np.random.Generator | None = None,
    skip_motions: int = 0,
    weights: Mapping[str, float] | None = None,
    hysteresis_ticks: float = DEFAULT_HYSTERESIS_TICKS,
    false_margin_ticks: float = DEFAULT_FALSE_MARGIN_TICKS,
) -> tuple[Comparison, LegTable, LegTable]:
    """Compare two records leg by leg; both are judged against one wall per side (the median
    contact position over both runs), so false tokens mean the same thing in each."""
    for key, value in (
        ("hysteresis_ticks", hysteresis_ticks),
        ("false_margin_ticks", false_margin_ticks),
    ):
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 1):
            # Less than one encoder tick of retreat is read noise: every tick a "reversal".
            raise ConfigError(key, "a finite number of encoder ticks >= 1", value)
    opts = {"hysteresis_ticks": hysteresis_ticks, "false_margin_ticks": false_margin_ticks}

    def legs(record: Record, walls: dict[int, float] | None = None) -> LegTable:
        return leg_table(
            record,
            hysteresis_ticks=hysteresis_ticks,
            false_margin_ticks=false_margin_ticks,
            walls=walls,
        )

    ta, tb = legs(a), legs(b)
    walls = pooled_walls(ta, tb)
    ta, tb = legs(a, walls), legs(b, walls)
    cmp = compare_tables(
        ta, tb, metrics=metrics, n_boot=n_boot, rng=rng, skip_motions=skip_motions,
        weights=weights,
    )  # fmt: skip
    cmp.settings.update(opts)
    cmp.settings["walls_ticks"] = {("right" if d > 0 else "left"): w for d, w in walls.items()}
    return cmp, ta, tb
