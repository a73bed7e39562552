"""Fitting simulator parameters to a target record by minimizing the compare score.

The candidates come from Optuna's TPE (default) or CMA-ES by ask/tell, or from a
coarse-to-fine grid (pavsig_bench/calibrate_search.py). Every candidate is simulated with the
same seeds (common random numbers), so differences between candidates are differences of the
parameters, not of luck.

Each batch of candidates is a sweep (:mod:`pavsig_bench.sweep`): one point per candidate, the
shared seeds at every point, the trial :func:`score_trial` simulating in memory and scoring
against the target's legs on the worker, so local processes and a Dask cluster both run it.
Each batch's rows are kept in ``TRIALS/round-<r>/``. The search is deterministic given its
inputs (the sampler is seeded from the run's seed), so re-running an interrupted calibration
asks the same batches, finds their finished trials there and runs only the rest.

Uncertainty, per fitted leaf: the standard deviation of that leaf over the best tenth (at
least 3) of the evaluated points, the values the search could not tell apart from the best;
the seed-to-seed spread (for each seed alone the point with its lowest score; the sd of those
per-seed optima) is reported beside it. The second alone understates: when one point is best
at every seed it is 0 whatever the landscape. A choice leaf or a flag has no sd: its spread is
the share (0 to 1) of the best tenth that chose the fitted value, its seed spread the share of
the per-seed optima that did. The interval (pavsig_bench/calibrate_interval.py) accounts for the
score's own noise: per leaf the range over the points whose mean score a one-sided test cannot
tell from the best's (for a choice or a flag the values they chose); none with one seed.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pavsig_bench import calibrate_search as search
from pavsig_bench.calibrate_interval import (
    LEVEL,
    Indistinguishable,
    indistinguishable,
    leaf_interval,
)
from pavsig_bench.calibrate_search import METHODS
from pavsig_bench.calibrate_specs import FitSpec
from pavsig_bench.calibrate_specs import parse_specs as parse_specs  # the command's entry
from pavsig_bench.compare.distance import DIRECTIONS, MIN_LEGS, compare_tables
from pavsig_bench.compare.legs import LegTable, leg_table
from pavsig_bench.sweep.executors import Executor
from pavsig_bench.sweep.grid import Point, PointList
from pavsig_bench.sweep.plan import Sweep
from pavsig_bench.sweep.runner import run_sweep
from pavsig_bench.sweep.store import read_summary
from pavsig_sim.core.config import Config, leaf_field, leaves, to_dict, with_values
from pavsig_sim.core.errors import ConfigError, PavsigError, RecordError
from pavsig_sim.core.records import MemorySink, Record
from pavsig_sim.loop.run import simulate

SEED_BASE = 1000  # simulation seeds start here (never the target's own seed)
CAP_FACTOR = 4.0  # simulated trials stop at this many times the target's duration...
MIN_CAP_S = 10.0  # ...but never sooner than this (s)
SCORE_TRIAL = "pavsig_bench.calibrate:score_trial"
ROUND_PREFIX = "round-"
BEST_K_SHARE = 0.1  # the uncertainty is the spread of the best tenth of the points...
BEST_K_MIN = 3  # ...and of at least this many


@dataclass
class CalibrationResult:
    """The fit: values, their seed-to-seed spread, scores before and after, and the cost."""

    fitted: dict[str, Any]  # a number, or a choice leaf's or a flag's value
    spread: dict[str, float]  # sd over the best-k evaluated points, or a share (module doc)
    seed_spread: dict[str, float]  # sd (or share) of the per-seed optima (nan with one seed)
    per_seed: dict[str, list[Any]]
    score_before: float
    score_after: float
    trials: int
    wall_time_s: float
    seeds: list[int]
    method: str = "tpe"
    evaluations: list[dict[str, Any]] = field(default_factory=list)
    # per leaf [lo, hi] (a choice's values) over the points indistinguishable from the best;
    # None with one seed per point (no noise estimate)
    interval: dict[str, list[Any] | None] = field(default_factory=dict)
    indistinguishable: int | None = None  # how many points (the best among them)
    score_noise_sd: float | None = None  # pooled sd of one seed's score

    def to_dict(self) -> dict[str, Any]:
        """Plain data for JSON."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def simulate_in_memory(cfg: Config) -> Record:
    """One simulated trial as an in-memory Record (no files; calibration runs many)."""
    sink = MemorySink()
    simulate(cfg, sink=sink)
    return sink.to_record({"config": to_dict(cfg), "seed": cfg.seed})


