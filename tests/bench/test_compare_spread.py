"""The `leg_spread` term of the compare score: a change of the leg durations' spread alone is
scored where `leg_duration_s` barely sees it, two samples of one distribution score its noise
floor on average, weight 0 removes it, and `--weight leg_spread=W` reaches compare and
calibrate."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from pavsig_bench.calibrate import simulate_in_memory
from pavsig_bench.cli import app
from pavsig_bench.compare.distance import (
    OPERATOR_TERMS,
    compare_records,
    compare_tables,
    parse_weights,
    spread_distance,
)
from pavsig_bench.compare.legs import METRICS, LegTable
from pavsig_sim.core.config import Config, with_values
from pavsig_sim.loop.run import simulate

TIMED = ("leg_duration_s", "leg_spread")


def _table(durations: np.ndarray) -> LegTable:
    """A leg table holding only leg durations (s), the legs alternating right and left."""
    m = durations.size
    values = {k: np.full(m, np.nan) for k in METRICS}
    for k in TIMED:
        values[k] = durations.astype(float)
    zeros = np.zeros(m, dtype=np.int64)
    return LegTable(
        direction=np.where(np.arange(m) % 2 == 0, 1, -1),
        motion=np.arange(m) // 2,
        start=zeros, arrive=zeros, depart=zeros,
        values=values,
        available=frozenset(TIMED),
        contact_onsets=np.zeros(0, dtype=np.int64),
    )  # fmt: skip


def _excess(cmp, metric: str) -> list[float]:
    return [d.excess for d in cmp.distances if d.metric == metric]


def test_a_change_of_spread_alone_is_scored_where_the_duration_term_is_not() -> None:
    """Legs of one mean whose sd differs by 1.5x (100 a run, 50 a side): `leg_spread` stands
    out from its floor on both sides, by more than `leg_duration_s` does; its distance is the
    log ratio of the sds, its d near sqrt(2) ln 1.5."""
    rng = np.random.default_rng(11)
    a = rng.normal(1.3, 0.4, 100)
    b = 1.3 + 1.5 * (rng.normal(0.0, 0.4, 100))
    cmp = compare_tables(_table(a), _table(b), n_boot=0)
    spread, duration = _excess(cmp, "leg_spread"), _excess(cmp, "leg_duration_s")
    assert len(spread) == 2 and min(spread) > 0.2, spread
    assert math.fsum(spread) > math.fsum(duration) + 0.2, (spread, duration)
    for d in cmp.distances:
        if d.metric == "leg_spread":
            assert 0.2 < d.w1 < 0.6 and abs(d.d - math.sqrt(2) * d.w1) < 0.2, d


@pytest.mark.parametrize("draw", ["normal", "gamma"])
def test_two_samples_of_one_distribution_score_the_floor_on_average(draw) -> None:
    """Over 150 pairs of samples of one distribution, normal or skewed (gamma, shape 2, the
    shape of legs some of which a pause lengthens), 40 legs a side: the term's mean excess is 0
    within 0.04, and its z statistic exceeds 1.96 in about 5 % of the pairs (at most 10 %): the
    standard error holds for skewed legs too."""
    rng = np.random.default_rng(3)
    n, excess, z = 40, [], []
    for _ in range(150):
        u, v = (
            (rng.normal(1.3, 0.4, 2 * n), rng.normal(1.3, 0.4, 2 * n))
            if draw == "normal"
            else (rng.gamma(2.0, 0.5, 2 * n), rng.gamma(2.0, 0.5, 2 * n))
        )
        cmp = compare_tables(_table(u), _table(v), n_boot=0, n_null=20, rng=rng)
        excess.extend(_excess(cmp, "leg_spread"))
        z.append(spread_distance(u[::2], v[::2], 0.002)[1] / math.sqrt(2.0 / n))
    assert abs(math.fsum(excess) / len(excess)) < 0.04
    assert float(np.mean(np.asarray(z) > 1.96)) <= 0.10


def test_identical_or_constant_legs_score_zero() -> None:
    """A run against itself, and two runs of constant legs (sd below the 2 ms floor), give a
    distance and a d of exactly 0."""
    x = np.random.default_rng(5).normal(1.0, 0.2, 30)
    assert spread_distance(x, x, 0.002) == (0.0, 0.0)
    assert spread_distance(np.full(9, 1.0), np.full(9, 1.2), 0.002) == (0.0, 0.0)


def test_weight_zero_removes_the_term_and_a_weight_counts_it() -> None:
    """`leg_spread=0` leaves the term out of the distances and the score; weight 3 counts each
    of its two directions three times in the weighted mean; it is one of the operator's
    terms, so `operator=0` removes it too."""
    rng = np.random.default_rng(2)
    ta, tb = _table(rng.normal(1.3, 0.3, 80)), _table(rng.normal(1.5, 0.6, 80))
    plain = compare_tables(ta, tb, n_boot=0)
    gone = compare_tables(ta, tb, n_boot=0, weights={"leg_spread": 0.0})
    assert {d.metric for d in plain.distances} == set(TIMED)
    assert {d.metric for d in gone.distances} == {"leg_duration_s"}
    assert gone.raw_score == pytest.approx(math.fsum(_excess(plain, "leg_duration_s")) / 2)
    thrice = compare_tables(ta, tb, n_boot=0, weights={"leg_spread": 3.0})
    want = (math.fsum(_excess(plain, "leg_duration_s")) + 3 * math.fsum(
        _excess(plain, "leg_spread"))) / 8  # fmt: skip
    assert thrice.raw_score == pytest.approx(want)
    assert "leg_spread" in OPERATOR_TERMS
    assert parse_weights(["operator=0"])["leg_spread"] == 0.0
    assert parse_weights(["plant=0"]).get("leg_spread", 1.0) == 1.0


def _person(seed: int, cv: float, motions: int = 40):
    cfg = with_values(
        Config(),
        {"operator.kind": "human", "trial.motions": motions, "seed": seed, "human.timing_cv": cv},
    )
    return simulate_in_memory(cfg)


def test_the_term_sees_a_persons_timing_noise() -> None:
    """Target: a person with timing_cv 0.45 (40 motions, seed 7). The same person at three
    other seeds scores the term near its floor; a person with timing_cv 0.05 scores it well
    above, on average over the seeds."""
    target = _person(7, 0.45)

    def mean_excess(cv: float) -> float:
        got = []
        for seed in (1000, 1001, 1002):
            cmp, _, _ = compare_records(target, _person(seed, cv), n_boot=0)
            got.extend(_excess(cmp, "leg_spread"))
        return math.fsum(got) / len(got)

    same, steady = mean_excess(0.45), mean_excess(0.05)
    assert abs(same) < 0.15 and steady > same + 0.15, (same, steady)


def _cli(*args: object) -> tuple[int, str, str]:
    r = CliRunner().invoke(app, [str(a) for a in args])
    if r.exception is not None and not isinstance(r.exception, SystemExit):
        raise r.exception
    return r.exit_code, r.stdout, r.stderr


def test_weight_leg_spread_on_compare(tmp_path) -> None:
    """`pavsig compare A B --weight leg_spread=W`: the weight is in compare.json's settings,
    0 drops the term's rows, and the table's distance column is the log ratio (no unit)."""
    for name, cv in (("a", 0.15), ("b", 0.45)):
        cfg = with_values(Config(), {"operator.kind": "human", "trial.motions": 12,
                                     "seed": 3, "human.timing_cv": cv})  # fmt: skip
        simulate(cfg, tmp_path / name)
    for w in (0.0, 2.5):
        out = tmp_path / f"cmp{w}"
        code, stdout, err = _cli(
            "compare", tmp_path / "a", tmp_path / "b", "--weight", f"leg_spread={w}",
            "--boot", "0", "--out", out, "--format", "svg",
        )  # fmt: skip
        assert code == 0, err
        got = json.loads((out / "compare.json").read_text())
        assert got["settings"]["weights"]["leg_spread"] == w
        rows = [d for d in got["distances"] if d["metric"] == "leg_spread"]
        assert len(rows) == (0 if w == 0 else 2)
        lines = [ln for ln in stdout.splitlines() if ln.startswith("leg_spread ")]
        assert len(lines) == len(rows) and all("ms" not in ln.split()[6] for ln in lines)


def test_weight_leg_spread_on_calibrate(tmp_path) -> None:
    """A calibration scored on `leg_spread` alone (`--weight plant=0 --weight operator=0
    --weight leg_spread=1`) of a person with timing_cv 0.45 (40 motions) over a 3-point grid
    (0.0375, 0.27, 0.5) does not pick the steadiest clock, which scores worst."""
    cfg = with_values(Config(), {"operator.kind": "human", "trial.motions": 40, "seed": 7,
                                 "human.timing_cv": 0.45})  # fmt: skip
    simulate(cfg, tmp_path / "target")
    code, stdout, err = _cli(
        "calibrate", tmp_path / "target", "--fit", "human.timing_cv", "--method", "grid",
        "--points", "3", "--rounds", "1", "--seeds", "2", "--jobs", "1",
        "--weight", "plant=0", "--weight", "operator=0", "--weight", "leg_spread=1",
        "--out", tmp_path / "fit.toml", "--json", "--quiet",
    )  # fmt: skip
    assert code == 0, err
    res = json.loads(stdout)
    assert res["fitted"]["human.timing_cv"] > 0.2, res["fitted"]
    by_cv = {e["values"]["human.timing_cv"]: math.fsum(e["scores"]) for e in res["evaluations"]}
    steadiest = min(by_cv)
    assert by_cv[steadiest] == max(by_cv.values()), by_cv
