"""The compiled trial loop (pavsig_sim/loop/fast.py): the same records as the Python loop,
where it runs, and the Python loop wherever it does not (the byte-identity cases of every leaf
are generated in tests/loop/test_fast_cases.py)."""

from __future__ import annotations

import math
import os
import random
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

from pavsig_sim.core.config import Config, with_values
from pavsig_sim.core.records import MemorySink, NullSink, read_record
from pavsig_sim.core.registry import LEARNERS, register_learner
from pavsig_sim.learners import TDLambda
from pavsig_sim.loop import fast
from pavsig_sim.loop.run import simulate
from tests.loop.leaf_values import declared, valid_values

UNAVAILABLE = fast.unavailable()
compiled = pytest.mark.skipif(UNAVAILABLE is not None, reason=f"{UNAVAILABLE}")


def cfg(**leaves: object) -> Config:
    """A 4-motion trial with seed 7 and `leaves`."""
    return with_values(Config(), {"trial.motions": 4, "seed": 7, **leaves})


def test_compiled_tick_is_built_here() -> None:
    """The compiled tick is built and current (run the suite with PAVSIG_LOOP=python where it
    cannot be: every trial then takes the Python loop, and nothing warns)."""
    if os.environ.get("PAVSIG_LOOP") == "python":
        pytest.skip("PAVSIG_LOOP=python: this run takes the Python loop only")
    assert UNAVAILABLE is None


@compiled
def test_both_paths_give_the_same_rows_in_memory() -> None:
    """A MemorySink gets equal row tuples, with the same Python types, from both loops (as
    reprs: a float's repr gives it back exactly, and nan, which fixed mode writes in the
    learned look-ahead's columns, equals only itself)."""
    sinks = {p: MemorySink() for p in ("python", "compiled")}
    for path, sink in sinks.items():
        simulate(cfg(**{"operator.kind": "human"}), sink=sink, loop=path)
    py, co = sinks["python"].rows, sinks["compiled"].rows
    assert list(map(repr, py)) == list(map(repr, co)) and len(py) > 100
    assert math.isnan(co[50][-1]) and co[50][-3] == 0  # fixed mode, look-ahead 0
    assert [type(v) for v in co[50]] == [type(v) for v in py[50]]


@compiled
def test_default_run_takes_the_compiled_path_and_reports_physics(tmp_path: Path) -> None:
    """simulate runs the compiled loop by default; perf.json says so and holds its physics."""
    s = simulate(cfg(), tmp_path / "r")
    perf = read_record(tmp_path / "r").perf
    assert s["path"] == perf["path"] == "compiled" and "path_reason" not in perf
    assert 0.0 < perf["physics_s"] < perf["wall_time_s"]
    assert perf["physics_share"] == pytest.approx(perf["physics_s"] / perf["wall_time_s"])


def _my_td(cfg: Config, n_features: int) -> TDLambda:
    return TDLambda(n_features, 0.1, 0.9, 0.9)


def test_what_the_compiled_loop_does_not_cover_runs_in_python() -> None:
    """A learner passed in, a registered kind, a row-by-row sink, a leaf it does not implement:
    Python path, and perf says why."""
    c = cfg(**{"trial.motions": 1})
    s = simulate(c, learner=TDLambda(2048))
    assert s["path"] == "python" and "learner object" in s["path_reason"]
    register_learner("test-fast-td", _my_td)
    try:
        s = simulate(with_values(c, {"learner.kind": "test-fast-td"}))
    finally:
        LEARNERS.unregister("test-fast-td")
    assert s["path"] == "python" and "no compiled twin" in s["path_reason"]

    class RowByRow:
        def __init__(self) -> None:
            self.rows: list[tuple] = []

        def append(self, row: tuple) -> None:
            self.rows.append(row)

        def close(self, summary: object, perf: object = None) -> None:
            pass

    sink = RowByRow()
    s = simulate(c, sink=sink)
    assert s["path"] == "python" and "append_block" in s["path_reason"]
    assert len(sink.rows) == s["ticks"]
    python_leaf = declared("python")[0]  # a leaf only the Python loop implements
    other = with_values(c, {python_leaf: valid_values(python_leaf)[0]})
    assert python_leaf in (fast.not_covered(other, None, None, NullSink()) or "")