def score_trial(
    cfg: Config,
    out: Path | None = None,
    *,
    target: LegTable,
    walls: dict[int, float] | None = None,
    weights: dict[str, float] | None = None,
) -> dict[str, Any]:
    """A sweep trial: simulate `cfg` in memory and score it against the `target` legs (the
    compare score, judged against `walls`); inf for a run too short to compare at all."""
    sink = MemorySink()
    summary = simulate(cfg, sink=sink)
    record = sink.to_record({"config": to_dict(cfg), "seed": cfg.seed})
    try:
        cmp = compare_tables(target, leg_table(record, walls=walls), n_boot=0, weights=weights)
    except PavsigError:
        return {**summary, "score": math.inf, "raw_score": math.inf}
    # The score floored at 0 ties every point within the noise; the unfloored mean excess
    # still ranks them, so the search minimizes that.
    return {**summary, "score": cmp.score, "raw_score": cmp.raw_score}


def _leaves_at(specs: Sequence[FitSpec], point: Sequence[Any]) -> dict[str, Any]:
    values: dict[str, Any] = {}
    for s, v in zip(specs, point, strict=True):
        kind = type(leaf_field(s.key).default)
        values[s.key] = v if s.categorical else round(v) if kind is int else float(v)
    return values


def _config_at(base: Config, specs: Sequence[FitSpec], point: Sequence[Any]) -> Config:
    return with_values(base, _leaves_at(specs, point))


def trial_cap_s(target: Record, base: Config) -> float:
    """The time cap of every simulated trial: `trial.max_time_s`, lowered to CAP_FACTOR times
    the target's duration (at least MIN_CAP_S). A simulation that needs several times the
    target's duration for the same motions is far from it whatever it does next; the cap keeps
    a stuck corner of the grid cheap (the command says so on stderr)."""
    t = target.columns["t_s"]
    if len(t) < 2:
        return base.trial.max_time_s
    return min(base.trial.max_time_s, max(MIN_CAP_S, CAP_FACTOR * float(t[-1] - t[0])))


def target_digest(table: LegTable, walls: dict[int, float]) -> str:
    """Short hash of what the trials are scored against (identifies a calibration's rounds)."""
    h = hashlib.sha256()
    for arr in (table.direction, table.motion, *(table.values[k] for k in sorted(table.values))):
        h.update(np.ascontiguousarray(arr).tobytes())
    h.update(repr(sorted(table.available)).encode())
    h.update(repr(sorted(walls.items())).encode())
    return h.hexdigest()[:16]


def check_target_legs(table: LegTable, target_dir: str | Path) -> None:
    """Refuse a target a simulation cannot be compared with: fewer than MIN_LEGS legs (the
    operator's sweeps from one reversal to the next) each way."""
    counts = {name: int(np.count_nonzero(table.direction == d)) for d, name in DIRECTIONS}
    if all(n < MIN_LEGS for n in counts.values()):
        raise RecordError(
            f"{target_dir}: the target has no operator legs to fit (legs right "
            f"{counts['right']}, left {counts['left']}; at least {MIN_LEGS} one way are needed)"
        )


def check_trials_dir(directory: Path) -> None:
    """Refuse a --trials folder holding anything but a calibration's round folders."""
    if directory.exists() and not directory.is_dir():
        raise ConfigError("--trials", "a folder", f"{directory} (a file)")
    if directory.is_dir():
        for entry in sorted(directory.iterdir()):
            if not (entry.is_dir() and entry.name.startswith(ROUND_PREFIX)):
                raise ConfigError(
                    "--trials",
                    f"an empty folder or one holding only {ROUND_PREFIX}N folders",
                    f"{directory} (holds {entry.name})",
                )


