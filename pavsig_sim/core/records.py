"""Run records: one format for simulation and hardware.

A record is a folder:

- ``meta.json``: format version, resolved configuration, seed, config hash, package versions,
  source revision, plant kind, and the column table below (name, type, unit, meaning). Written
  first, so even a run killed at once leaves a self-describing folder.
- ``ticks.csv``: one row per control tick, header first. CSV because every tool a researcher
  owns reads it (spreadsheets, pandas, MATLAB, R); it is written in chunks of at most
  ``record.flush_interval_s`` of trial time, so a killed run loses at most that much.
- ``summary.json``: counts and event lists, written atomically when the run ends. Its absence
  marks an incomplete record. Deterministic: same seed and config -> same bytes.
- ``perf.json``: wall time and real-time factor (the only part that differs between two runs
  of the same seed and config).

The reader validates the header and each row and names the file and line of the first error:
times must be finite and increase, and every count of a finished record's summary.json that its
ticks determine (see :func:`summary_disagreements`) must be what ticks.csv gives. A torn last
line is tolerated only while the run is unfinished (no summary.json): that is what a killed
writer leaves.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from pavsig_sim.core.errors import RecordError
from pavsig_sim.core.rules import EventLog, TouchRule, duration_s, motions_done

FORMAT_VERSION = 2
#: Older formats the reader still reads (their missing columns filled, see read_record).
READABLE_VERSIONS = (1, 2)

# (name, type, unit, meaning); type is "float", "int" or "str".
COLUMNS: tuple[tuple[str, str, str, str], ...] = (
    ("t_s", "float", "s", "control tick time"),
    ("obs_t_s", "float", "s", "time the observation was sampled (stale by the bus latency)"),
    ("motion", "int", "", "0-based index of the back-and-forth motion in progress"),
    ("direction", "int", "", "heading of the signaller's direction rule: +1 right, -1 left"),
    ("shoulder_ticks", "int", "tick", "shoulder present position (0.088 deg/tick)"),
    ("shoulder_speed_units", "int", "0.114 rpm", "shoulder present speed, signed"),
    ("shoulder_load_units", "int", "0.1 %", "shoulder present load, signed"),
    ("elbow_ticks", "int", "tick", "elbow present position"),
    ("elbow_speed_units", "int", "0.114 rpm", "elbow present speed, signed"),
    ("elbow_load_units", "int", "0.1 %", "elbow present load, signed"),
    ("shoulder_pos_norm", "float", "", "shoulder position normalized to [0, 1] (0 = left-most)"),
    ("shoulder_vel_norm", "float", "", "shoulder velocity normalized to [0, 1] (0 = fastest left)"),
    ("elbow_pos_norm", "float", "", "elbow position normalized to [0, 1] (0 = lowest)"),
    ("elbow_vel_norm", "float", "", "elbow velocity normalized to [0, 1]"),
    ("adc_left", "int", "count", "left wall contact ADC, 0..1023"),
    ("adc_right", "int", "count", "right wall contact ADC, 0..1023"),
    ("adc_back", "int", "count", "back wall contact ADC, 0..1023"),
    ("contact", "int", "", "1 if any channel is above the contact threshold"),
    ("cumulant", "float", "count", "cumulant C = cumulant_scale x max channel ADC"),
    ("pred_signal", "float", "", "prediction used to signal (pre-update; look-ahead if on)"),
    ("pred_visited", "float", "", "prediction at the visited state (pre-update)"),
    ("delta", "float", "", "TD error of this tick's update"),
    ("token", "int", "", "1 if a token was generated this tick"),
    ("token_source", "str", "", "contact | prediction | empty"),
    ("cmd_goal_ticks", "int", "tick", "shoulder goal position sent this tick"),
    ("cmd_speed_units", "int", "0.114 rpm", "shoulder moving speed sent this tick"),
    ("cmd_velocity_units", "float", "0.114 rpm", "operator's signed shoulder velocity command"),
    ("operator_state", "str", "", "operator phase (e.g. right, backoff_right, left, pause)"),
    # Format 2: the look-ahead actually used (the learned look-ahead's columns).
    ("lookahead_bins", "int", "bin",
     "look-ahead used to signal: shoulder-position bins ahead in the heading of the state read "
     "(fixed mode: learner.lookahead; learned mode: the farthest of the bins read)"),
    ("pred_displacement", "float", "",
     "learned mode: position GVFs' predicted shoulder displacement over the horizon read, "
     "normalized position units (1 = the whole range), + = ahead in the heading; nan in fixed "
     "mode"),
    ("learned_latency_s", "float", "s",
     "learned mode: the partner's learned latency from a token to the onset of the reversal it "
     "causes (0 before the first sample); nan in fixed mode"),
)  # fmt: skip
COLUMN_NAMES = tuple(c[0] for c in COLUMNS)
#: Columns of format 1 (everything before lookahead_bins); a reader fills the rest.
V1_COLUMNS = 28
#: The files of a record folder (what a command that writes a record owns there).
RECORD_FILES = ("meta.json", "ticks.csv", "summary.json", "perf.json")
_FMT = {"float": "%.10g", "int": "%d", "str": "%s"}
ROW_FORMAT = ",".join(_FMT[c[1]] for c in COLUMNS) + "\n"


def as_recorded(value: float) -> float:
    """`value` as a float column of a record holds it (``%.10g``): what a replay reads back.
    Logic that must replay exactly from a record (the learned look-ahead's timing) uses this."""
    return float(_FMT["float"] % value)


def provenance() -> dict[str, Any]:
    """Package, Python and libc versions and the source revision, for meta.json."""
    versions: dict[str, str | None] = {}
    for pkg in ("pavsig", "numpy", "pymunk", "pyserial"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    # What a record's last bits may still depend on across machines (docs/performance.md).
    versions["python"] = platform.python_version()
    libc, libc_version = platform.libc_ver()
    versions["libc"] = f"{libc} {libc_version}" if libc else None
    rev, dirty = None, None
    here = Path(__file__).resolve().parents[2]  # the checkout holding pavsig_sim, if any

    def git(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["git", *args], cwd=here, capture_output=True, text=True, timeout=5, check=False
        )

    try:
        top = git("rev-parse", "--show-toplevel")
        # Only trust git when pavsig itself is the checkout (not a venv inside another repo).
        if top.returncode == 0 and Path(top.stdout.strip()).resolve() == here:
            head = git("rev-parse", "HEAD")
            status = git("status", "--porcelain", "--untracked-files=no")
            if head.returncode == 0:
                rev, dirty = head.stdout.strip(), bool(status.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        pass
    return {"versions": versions, "source_revision": rev, "source_dirty": dirty}


def _write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    os.replace(tmp, path)


class RowBlock(Protocol):
    """Rows of consecutive ticks handed over at once (by the compiled trial loop,
    pavsig_sim/loop/fast.py), in COLUMN_NAMES order like the rows `Sink.append` takes."""

    def __len__(self) -> int: ...

    def rows(self) -> list[tuple[Any, ...]]:
        """The rows as tuples, as `Sink.append` would have taken them one by one."""
        ...

    def row(self, i: int) -> tuple[Any, ...]:
        """Row `i` (negative from the end)."""
        ...

    def csv(self) -> str:
        """The rows as ticks.csv lines: ``ROW_FORMAT % row`` for each row, byte for byte."""
        ...


class Sink(Protocol):
    """Where a run's tick rows go: a record folder (RecordWriter), nowhere (NullSink), or
    memory (MemorySink). Rows are tuples in COLUMN_NAMES order.

    A sink may also take a `RowBlock` at once with ``append_block(block)`` (the built-in sinks
    do); the compiled trial loop runs only for sinks that do, as it hands rows over in blocks.
    It hands one over every ``record.flush_interval_s`` of trial time, or every
    ``block_interval_s`` where the sink has that attribute (``math.inf``: one block at the end,
    for a sink with nothing to flush).
    """

    def append(self, row: tuple[Any, ...]) -> None:
        """Take one tick's row."""
        ...

    def close(self, summary: dict[str, Any] | None, perf: dict[str, Any] | None = None) -> None:
        """End the run: `summary` None marks it incomplete."""
        ...


class RecordWriter:
    """Incremental writer of one record folder (a Sink).

    `append(row)` takes a tuple in COLUMN_NAMES order; rows are flushed to disk whenever the
    tick time passes the next flush deadline (every `flush_interval_s` of trial time).
    """

    def __init__(self, directory: str | Path, meta: dict[str, Any], flush_interval_s: float = 1.0):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        for stale in ("summary.json", "perf.json"):
            (self.directory / stale).unlink(missing_ok=True)
        full_meta = {
            "format_version": FORMAT_VERSION,
            **meta,
            "columns": [
                dict(zip(("name", "type", "unit", "meaning"), c, strict=True)) for c in COLUMNS
            ],
        }
        _write_json_atomic(self.directory / "meta.json", full_meta)
        self._file = open(self.directory / "ticks.csv", "w", encoding="utf-8", newline="")  # noqa: SIM115
        self._file.write(",".join(COLUMN_NAMES) + "\n")
        self._file.flush()
        self._rows: list[tuple[Any, ...]] = []
        self._interval = flush_interval_s
        self._next_flush = flush_interval_s

    def append(self, row: tuple[Any, ...]) -> None:
        """Add one tick's row (flushes when its time passes the next deadline)."""
        self._rows.append(row)
        if row[0] >= self._next_flush:
            self.flush()
            self._next_flush = row[0] + self._interval

    def append_block(self, block: RowBlock) -> None:
        """Add a block of rows and write it to disk (a block spans one flush interval)."""
        if self._rows:
            self.flush()
        if len(block):
            self._file.write(block.csv())
            self._next_flush = block.row(-1)[0] + self._interval
        self._file.flush()

    def flush(self) -> None:
        """Write buffered rows to disk."""
        if self._rows:
            fmt = ROW_FORMAT
            self._file.write("".join([fmt % r for r in self._rows]))
            self._rows.clear()
        self._file.flush()

    def close(self, summary: dict[str, Any] | None, perf: dict[str, Any] | None = None) -> None:
        """Flush, then write summary.json (marks the record complete) and perf.json."""
        if self._file.closed:
            return
        self.flush()
        self._file.close()
        if summary is not None:
            _write_json_atomic(self.directory / "summary.json", summary)
        if perf is not None:
            _write_json_atomic(self.directory / "perf.json", perf)


class NullSink:
    """A sink that keeps nothing (sweeps without --records)."""

    block_interval_s = math.inf  # nothing to flush (see Sink)

    def append(self, row: tuple[Any, ...]) -> None:
        """Discard the row."""

    def append_block(self, block: RowBlock) -> None:
        """Discard the rows."""

    def close(self, summary: dict[str, Any] | None, perf: dict[str, Any] | None = None) -> None:
        """Nothing to close."""


class MemorySink:
    """A sink that keeps the rows, the summary and the perf in memory (calibration, tests).

    Blocks are kept as the loop handed them over, so that `to_record` reads their columns
    without making a tuple of each row (`rows` makes them when asked)."""

    block_interval_s = math.inf  # nothing to flush: the rows in one block (see Sink)

    def __init__(self) -> None:
        self._parts: list[list[tuple[Any, ...]] | RowBlock] = []
        self.summary: dict[str, Any] | None = None
        self.perf: dict[str, Any] | None = None

    @property
    def rows(self) -> list[tuple[Any, ...]]:
        """Every row kept, as tuples in COLUMN_NAMES order."""
        rows: list[tuple[Any, ...]] = []
        for part in self._parts:
            rows.extend(part if isinstance(part, list) else part.rows())
        self._parts = [rows]
        return rows

    def append(self, row: tuple[Any, ...]) -> None:
        """Keep the row."""
        if not self._parts or not isinstance(self._parts[-1], list):
            self._parts.append([])
        self._parts[-1].append(row)  # type: ignore[union-attr]

    def append_block(self, block: RowBlock) -> None:
        """Keep the rows."""
        if len(block):
            self._parts.append(block)

    def close(self, summary: dict[str, Any] | None, perf: dict[str, Any] | None = None) -> None:
        """Keep the summary and perf."""
        self.summary, self.perf = summary, perf

    def to_record(self, meta: dict[str, Any] | None = None) -> Record:
        """The rows as a Record (columns typed as a record read from disk would be)."""
        columns = columns_from_parts(self._parts)
        return Record(Path("<memory>"), dict(meta or {}), columns, self.summary, self.perf)


_DTYPES = {"float": np.float64, "int": np.int64, "str": object}


def columns_from_rows(rows: Sequence[tuple[Any, ...]]) -> dict[str, np.ndarray]:
    """Record rows (tuples in COLUMN_NAMES order) as typed column arrays."""
    return {
        name: np.asarray([r[j] for r in rows], dtype=_DTYPES[kind])
        for j, (name, kind, _, _) in enumerate(COLUMNS)
    }


def columns_from_parts(
    parts: Sequence[Sequence[tuple[Any, ...]] | RowBlock],
) -> dict[str, np.ndarray]:
    """The typed column arrays of rows given in parts: lists of row tuples, or blocks. A
    block with a ``columns()`` method (the compiled loop's) gives each column at once."""
    pieces: list[list[np.ndarray]] = [[] for _ in COLUMNS]
    for part in parts:
        columns = getattr(part, "columns", None)
        if columns is None:
            rows = part if isinstance(part, Sequence) else part.rows()
            for j, array in enumerate(columns_from_rows(rows).values()):
                pieces[j].append(array)
            continue
        values = columns()
        if len(values) != len(COLUMNS):
            raise ValueError(f"a row block with {len(values)} columns, not {len(COLUMNS)}")
        for j, ((_, kind, _, _), v) in enumerate(zip(COLUMNS, values, strict=True)):
            dtype = _DTYPES[kind]
            pieces[j].append(
                np.asarray(v, dtype=object) if dtype is object else np.frombuffer(v, dtype)
            )
    return {
        name: np.concatenate(pieces[j]) if pieces[j] else np.asarray([], dtype=_DTYPES[kind])
        for j, (name, kind, _, _) in enumerate(COLUMNS)
    }


@dataclass
class Record:
    """A record read back: metadata, per-tick columns as numpy arrays, summary (None if the run
    did not finish), and whether a torn last line was dropped."""

    directory: Path
    meta: dict[str, Any]
    columns: dict[str, np.ndarray]
    summary: dict[str, Any] | None
    perf: dict[str, Any] | None
    truncated: bool = False

    @property
    def complete(self) -> bool:
        """True when the run ended normally (summary.json exists)."""
        return self.summary is not None

    def __len__(self) -> int:
        return len(self.columns["t_s"])


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise RecordError(f"{path}: line {exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(data, dict):
        raise RecordError(f"{path}: expected a JSON object")
    return data


def read_record(directory: str | Path, *, check_summary: bool = True) -> Record:
    """Read and validate a record folder; RecordError names the file and line of any fault.
    `check_summary` False skips the summary's counts (`pavsig doctor` lists them all)."""
    d = Path(directory)
    if not d.is_dir():
        if not d.exists():
            raise RecordError(f"{d}: not a record folder (no such directory)")
        hint = f"; did you mean its folder {d.parent}?" if d.name in RECORD_FILES else ""
        raise RecordError(
            f"{d}: not a record folder (a file; a record is the folder holding meta.json and "
            f"ticks.csv{hint})"
        )
    meta_path, ticks_path = d / "meta.json", d / "ticks.csv"
    for p in (meta_path, ticks_path):
        if not p.exists():
            raise RecordError(f"{p}: missing; {d} is not a pavsig record")
    meta = _read_json(meta_path)
    version = meta.get("format_version")
    if version not in READABLE_VERSIONS:
        raise RecordError(
            f"{meta_path}: format_version {version!r} is not one of {READABLE_VERSIONS}"
        )
    columns_of = COLUMNS if version == FORMAT_VERSION else COLUMNS[:V1_COLUMNS]
    names = tuple(c[0] for c in columns_of)
    summary = _read_json(d / "summary.json") if (d / "summary.json").exists() else None
    perf = _read_json(d / "perf.json") if (d / "perf.json").exists() else None
    text = ticks_path.read_text(encoding="utf-8")
    lines = text.split("\n")
    header = lines[0].split(",")
    if tuple(header) != names:
        missing = [c for c in names if c not in header]
        extra = [c for c in header if c not in names]
        raise RecordError(
            f"{ticks_path}: line 1: header does not match format {version} "
            f"(missing {missing}, unexpected {extra})"
        )
    truncated = False
    if lines[-1] == "":
        lines.pop()
    elif len(lines) > 1:
        # A torn final line: the writer was killed mid-chunk. Only legal if the run did not end.
        if summary is not None:
            raise RecordError(f"{ticks_path}: line {len(lines)}: incomplete last line")
        lines.pop()
        truncated = True
    body = lines[1:]
    n_cols = len(columns_of)
    raw: list[list[str]] = [[] for _ in columns_of]
    for lineno, line in enumerate(body, start=2):
        fields = line.split(",")
        if len(fields) != n_cols:
            raise RecordError(
                f"{ticks_path}: line {lineno}: expected {n_cols} fields, got {len(fields)}"
            )
        for col, value in zip(raw, fields, strict=True):
            col.append(value)
    columns: dict[str, np.ndarray] = {}
    for (name, kind, _, _), values in zip(columns_of, raw, strict=True):
        columns[name] = _convert(ticks_path, name, kind, values)
    if version == 1:
        columns.update(_format1_fill(meta, len(body)))
    _check_times(ticks_path, columns)
    if summary is not None and check_summary:
        for name, said, got in summary_disagreements(columns, summary, meta):
            raise RecordError(
                f"{d / 'summary.json'}: {name} is {brief(said)}, but {ticks_path} gives "
                f"{brief(got)} (the record is damaged)"
            )
    return Record(d, meta, columns, summary, perf, truncated)


def _format1_fill(meta: dict[str, Any], n: int) -> dict[str, np.ndarray]:
    """The columns format 1 lacks, as a fixed-mode run writes them: the configured look-ahead
    (every format-1 run had a fixed one), and nan for what only learned mode predicts."""
    learner = meta.get("config", {}).get("learner", {})
    k = learner.get("lookahead", 0) if isinstance(learner, dict) else 0
    return {
        "lookahead_bins": np.full(n, int(k) if isinstance(k, int) else 0, dtype=np.int64),
        "pred_displacement": np.full(n, np.nan),
        "learned_latency_s": np.full(n, np.nan),
    }


def _check_times(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Tick times are finite and increase (a control tick follows the one before it)."""
    for name in ("t_s", "obs_t_s"):
        bad = np.flatnonzero(~np.isfinite(columns[name]))
        if bad.size:
            i = int(bad[0])
            raise RecordError(
                f"{path}: line {i + 2}: column {name}: expected a finite time, "
                f"got {float(columns[name][i])!r}"
            )
    back = np.flatnonzero(np.diff(columns["t_s"]) <= 0)
    if back.size:
        i = int(back[0]) + 1
        t = columns["t_s"]
        raise RecordError(
            f"{path}: line {i + 2}: column t_s: expected a time after {float(t[i - 1])!r}, "
            f"got {float(t[i])!r}"
        )


#: The summary.json entries its ticks determine (EventLog.counts, motions_done, duration_s
#: and the row count). Times are compared as the t_s column holds them (``%.10g``).
TICK_COUNTS = (
    "ticks", "motions", "sim_time_s", "contacts", "contact_motions", "contact_sides",
    "contact_times_s", "contacts_after_5", "touches", "touch_motions", "touch_sides", "tokens",
    "prediction_tokens", "prediction_token_motions", "false_tokens",
)  # fmt: skip
_TOUCH_COUNTS = ("touches", "touch_motions", "touch_sides")


def summary_disagreements(
    columns: dict[str, np.ndarray], summary: dict[str, Any], meta: dict[str, Any]
) -> list[tuple[str, Any, Any]]:
    """(name, summary's value, the ticks' value) for each entry of TICK_COUNTS that `summary`
    holds and the ticks (`columns`) contradict. The touch counts follow the touch rule of
    meta.json's config (``touches.*``) and are not checked without one."""
    config = meta.get("config")
    touches = config.get("touches") if isinstance(config, dict) else None
    rule = None
    if isinstance(touches, dict) and {"separation_ticks", "separation_s"} <= touches.keys():
        rule = TouchRule(touches["separation_ticks"], touches["separation_s"])
    got = {
        "ticks": len(columns["t_s"]),
        "motions": motions_done(columns["motion"]),
        "sim_time_s": duration_s(columns["t_s"]),
        **EventLog.from_columns(columns, rule).counts(),
    }
    out = []
    for name in TICK_COUNTS:
        if name not in summary or (rule is None and name in _TOUCH_COUNTS):
            continue
        said = summary[name]
        if name == "contact_times_s" and isinstance(said, list):
            same = [as_recorded(t) if isinstance(t, float) else t for t in said] == got[name]
        elif name == "sim_time_s" and isinstance(said, float | int):
            same = abs(said - got[name]) <= _time_tolerance_s(columns["t_s"])
        else:
            same = said == got[name] and type(said) is type(got[name])
        if not same:
            out.append((name, said, got[name]))
    return out


def _time_tolerance_s(t_s: np.ndarray) -> float:
    """How far a duration computed from times written ``%.10g`` may be from the exact one:
    10 significant digits hold each time to within 5e-10 of it, relatively, so the difference
    of two is within 5e-10 of their sum (twice that, and a float's rounding, for safety)."""
    return 1e-9 * (abs(float(t_s[0])) + abs(float(t_s[-1]))) + 1e-12 if len(t_s) else 0.0


def brief(value: Any, width: int = 60) -> str:
    """`value` for a one-line message: a string as it is, anything else as its repr, cut to
    `width` characters (a long event list)."""
    text = value if isinstance(value, str) else repr(value)
    return text if len(text) <= width else text[: width - 4] + " ..."


def _convert(path: Path, name: str, kind: str, values: Sequence[str]) -> np.ndarray:
    if kind == "str":
        return np.asarray(values, dtype=object)
    dtype = np.int64 if kind == "int" else np.float64
    try:
        return np.asarray(values, dtype=dtype) if values else np.zeros(0, dtype)
    except OverflowError:
        big = next(i for i, v in enumerate(values) if abs(int(v)) >= 2**63)
        raise RecordError(
            f"{path}: line {big + 2}: column {name}: integer out of range, got {values[big]!r}"
        ) from None
    except ValueError:
        caster = int if kind == "int" else float
        for i, v in enumerate(values):
            try:
                caster(v)
            except ValueError:
                raise RecordError(
                    f"{path}: line {i + 2}: column {name}: expected "
                    f"{'an integer' if kind == 'int' else 'a number'}, "
                    f"got {v!r}"
                ) from None
        raise
