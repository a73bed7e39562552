"""`pavsig sweep --metrics MODULE:FUNCTION`: a user's own measures of each finished trial.

A metric function takes the trial's record (a `pavsig_sim.Record`: ``columns`` as numpy
arrays, ``meta`` with the configuration, ``summary``) and returns ``{name: float}``. It declares
the names it returns as its attribute ``names`` (a tuple of str), so that summary.csv and
points.csv have their columns before any trial runs::

    def wall_gap(rec):
        ...
        return {"wall_gap_ticks": gap}
    wall_gap.names = ("wall_gap_ticks",)

The trial (:func:`trial_with_metrics`) runs on the worker, keeps the record's rows in memory
(and writes the record with ``--records``), and calls every metric function there, imported by
name, so local processes and Dask workers compute the measures and the driver reads no record.
The functions' names are part of the sweep's identity: a resumed sweep with the same
``--metrics`` runs only the trials not yet done.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from numbers import Real
from pathlib import Path
from typing import Any

from pavsig_sim.core.config import Config, ConfigError, to_dict, with_values
from pavsig_sim.core.records import MemorySink, Record, RecordWriter, RowBlock

METRICS_TRIAL = "pavsig_bench.sweep.metrics:trial_with_metrics"
MetricFn = Callable[[Record], dict[str, Any]]
_CACHE: dict[str, MetricFn] = {}


class Tee:
    """A sink that writes the record (if given a writer) and keeps its rows in memory."""

    def __init__(self, writer: RecordWriter | None) -> None:
        self.writer = writer
        self.memory = MemorySink()

    @property
    def block_interval_s(self) -> float | None:
        """Rows in one block when there is no record to flush (see records.Sink); None: the
        record's flush interval."""
        return None if self.writer is not None else self.memory.block_interval_s

    def append(self, row: tuple[Any, ...]) -> None:
        if self.writer is not None:
            self.writer.append(row)
        self.memory.append(row)

    def append_block(self, block: RowBlock) -> None:
        # Taking blocks lets the compiled loop run the trial (a sink without this method
        # sends it to the Python loop, several times slower).
        if self.writer is not None:
            self.writer.append_block(block)
        self.memory.append_block(block)

    def close(self, summary: dict[str, Any] | None, perf: dict[str, Any] | None = None) -> None:
        if self.writer is not None:
            self.writer.close(summary, perf)
        self.memory.close(summary, perf)


def resolve_metric(ref: str) -> tuple[MetricFn, tuple[str, ...]]:
    """The function named by ``"module:function"`` and its declared names; ConfigError (one
    line, exit 2 at the command line) naming `ref` when it cannot be used."""
    from pavsig_bench.sweep.plan import resolve_trial

    try:
        fn = resolve_trial(ref)
    except ConfigError as exc:
        raise ConfigError("--metrics", exc.expected, exc.given) from None
    names = getattr(fn, "names", None)
    if (
        not isinstance(names, tuple | list)
        or not names
        or not all(isinstance(n, str) and n for n in names)
    ):
        raise ConfigError("--metrics", "a function with a `names` tuple of its measures", ref)
    return fn, tuple(names)


def metric_names(refs: Sequence[str]) -> tuple[str, ...]:
    """Every column the metric functions `refs` give, in order; ConfigError on a clash."""
    names: list[str] = []
    for ref in refs:
        for name in resolve_metric(ref)[1]:
            if name in names:
                raise ConfigError("--metrics", "measures with distinct names", f"{name} twice")
            names.append(name)
    return tuple(names)


def apply_metrics(refs: Sequence[str], rec: Record) -> dict[str, float]:
    """Every metric function's values on `rec`; ValueError naming the function when one
    returns other names than it declares, or a value that is not a real number."""
    out: dict[str, float] = {}
    for ref in refs:
        fn = _CACHE.get(ref)
        if fn is None:
            fn = _CACHE.setdefault(ref, resolve_metric(ref)[0])
        names = resolve_metric(ref)[1]
        values = fn(rec)
        if not isinstance(values, dict) or set(values) != set(names):
            got = sorted(values) if isinstance(values, dict) else type(values).__name__
            raise ValueError(f"{ref} returned {got}, not its names {list(names)}")
        for name in names:
            v = values[name]
            if isinstance(v, bool) or not isinstance(v, Real):
                raise ValueError(f"{ref} returned {name}={v!r}, not a number")
            out[name] = float(v)
    return out


def trial_with_metrics(cfg: Config, out: Path | None, *, metrics: Sequence[str]) -> dict[str, Any]:
    """Run one simulated trial of `cfg` (record into `out` if given) and return its summary
    with the values of every metric function in `metrics`."""
    from pavsig_sim.loop.run import record_meta, simulate

    writer = None
    if out is not None:
        writer = RecordWriter(out, record_meta(cfg, "sim"), cfg.record.flush_interval_s)
    tee = Tee(writer)
    summary = simulate(cfg, sink=tee)
    rec = tee.memory.to_record({"config": to_dict(cfg), "seed": cfg.seed})
    return {**summary, **apply_metrics(metrics, rec)}


def check_metrics(refs: Sequence[str], base: Config) -> None:
    """Run each metric function once on a one-motion trial of `base`, so that a function that
    returns non-numbers fails (ConfigError) before the sweep starts, not once per trial."""
    from pavsig_sim.loop.run import simulate

    cfg = with_values(base, {"trial.motions": 1})
    tee = Tee(None)
    simulate(cfg, sink=tee)
    rec = tee.memory.to_record({"config": to_dict(cfg), "seed": cfg.seed})
    try:
        apply_metrics(refs, rec)
    except ValueError as exc:
        raise ConfigError("--metrics", "{name: number} for its names", str(exc)) from None
    except Exception as exc:  # the user's function failed on a real trial: say so on one line
        raise ConfigError("--metrics", "a function that runs on a trial's record",
                          f"{type(exc).__name__}: {exc}") from None  # fmt: skip