class _Trials:
    """Every point evaluated so far: its per-seed scores, each batch of points one sweep in
    `TRIALS/round-<r>/` (a re-run finds a batch's finished trials there and runs the rest)."""

    def __init__(
        self,
        sweep_args: dict[str, Any],
        specs: Sequence[FitSpec],
        seed_list: list[int],
        executor: Executor,
        trials_dir: Path,
        progress: bool,
    ) -> None:
        self.sweep_args, self.specs, self.seed_list = sweep_args, specs, seed_list
        self.executor, self.trials_dir, self.progress = executor, trials_dir, progress
        self.keys = tuple(s.key for s in specs)
        self.scores: dict[tuple[Any, ...], list[float]] = {}
        self.trials = 0
        self.failed = 0
        self.batches = 0

    def run(self, points: Sequence[tuple[Any, ...]]) -> None:
        """Score `points` (those not yet scored) at every seed, as one sweep."""
        self.batches += 1
        todo = [p for p in dict.fromkeys(points) if p not in self.scores]
        if not todo:
            return
        seeds = tuple(self.seed_list)
        plan = PointList(
            self.keys,
            tuple(
                Point(dict(zip(self.keys, p, strict=True)), _leaves_at(self.specs, p), seeds=seeds)
                for p in todo
            ),
        )
        metrics = ("score", "raw_score")
        sweep = Sweep(plan=plan, seeds=len(seeds), trial=SCORE_TRIAL, metrics=metrics,
                      **self.sweep_args)  # fmt: skip
        try:
            outcome = run_sweep(
                sweep, self.trials_dir / f"{ROUND_PREFIX}{self.batches}", self.executor,
                progress=self.progress, plots=False,
            )  # fmt: skip
        except ConfigError as exc:
            if exc.key != "--out":
                raise
            raise ConfigError("--trials", exc.expected, exc.given) from None
        rows = {(int(r["point"]), int(r["seed"])): r for r in read_summary(outcome.directory)}
        for i, p in enumerate(todo):
            per = []
            for s in self.seed_list:
                row = rows.get((i, s))
                ok = row is not None and row["status"] == "ok"
                self.failed += not ok
                per.append(float(row["raw_score"]) if ok and row is not None else math.inf)
            self.scores[p] = per
        self.trials += len(todo) * len(self.seed_list)

    def mean(self, p: tuple[Any, ...]) -> float:
        """The mean unfloored score of `p` over the seeds (inf if a seed failed or was too
        short to compare)."""
        return float(np.mean(self.scores[p]))

    def best(self) -> tuple[Any, ...]:
        return min(self.scores, key=lambda p: (self.mean(p), p))

    def best_k(self, k: int) -> list[tuple[Any, ...]]:
        """The `k` points with the lowest mean score, best first."""
        return sorted(self.scores, key=lambda p: (self.mean(p), p))[:k]

    def best_for_seed(self, i: int) -> tuple[Any, ...]:
        """The point with the lowest score at the i-th shared seed alone."""
        return min(self.scores, key=lambda p: (self.scores[p][i], p))


