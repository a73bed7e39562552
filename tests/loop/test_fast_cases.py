"""The compiled loop keeps to the schema's declarations: at a non-default value of every leaf
it is declared to read or to share the set-up of, it writes the Python loop's bytes.

The cases are generated from the schema (tests/loop/leaf_values.py): each choice, or a value
between the default and a bound, of every leaf declared "read" or "setup", each in the
setting where the leaf acts, plus a few combinations; and random valid configurations drawn
by hypothesis. So a new leaf declared "read" or "setup" gets its case without anyone listing
it, and fails it if the compiled loop ignores it (tests/loop/test_fail_closed.py shows it).
A leaf whose case changes nothing in a short trial needs a CONTEXT, VALUES or NO_EFFECT entry
in tests/loop/leaf_values.py. Marked slow: about 25 s of CPU for the ~105 cases and 8 draws."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pavsig_sim.core.config import Config, ConfigError, leaves, with_values
from pavsig_sim.loop import fast
from tests.loop.leaf_values import (
    BASE,
    NO_EFFECT,
    both_loops,
    cases,
    context,
    declared,
    valid_values,
)

UNAVAILABLE = fast.unavailable()
pytestmark = pytest.mark.skipif(UNAVAILABLE is not None, reason=f"{UNAVAILABLE}")

CASES = cases()


def first_difference(a: bytes, b: bytes) -> str:
    """Where two records first differ (line, column and both values), for the failure message."""
    lines_a, lines_b = a.splitlines(), b.splitlines()
    header = lines_a[0].split(b",") if lines_a else []
    for i, (x, y) in enumerate(zip(lines_a, lines_b, strict=False)):
        if x != y:
            for j, (u, v) in enumerate(zip(x.split(b","), y.split(b","), strict=False)):
                if u != v:
                    name = header[j].decode() if j < len(header) else f"field {j}"
                    return f"line {i + 1}, {name}: python {u.decode()} vs compiled {v.decode()}"
            return f"line {i + 1}: python {x[:120]!r} vs compiled {y[:120]!r}"
    return f"{len(lines_a)} lines from python vs {len(lines_b)} from compiled"


@pytest.fixture(scope="module")
def baseline(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """ticks.csv and summary.json of a case's setting without the leaf (Python loop), once
    per setting."""
    from pavsig_sim.loop.run import simulate

    done: dict[tuple[tuple[str, Any], ...], list[bytes]] = {}

    def record(values: dict[str, Any]) -> list[bytes]:
        key = tuple(sorted(values.items()))
        if key not in done:
            out = tmp_path_factory.mktemp("baseline") / "r"
            simulate(with_values(Config(), values), out, loop="python")
            done[key] = [(out / f).read_bytes() for f in ("ticks.csv", "summary.json")]
        return done[key]

    return record


def test_every_leaf_that_is_not_python_has_a_case() -> None:
    """Every leaf declared "read" or "setup" is the subject of at least one case."""
    subjects = {name.split("=")[0] for name in CASES}
    assert set(declared("read") + declared("setup")) <= subjects


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_both_loops_write_the_same_bytes(tmp_path: Path, name: str, baseline: Any) -> None:
    """ticks.csv and summary.json are the same bytes from either loop; and the leaf acts (its
    record differs from its setting's without it), so that the case tests something."""
    values = CASES[name]
    out = both_loops(values, tmp_path)
    (py_ticks, py_summary), (co_ticks, co_summary) = out["python"], out["compiled"]
    if co_ticks != py_ticks:  # not an assert: pytest's own diff of two records takes minutes
        pytest.fail(first_difference(py_ticks, co_ticks))
    assert co_summary == py_summary
    path = name.split("=")[0]
    if path in leaves() and path not in NO_EFFECT:
        base_ticks, base_summary = baseline(context(path))
        acted = py_ticks != base_ticks or behaviour(py_summary) != behaviour(base_summary)
        assert acted, f"{name} changes nothing but the config hash"


def behaviour(summary: bytes) -> dict[str, Any]:
    """summary.json without its config hash, which any leaf moves: what the trial did."""
    out = json.loads(summary)
    out.pop("config_hash")
    return out


def _config_strategy() -> st.SearchStrategy[dict[str, Any]]:
    """Random leaves: each "read" or "setup" leaf at its default or at one of its valid
    non-default values (a few at a time, so that trials stay short and valid)."""
    choices = {p: valid_values(p) for p in declared("read") + declared("setup")}
    choices = {p: v for p, v in choices.items() if v and p not in ("trial.motions", "seed")}
    keys = sorted(choices)
    return st.lists(st.sampled_from(keys), min_size=1, max_size=6, unique=True).flatmap(
        lambda picked: st.fixed_dictionaries({p: st.sampled_from(choices[p]) for p in picked})
    )


@pytest.mark.slow
@settings(
    max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(drawn=_config_strategy(), seed=st.integers(0, 2**16))
def test_random_valid_configurations_give_the_same_bytes(
    tmp_path: Path, drawn: dict[str, Any], seed: int
) -> None:
    """Random valid configurations over the compiled loop's leaves: both loops write the same
    ticks.csv and summary.json (an invalid combination is skipped: it would not run)."""
    values = {**BASE, "trial.motions": 2, "seed": seed, **drawn}
    try:
        with_values(Config(), values)
    except ConfigError:
        return
    folder = tmp_path / "r"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir()
    try:
        out = both_loops(values, folder)
    except ConfigError:  # a combination only the arm's build refuses (contact stability)
        return
    assert out["compiled"][0] == out["python"][0], (
        values,
        first_difference(out["python"][0], out["compiled"][0]),
    )
    assert out["compiled"][1] == out["python"][1], values