@pytest.mark.parametrize("path", declared("python"))
def test_a_leaf_the_compiled_loop_does_not_implement_sends_the_run_to_python(path: str) -> None:
    """Any non-default value of a leaf declared "python" makes `not_covered` refuse the run,
    naming the leaf (perf.json's path_reason); at its default it is no reason."""
    assert fast.leaf_not_covered(Config()) is None
    values = valid_values(path)
    assert values, f"no valid non-default value of {path}"
    for value in values:
        reason = fast.not_covered(with_values(Config(), {path: value}), None, None, NullSink())
        assert reason is not None and reason.startswith(f"{path} {value!r} ")


def test_a_key_the_compiled_loop_does_not_implement_sends_the_run_to_python() -> None:
    """A leaf declared compiled = python (two of them, from the schema) set off its default
    takes the Python loop, and perf says which key; at its default it does not (fail closed,
    not everything to Python)."""
    c = cfg(**{"trial.motions": 1})
    assert fast.leaf_not_covered(c) is None
    for key in declared("python")[:2]:
        value = valid_values(key)[0]
        s = simulate(with_values(c, {key: value}))
        assert s["path"] == "python" and key in s["path_reason"]


def test_compiled_path_on_request_refuses_what_it_does_not_cover() -> None:
    """loop='compiled' with a learner object raises, naming why; a bad loop is refused."""
    with pytest.raises(ValueError, match="compiled trial loop cannot run"):
        simulate(cfg(), learner=TDLambda(2048), loop="compiled")
    with pytest.raises(ValueError, match="loop 'fastest'"):
        simulate(cfg(), loop="fastest")


def test_unavailable_compiled_tick_runs_python_and_warns_once(monkeypatch) -> None:
    """Without the compiled module, trials run in Python, with one warning per process."""
    monkeypatch.setattr(fast, "_fasttick", None)
    monkeypatch.setattr(fast, "_IMPORT_ERROR", "it was not built at install time")
    monkeypatch.setattr(fast, "_warned", False)
    fast.unavailable.cache_clear()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            first = simulate(cfg(**{"trial.motions": 1}))
            second = simulate(cfg(**{"trial.motions": 1}))
        assert first["path"] == second["path"] == "python"
        assert "not built" in first["path_reason"]
        said = [w for w in caught if issubclass(w.category, fast.CompiledPathUnavailable)]
        assert len(said) == 1 and "pure-Python loop" in str(said[0].message)
    finally:
        fast.unavailable.cache_clear()


@compiled
def test_a_build_older_than_its_sources_is_not_used(monkeypatch) -> None:
    """Edited C sources without a rebuild: the compiled module is refused, naming why."""
    monkeypatch.setattr(fast._fasttick_build, "source_hash", lambda folder: "edited")
    fast.unavailable.cache_clear()
    try:
        assert "older than its sources" in (fast.unavailable() or "")
    finally:
        fast.unavailable.cache_clear()


@compiled
@pytest.mark.parametrize("path", ["python", "compiled"])
def test_ctrl_c_keeps_the_rows_done_so_far(tmp_path: Path, monkeypatch, path: str) -> None:
    """An interrupt mid-trial (here at the third block of sensor noise) leaves the same
    incomplete record on both paths: every row before it, no summary."""
    from pavsig_sim.plant.arm import NOISE_BLOCK, SimArm

    real = SimArm._noise_block
    calls = {"n": 0}

    def interrupting(self: SimArm):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(self)

    monkeypatch.setattr(SimArm, "_noise_block", interrupting)
    with pytest.raises(KeyboardInterrupt):
        simulate(cfg(), tmp_path / "r", loop=path)
    rec = read_record(tmp_path / "r")
    assert rec.summary is None and len(rec) == 2 * NOISE_BLOCK