def calibrate(
    target: Record,
    base: Config,
    specs: Sequence[FitSpec],
    executor: Executor,
    trials_dir: str | Path,
    *,
    seeds: int = 2,
    method: str = "tpe",
    budget: int = 60,
    batch: int = 8,
    points: int = 5,
    rounds: int = 3,
    weights: dict[str, float] | None = None,
    progress: bool = False,
    note: Callable[[str], None] | None = None,
) -> CalibrationResult:
    """Fit `specs` so that simulations of `base` match `target` (see the module doc): `budget`
    points in batches of `batch` for tpe/cmaes, `points`/`rounds` for grid. Trials run on
    `executor` (the caller closes it); their rows are kept in `trials_dir`. Ctrl-C
    (KeyboardInterrupt) keeps every finished trial there and is raised again."""
    if method not in METHODS:
        raise ConfigError("--method", " | ".join(METHODS), method)
    if seeds < 1 or points < 2 or rounds < 1 or budget < 1 or batch < 1:
        raise ConfigError(
            "calibrate",
            "seeds, rounds, budget, batch >= 1 and points >= 2",
            (seeds, points, rounds, budget, batch),
        )
    wall0 = time.perf_counter()
    trials_dir = Path(trials_dir)
    check_trials_dir(trials_dir)
    base = with_values(base, {"trial.max_time_s": trial_cap_s(target, base)})
    target_table = leg_table(target)
    check_target_legs(target_table, "TARGET")
    walls = {d: float(np.median(v)) for d, v in target_table.contact_positions.items() if v.size}
    tseed = target.meta.get("seed")
    seed_list = [s for s in range(SEED_BASE, SEED_BASE + seeds + 1) if s != tseed][:seeds]
    tag = {"calibrate": target_digest(target_table, walls), "method": method,
           "weights": dict(sorted((weights or {}).items()))}  # fmt: skip
    sweep_args = {
        "base": base,
        "trial_args": {"target": target_table, "walls": walls or None, "weights": weights},
        "tag": tag,
    }
    ev = _Trials(sweep_args, specs, seed_list, executor, trials_dir, progress)
    start = tuple(s.start for s in specs)
    if method == "grid":
        search.grid_search(ev, specs, start, points, rounds, note)
    else:
        search.optuna_search(ev, specs, start, method, sampler_seed(base.seed), budget, batch,
                             note)  # fmt: skip
    if ev.failed and note:
        note(f"warning: {ev.failed} trials failed (scored inf); see the errors/ of {trials_dir}")

    b = ev.best()
    per_seed: dict[str, list[Any]] = {s.key: [] for s in specs}
    for i in range(len(seed_list)):
        p = ev.best_for_seed(i)
        for s, v in zip(specs, p, strict=True):
            per_seed[s.key].append(v if s.categorical else float(v))
    top = ev.best_k(max(BEST_K_MIN, math.ceil(BEST_K_SHARE * len(ev.scores))))
    fitted_cfg = _config_at(base, specs, b)
    fitted = {s.key: _plain(s, leaves(fitted_cfg)[s.key]) for s in specs}
    spread = {s.key: _spread(s, [p[j] for p in top], fitted[s.key]) for j, s in enumerate(specs)}
    seed_spread = {s.key: _spread(s, per_seed[s.key], fitted[s.key]) for s in specs}
    interval, near = intervals(specs, ev.scores, b)
    evals = [
        {"values": dict(zip([s.key for s in specs], p, strict=True)), "scores": v}
        for p, v in ev.scores.items()
    ]
    return CalibrationResult(
        fitted=fitted,
        spread=spread,
        seed_spread=seed_spread,
        per_seed=per_seed,
        score_before=max(0.0, ev.mean(start)),
        score_after=max(0.0, ev.mean(b)),
        trials=ev.trials,
        wall_time_s=time.perf_counter() - wall0,
        seeds=seed_list,
        method=method,
        evaluations=evals,
        interval=interval,
        indistinguishable=None if near is None else len(near.points),
        score_noise_sd=None if near is None else near.noise_sd,
    )


def intervals(
    specs: Sequence[FitSpec], scores: dict[tuple[Any, ...], list[float]], best: tuple[Any, ...]
) -> tuple[dict[str, list[Any] | None], Indistinguishable | None]:
    """Per leaf, its interval over the points of `scores` indistinguishable from `best`
    (pavsig_bench/calibrate_interval.py; as the fitted config holds them, so an int leaf
    rounded), and those points; None for every leaf with one seed per point."""
    near = indistinguishable(scores, best)
    if near is None:
        return {s.key: None for s in specs}, None
    at = [_leaves_at(specs, p) for p in near.points]
    return {s.key: leaf_interval([v[s.key] for v in at], s.categorical) for s in specs}, near


def _plain(spec: FitSpec, v: Any) -> Any:
    """A fitted value as reported: a choice leaf's or a flag's value as it is, else a float."""
    return v if spec.categorical else float(v)


def _spread(spec: FitSpec, values: Sequence[Any], fitted: Any) -> float:
    """How far `values` (of the best points, or the per-seed optima) spread (nan for fewer
    than 2): their sd, or for a choice leaf or a flag the share of them equal to `fitted`."""
    if len(values) < 2:
        return math.nan
    if spec.categorical:
        return float(sum(v == fitted for v in values)) / len(values)
    return float(np.std(values, ddof=1))


