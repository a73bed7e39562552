"""The operator's terms of the compare score: the reproduction's measures leg by leg, and a
weight per term so a fit can target the person, the plant, or both."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pavsig_bench.compare.distance import OPERATOR_TERMS, compare_records, parse_weights
from pavsig_bench.compare.legs import (
    DEFAULT_HYSTERESIS_TICKS,
    DEFAULT_STOP_TOL_TICKS,
    cue_latencies_s,
    cue_reversals,
    leg_spans,
    leg_table,
    pause_flags,
)
from pavsig_bench.reproduce.measures import measure
from pavsig_sim.core.config import Config, to_dict, with_values
from pavsig_sim.core.errors import ConfigError
from pavsig_sim.core.records import MemorySink, Record
from pavsig_sim.loop.run import simulate


def _human(seed: int, **values: float) -> Record:
    cfg = with_values(
        Config(), {"trial.motions": 12, "seed": seed, "operator.kind": "human", **values}
    )
    sink = MemorySink()
    simulate(cfg, sink=sink)
    return sink.to_record({"config": to_dict(cfg), "seed": seed})


@pytest.fixture(scope="module")
def people() -> dict[str, Record]:
    return {
        "a": _human(3),
        "b": _human(4),
        "slow": _human(5, **{"human.reaction_time_s": 0.6}),
    }


def test_per_leg_terms_are_the_reproductions_measures(people) -> None:
    """Pauses and cue latencies per leg are what the reproduction measures for the record:
    a leg counts for `pause` if it holds a pause or a slowing (counted closer to the extreme
    than the reproduction's), so its share is at least each of the reproduction's pause and
    pause-or-slowing fractions, and is `pause_flags` with a 3-tick slowing margin; each leg's
    cue latency is that of
    the last reversal started before its extreme (the one that stopped it), among the
    reproduction's latencies, whose median it keeps within 30 ms."""
    rec = people["a"]
    table = leg_table(rec)
    got = measure(rec, 0)
    share = float(np.mean(table.values["pause"]))
    assert share >= max(got["pause_fraction"], got["pause_or_slow_fraction"]) - 1e-12
    ext = leg_spans(rec.columns["shoulder_ticks"], DEFAULT_HYSTERESIS_TICKS)[0]
    pauses, slowings = pause_flags(rec, table.start, ext, DEFAULT_HYSTERESIS_TICKS,
                                   slow_margin_ticks=DEFAULT_STOP_TOL_TICKS)  # fmt: skip
    want = [float(p or bool(w)) for p, w in zip(pauses, slowings, strict=True)]
    assert table.values["pause"].tolist() == want
    lat = table.values["cue_latency_s"]
    starts, tokens = cue_reversals(rec)
    every = set(cue_latencies_s(rec, starts, tokens).tolist())
    assert np.count_nonzero(~np.isnan(lat)) >= 0.5 * len(lat)  # misses and contacts: none
    assert set(lat[~np.isnan(lat)].tolist()) <= every
    assert float(np.nanmedian(lat)) == pytest.approx(got["cue_latency_s"], abs=0.03)
    durations = table.values["leg_duration_s"]
    assert math.isnan(durations[0]) and np.all(durations[1:] > 0)


def test_the_operator_terms_see_a_slower_person_the_plant_terms_weigh_nothing(people) -> None:
    """Scored on the operator's terms alone, a person with twice the reaction time stands out
    from another seed of the same person by the cue latency; two seeds of one person do not."""
    only_person = parse_weights(["plant=0"])
    assert all(only_person.get(m, 1.0) > 0 for m in OPERATOR_TERMS)
    same, _, _ = compare_records(people["a"], people["b"], n_boot=0, weights=only_person)
    slow, _, _ = compare_records(people["a"], people["slow"], n_boot=0, weights=only_person)
    assert {d.metric for d in slow.distances} <= set(OPERATOR_TERMS)
    latency = [d.excess for d in slow.distances if d.metric == "cue_latency_s"]
    assert min(latency) > 1.0, latency
    assert slow.score > same.score + 0.3, (same.score, slow.score)


def _approach(slow_at_ticks: float | None) -> tuple[Record, np.ndarray, np.ndarray]:
    """One leg from 1000 to 2000 ticks at 50 speed units (4 ms ticks), slowed to 20 units for
    0.2 s once `slow_at_ticks` short of the extreme (None: no slowing), then back to 1000."""
    ticks_per_unit_s = 0.114 * 4096 / 60  # ticks/s per speed unit (0.114 rpm)
    pos, t, speeds, positions = 1000.0, 0.0, [], []
    slowed = 0.0
    while pos < 2000.0:
        slow = slow_at_ticks is not None and 2000 - pos <= slow_at_ticks and slowed < 0.2
        v = 20.0 if slow else 50.0
        slowed += 0.004 if slow else 0.0
        speeds.append(v)
        positions.append(pos)
        pos = min(2000.0, pos + v * ticks_per_unit_s * 0.004)
        t += 0.004
    stop = len(positions)
    positions.append(2000.0)
    speeds.append(0.0)
    while positions[-1] > 1000.0:
        positions.append(max(1000.0, positions[-1] - 50 * ticks_per_unit_s * 0.004))
        speeds.append(-50.0)
    n = len(positions)
    cols = {
        "t_s": np.arange(n) * 0.004,
        "shoulder_ticks": np.round(positions).astype(np.int64),
        "shoulder_speed_units": np.asarray(speeds).round().astype(np.int64),
    }
    rec = Record(Path("synthetic"), {"config": to_dict(Config())}, cols, None, None)
    return rec, np.array([0]), np.array([stop])


@pytest.mark.parametrize("slow_at", [30.0, 200.0])
def test_a_slowing_near_the_extreme_counts_for_compare_not_for_the_reproduction(slow_at) -> None:
    """A slowing that begins 30 ticks short of the extreme (inside one 64-tick bin) is a
    slowing for compare's 3-tick margin and not for the reproduction's one-bin margin, which
    stays its registered default; one 200 ticks short counts for both; none counts for none."""
    rec, start, stop = _approach(slow_at)
    _, registered = pause_flags(rec, start, stop, DEFAULT_HYSTERESIS_TICKS)
    _, finer = pause_flags(rec, start, stop, DEFAULT_HYSTERESIS_TICKS,
                           slow_margin_ticks=DEFAULT_STOP_TOL_TICKS)  # fmt: skip
    assert finer == [True] and registered == [slow_at > DEFAULT_HYSTERESIS_TICKS]
    plain, start, stop = _approach(None)
    for margin in (None, DEFAULT_STOP_TOL_TICKS):
        assert pause_flags(plain, start, stop, 64, slow_margin_ticks=margin) == ([False], [False])


@pytest.mark.parametrize(
    "items, says",
    [
        (["pause"], "--weight: expected NAME=WEIGHT"),
        (["paws=1"], "--weight: expected a metric"),
        (["pause=-1"], "--weight pause: expected a finite weight >= 0"),
        (["plant=0", "operator=0"], "--weight: expected at least one metric with a weight > 0"),
    ],
)
def test_bad_weights_name_what_is_wrong(items, says) -> None:
    with pytest.raises(ConfigError) as exc:
        parse_weights(items)
    assert str(exc.value).startswith(says) and "\n" not in str(exc.value)