@compiled
def test_compiled_rows_format_floats_as_python_does() -> None:
    """'%.10g' of the compiled rows equals Python's on random doubles of every exponent,
    on ties, powers of ten and their neighbours, zeros and non-finite values."""
    g10 = fast._fasttick.format_g10
    rng = random.Random(16)
    values = [0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, 1.7976931348623157e308]
    values += [struct.unpack("d", rng.randbytes(8))[0] for _ in range(20_000)]
    values += [rng.uniform(-1, 1) * 10.0 ** rng.randint(-16, 24) for _ in range(60_000)]
    values += [rng.randint(-(10**12), 10**12) / 2 ** rng.randint(0, 12) for _ in range(20_000)]
    for k in range(-30, 31):
        p = 10.0**k
        values += [p, math.nextafter(p, 0.0), math.nextafter(p, math.inf), -p]
        values += [(n + 0.5) * 10.0**k for n in (1234567890, 9999999999, 1000000000)]
    values += [i / 4096 for i in range(-5000, 5000)]
    bad = [v for v in values if g10(v) != "%.10g" % v]  # noqa: UP031 (records' own format)
    assert bad == []


@compiled
def test_compiled_kernel_speaks_as_the_python_one() -> None:
    """The compiled kernel's now and peek, and a negative delay refused in the Python
    kernel's words (its event order is held by the records of the human trials above)."""
    from pavsig_sim.core.events import Environment

    k = fast._fasttick.Kernel()
    assert k.now == 0.0 and k.peek() == math.inf
    k.schedule(0.5, lambda: None)
    k.schedule(0.25, lambda: None, priority=2)
    assert k.peek() == 0.25
    messages = []
    for env in (Environment(), k):
        with pytest.raises(ValueError) as err:
            env.schedule(-1.0, lambda: None)
        messages.append(str(err.value))
    assert messages[0] == messages[1] == "Negative delay -1.0"


@compiled
def test_pavsig_run_takes_the_compiled_path(tmp_path: Path) -> None:
    """`pavsig run` (with its progress sink) runs the compiled loop; perf.json says so, and the
    record holds every column of its format, the learned look-ahead's as fixed mode writes
    them (a column the compiled tick lacked would send every run to the Python loop)."""
    import json
    import subprocess
    import sys

    out = tmp_path / "r"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pavsig_bench",
            "run",
            "--motions",
            "1",
            "--out",
            str(out),
            "--json",
        ],
        capture_output=True,
        text=True,
        check=False,
        env={k: v for k, v in os.environ.items() if k != "PAVSIG_LOOP"},
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[-1])["path"] == "compiled"
    assert json.loads((out / "perf.json").read_text())["path"] == "compiled"
    assert "warning" not in done.stderr
    header = (out / "ticks.csv").read_text().split("\n", 1)[0].split(",")
    assert header[-3:] == ["lookahead_bins", "pred_displacement", "learned_latency_s"]
    rec = read_record(out)
    assert set(rec.columns["lookahead_bins"]) == {rec.meta["config"]["learner"]["lookahead"]}
    assert all(np.isnan(rec.columns[c]).all() for c in ("pred_displacement", "learned_latency_s"))


def test_learned_lookahead_runs_compiled_and_fills_its_columns(tmp_path: Path) -> None:
    """Learned mode runs the compiled loop, its three columns written from the learned
    look-ahead: bins read that vary, a displacement, a latency once one is learned."""
    s = simulate(cfg(**{"trial.motions": 6, "learner.lookahead_mode": "learned"}), tmp_path / "r")
    assert s["path"] == "compiled", s.get("path_reason")
    c = read_record(tmp_path / "r").columns
    assert len(set(c["lookahead_bins"])) >= 2
    assert not np.isnan(c["pred_displacement"]).any()
    assert (c["learned_latency_s"][-100:] > 0.0).all()