def spread_text(spec: FitSpec, result: CalibrationResult) -> str:
    """One fitted value with its spread, as the command and the TOML header say it."""
    k = spec.key
    v, sd, seed_sd = result.fitted[k], result.spread[k], result.seed_spread[k]
    iv = result.interval.get(k)
    if iv is None:
        within = "no interval: one seed per point gives no estimate of the score's noise"
    elif spec.categorical:
        within = f"indistinguishable points chose {', '.join(json.dumps(x) for x in iv)}"
    else:
        within = f"interval [{iv[0]:.4g}, {iv[1]:.4g}] over the indistinguishable points"
    if spec.categorical:
        return (
            f"{k} = {json.dumps(v)} (chosen by {sd:.0%} of the best tenth of the points; by "
            f"{seed_sd:.0%} of the per-seed optima; {within})"
        )
    return (
        f"{k} = {v:.6g} +- {sd:.2g} (sd over the best tenth of the points; "
        f"sd of per-seed optima {seed_sd:.2g}; {within})"
    )


def interval_text(result: CalibrationResult) -> str:
    """How many points the score cannot tell from the best, and at what noise."""
    n = len(result.evaluations)
    if result.indistinguishable is None:
        return f"{n} points at one seed each: the score's noise is not estimated, no interval"
    return (
        f"{result.indistinguishable} of {n} points indistinguishable from the best (mean "
        f"score, one-sided {LEVEL:.0%}; score noise sd {result.score_noise_sd:.3g} per seed)"
    )


def sampler_seed(run_seed: int) -> int:
    """The optimiser's seed, derived by name from the run's seed (32 bits)."""
    digest = hashlib.sha256(f"calibrate:{run_seed}".encode()).digest()
    return int.from_bytes(digest[:4], "little")


def fitted_config(base: Config, result: CalibrationResult) -> Config:
    """`base` with the fitted values."""
    return with_values(base, dict(result.fitted))


def calibration_base(
    target: Record,
    target_dir: Path,
    fit: Sequence[str],
    config: Config | None,
    overrides: Sequence[str],
    motions: int | None,
) -> Config:
    """The experiment to simulate: the target's (learner, operator, motions...) unless
    `config` is given, with the fitted leaves back at their defaults (a fit starts from them,
    not from the target's values), then `--set` overrides and `motions`."""
    from pavsig_sim.core.config import apply_overrides, from_dict

    if config is not None:
        base = config
    elif "config" in target.meta:
        base = from_dict(target.meta["config"])
    else:
        raise RecordError(f"{target_dir / 'meta.json'}: no 'config'; pass --config")
    defaults = leaves(Config())
    base = with_values(base, {k: defaults[k] for k in dict.fromkeys(fit) if k in defaults})
    base = apply_overrides(base, list(overrides))
    if motions is not None:
        base = with_values(base, {"trial.motions": motions})
    return base


def fitted_toml(
    base: Config, specs: Sequence[FitSpec], result: CalibrationResult, target_dir: Path
) -> str:
    """The fitted configuration as TOML, headed by comments saying how it was fitted."""
    from pavsig_sim.core.config import to_toml

    header = [
        f"# fitted by `pavsig calibrate {target_dir}` ({result.method}; "
        f"score {result.score_before:.3f} -> {result.score_after:.3f}, {result.trials} trials, "
        f"{result.wall_time_s:.0f} s)"
    ]
    header += [f"# {spread_text(s, result)}" for s in specs]
    header.append(f"# {interval_text(result)}")
    return "\n".join(header) + "\n" + to_toml(fitted_config(base, result))


def planned_points(
    specs: Sequence[FitSpec], method: str, budget: int, points: int, rounds: int
) -> int:
    """At most how many points a calibration evaluates: the budget, or for the grid the start,
    the grid and each round's 3^k neighbourhood (k the numeric leaves)."""
    if method != "grid":
        return budget
    numeric = sum(not s.categorical for s in specs)
    grid: int = points**numeric  # int ** int is typed Any
    for s in specs:
        grid *= len(s.choices) or 1
    n: int = grid + (rounds - 1) * 3**numeric + 1
    return n
