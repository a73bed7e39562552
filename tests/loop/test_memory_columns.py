"""A MemorySink's record columns, read from the compiled loop's blocks at once, are the ones
its row tuples give and the ones the Python loop's rows give: same dtypes, same bits (the
record on disk holds the same rows as '%.10g' text, which tests/loop/test_fast.py checks)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pavsig_sim.core.config import Config, with_values
from pavsig_sim.core.records import (
    COLUMN_NAMES,
    MemorySink,
    RecordWriter,
    columns_from_rows,
    read_record,
)
from pavsig_sim.loop import fast
from pavsig_sim.loop.run import record_meta, simulate

UNAVAILABLE = fast.unavailable()
compiled = pytest.mark.skipif(UNAVAILABLE is not None, reason=f"{UNAVAILABLE}")


def _same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert list(a) == list(b) == list(COLUMN_NAMES)
    for name in COLUMN_NAMES:
        assert a[name].dtype == b[name].dtype, name
        if a[name].dtype == object:
            assert a[name].tolist() == b[name].tolist(), name
        else:  # bit for bit (nan included)
            assert a[name].tobytes() == b[name].tobytes(), name


class Both:
    """A sink that hands each block to a MemorySink and a RecordWriter."""

    def __init__(self, memory: MemorySink, writer: RecordWriter) -> None:
        self.memory, self.writer = memory, writer

    def append(self, row: tuple[object, ...]) -> None:
        self.memory.append(row)
        self.writer.append(row)

    def append_block(self, block: object) -> None:
        self.memory.append_block(block)  # type: ignore[arg-type]
        self.writer.append_block(block)  # type: ignore[arg-type]

    def close(self, summary: dict[str, object] | None, perf: object = None) -> None:
        self.memory.close(summary)
        self.writer.close(summary)


@compiled
@pytest.mark.parametrize(
    "leaves", [{}, {"operator.kind": "human", "learner.lookahead": 2}], ids=["auto", "human"]
)
def test_block_columns_are_the_row_and_disk_columns(tmp_path: Path, leaves: dict) -> None:
    cfg = with_values(Config(), {"trial.motions": 4, "seed": 3, **leaves})
    memory = MemorySink()
    writer = RecordWriter(tmp_path / "r", record_meta(cfg, "sim"), cfg.record.flush_interval_s)
    simulate(cfg, sink=Both(memory, writer), loop="compiled")
    got = memory.to_record().columns
    assert len(got["t_s"]) > 1000
    _same(got, columns_from_rows(memory.rows))
    assert len(read_record(tmp_path / "r").columns["t_s"]) == len(got["t_s"])
    python = MemorySink()
    simulate(cfg, sink=python, loop="python")
    _same(got, python.to_record().columns)


@compiled
def test_rows_then_blocks_keep_their_order() -> None:
    """Rows taken one at a time and blocks, mixed, give the columns in the order they came."""
    cfg = with_values(Config(), {"trial.motions": 2, "seed": 3})
    whole = MemorySink()
    simulate(cfg, sink=whole, loop="compiled")
    rows = whole.rows  # also turns the blocks into one list of rows
    mixed = MemorySink()
    mixed.append(rows[0])
    inner = MemorySink()
    simulate(cfg, sink=inner, loop="compiled")
    for part in inner._parts:  # the blocks, after a first row taken on its own
        mixed.append_block(part)  # type: ignore[arg-type]
    mixed.append(rows[-1])
    want = columns_from_rows([rows[0], *rows, rows[-1]])
    _same(mixed.to_record().columns, want)
    assert len(mixed.rows) == len(rows) + 2


def test_no_rows_give_empty_typed_columns() -> None:
    _same(MemorySink().to_record().columns, columns_from_rows([]))


@compiled
def test_a_sink_with_nothing_to_flush_gets_the_trial_in_one_block(tmp_path: Path) -> None:
    """A MemorySink (block_interval_s = inf) gets the whole trial as one block, a sink without
    that attribute one block per ``record.flush_interval_s`` of trial time: the same columns."""
    cfg = with_values(Config(), {"trial.motions": 4, "seed": 3})
    one = MemorySink()
    simulate(cfg, sink=one, loop="compiled")
    writer = RecordWriter(tmp_path / "r", record_meta(cfg, "sim"), cfg.record.flush_interval_s)
    per_flush = Both(MemorySink(), writer)
    simulate(cfg, sink=per_flush, loop="compiled")
    sim_s = float(one.to_record().columns["t_s"][-1])
    assert len(one._parts) == 1 and len(per_flush.memory._parts) >= sim_s - 1 > 5
    _same(one.to_record().columns, per_flush.memory.to_record().columns)
