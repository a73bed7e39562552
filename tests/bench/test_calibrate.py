"""Calibration: recovers known play and loop period of a simulated target, and its inputs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pavsig_bench.calibrate import parse_specs
from pavsig_sim.core.config import Config, leaf_field, leaves, load_config, with_values
from pavsig_sim.core.errors import ConfigError
from pavsig_sim.loop.run import simulate
from tests.bench.test_compare import pavsig

TRUE_BACKLASH_DEG = 0.99  # 3x the default play
TRUE_LOOP_PERIOD_S = 0.0055
# Stated tolerances: the grid's last step (0.35 deg, 1.5 ms) bounds what 2 rounds can resolve;
# the default start (0.33 deg, 4 ms) lies outside both.
BACKLASH_TOL_DEG = 0.3
LOOP_PERIOD_TOL_S = 0.001
RECOVERY_REL_TOL = 0.15  # the optimiser's bar: within 15 % of the truth


def _target(path, motions: int = 6) -> None:
    cfg = with_values(
        Config(),
        {
            "trial.motions": motions,
            "seed": 7,
            "plant.backlash_deg": TRUE_BACKLASH_DEG,
            "timing.loop_period_s": TRUE_LOOP_PERIOD_S,
        },
    )
    simulate(cfg, path)


@pytest.mark.slow
def test_tpe_recovers_backlash_and_loop_period_within_15_percent(tmp_path) -> None:
    """From the defaults and default ranges, 40 TPE points at 2 seeds (80 trials) land within
    15 % of the target's true play and loop period, seeds (1000, 1001) apart from the
    target's (7), and write a config that loads with the fitted values."""
    _target(tmp_path / "target")
    out = pavsig(
        "calibrate", tmp_path / "target", "--fit", "plant.backlash_deg",
        "--fit", "timing.loop_period_s", "--budget", "40", "--jobs", "2",
        "--out", tmp_path / "fitted.toml", "--json",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    fitted = res["fitted"]
    assert res["method"] == "tpe" and res["trials"] == 80 and 7 not in res["seeds"]
    for key, truth in (
        ("plant.backlash_deg", TRUE_BACKLASH_DEG),
        ("timing.loop_period_s", TRUE_LOOP_PERIOD_S),
    ):
        assert abs(fitted[key] - truth) <= RECOVERY_REL_TOL * truth, (key, res["fitted"])
    assert res["score_after"] < res["score_before"]
    loaded = load_config(tmp_path / "fitted.toml")
    assert loaded.plant.backlash_deg == fitted["plant.backlash_deg"]
    assert "(tpe; score" in (tmp_path / "fitted.toml").read_text().splitlines()[0]


@pytest.mark.slow
def test_calibration_recovers_backlash_and_loop_period(tmp_path) -> None:
    """From the defaults, a 2-round grid over play and loop period lands within the stated
    tolerance of the target's true values, lowers the score, and writes a loadable config."""
    cfg = with_values(
        Config(),
        {
            "trial.motions": 6,
            "seed": 7,
            "plant.backlash_deg": TRUE_BACKLASH_DEG,
            "timing.loop_period_s": TRUE_LOOP_PERIOD_S,
        },
    )
    simulate(cfg, tmp_path / "target")
    out = pavsig(
        "calibrate",
        tmp_path / "target",
        "--fit",
        "plant.backlash_deg",
        "--fit",
        "timing.loop_period_s",
        "--range",
        "plant.backlash_deg=0.1:1.5",
        "--range",
        "timing.loop_period_s=0.003:0.009",
        "--seeds",
        "2",
        "--jobs",
        "2",
        "--method",
        "grid",
        "--points",
        "3",
        "--rounds",
        "2",
        "--out",
        tmp_path / "fitted.toml",
        "--json",
    )
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    fitted = res["fitted"]
    assert abs(fitted["plant.backlash_deg"] - TRUE_BACKLASH_DEG) <= BACKLASH_TOL_DEG, res
    assert abs(fitted["timing.loop_period_s"] - TRUE_LOOP_PERIOD_S) <= LOOP_PERIOD_TOL_S, res
    assert res["score_after"] < res["score_before"]
    assert res["trials"] == 2 * len(res["evaluations"])
    loaded = load_config(tmp_path / "fitted.toml")
    assert loaded.plant.backlash_deg == fitted["plant.backlash_deg"]
    assert loaded.timing.loop_period_s == fitted["timing.loop_period_s"]
    assert loaded.trial.motions == 6  # the target's experiment, not the defaults


def test_default_ranges_bracket_the_start() -> None:
    """Without --range a leaf is searched from a quarter to four times its start value."""
    (spec,) = parse_specs(["plant.backlash_deg"], [], Config())
    assert (spec.lo, spec.start, spec.hi) == pytest.approx((0.0825, 0.33, 1.32))


def test_default_ranges_lie_inside_every_keys_bounds() -> None:
    """For every numeric leaf, the default range is cut at the key's bounds, the leaf's own
    and those across leaves (`timing.loop_period_s` stops at `timing.loop_min_period_s`), so
    every point of its grid is a configuration that loads."""
    numeric = [k for k, v in leaves().items() if type(v) in (int, float) and type(v) is not bool]
    assert len(numeric) > 50
    for key in numeric:
        (spec,) = parse_specs([key], [], Config())
        assert spec.lo <= spec.start <= spec.hi, key
        for value in np.linspace(spec.lo, spec.hi, 5):
            kind = type(leaf_field(key).default)
            with_values(Config(), {key: float(value) if kind is float else round(value)})
    (period,) = parse_specs(["timing.loop_period_s"], [], Config())
    assert period.lo == Config().timing.loop_min_period_s == 0.002


def test_a_range_crossing_a_bound_is_refused_naming_it() -> None:
    """A --range past a bound is refused in one line that names the bound, the leaf's own or
    one across leaves, never cut silently."""
    with pytest.raises(ConfigError) as exc:
        parse_specs(["timing.loop_period_s"], ["timing.loop_period_s=0.001:0.01"], Config())
    assert str(exc.value).startswith("--range timing.loop_period_s: expected a range within")
    assert "timing.loop_min_period_s (0.002" in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(ConfigError, match=r"within the bound >= 0\.0, got '-1:1'"):
        parse_specs(["plant.backlash_deg"], ["plant.backlash_deg=-1:1"], Config())


@pytest.mark.parametrize(
    "fit, ranges, key",
    [
        (["plant.nope"], [], "plant.nope"),
        (["operator.kind"], [], "--fit"),
        (["plant.backlash_deg"], ["plant.backlash_deg=2:1"], "--range plant.backlash_deg"),
        (["plant.backlash_deg"], ["timing.loop_period_s=0.1:0.2"], "--range"),
        (["plant.backlash_deg"], ["plant.backlash_deg=-1:1"], "plant.backlash_deg"),
        (["human.model"], ["human.model=0:1"], "--range human.model"),
    ],
)
def test_bad_fit_arguments_name_the_key(fit, ranges, key) -> None:
    """Unknown, non-numeric or badly ranged leaves raise one ConfigError naming them."""
    with pytest.raises(ConfigError) as exc:
        parse_specs(fit, ranges, Config())
    assert key in str(exc.value)


class _Serial:
    """Runs trials in this process, counting them; raises KeyboardInterrupt (as Ctrl-C
    would) once `stop_after` have finished."""

    description = "this process"

    def __init__(self, stop_after: int | None = None) -> None:
        self.ran = 0
        self.stop_after = stop_after

    def run(self, tasks):
        from pavsig_bench.sweep.executors import run_task

        for task in tasks:
            if self.ran == self.stop_after:
                raise KeyboardInterrupt
            self.ran += 1
            yield run_task(task)


@pytest.mark.parametrize(
    "keys, budget, batch",
    [(["plant.backlash_deg"], 12, 4), (["human.model", "human.reaction_time_s"], 10, 5)],
)
def test_a_killed_calibration_resumes_without_repeating_finished_trials(
    tmp_path, keys, budget, batch
) -> None:
    """Interrupted after half its trials, the same calibration run again runs only the other
    half, and ends where an uninterrupted run with the same seed and budget ends: for a
    numeric leaf, and for a choice leaf beside one (against a reactive person's record)."""
    from pavsig_bench import calibrate as cal
    from pavsig_sim.core.records import read_record

    choice = "human.model" in keys
    if choice:
        _reactive_target(tmp_path / "target")
    else:
        _target(tmp_path / "target", motions=3)
    target = read_record(tmp_path / "target")
    base = cal.calibration_base(target, tmp_path / "target", keys, None, [], 4 if choice else 3)
    specs = parse_specs(keys, [], base)
    kw = {"seeds": 1, "budget": budget, "batch": batch}
    with pytest.raises(KeyboardInterrupt):
        cal.calibrate(target, base, specs, _Serial(stop_after=budget // 2), tmp_path / "t", **kw)
    again = _Serial()
    resumed = cal.calibrate(target, base, specs, again, tmp_path / "t", **kw)
    assert again.ran == budget - budget // 2 and resumed.trials == budget
    fresh = cal.calibrate(target, base, specs, _Serial(), tmp_path / "fresh", **kw)
    assert resumed.evaluations == fresh.evaluations and resumed.fitted == fresh.fitted
    # one seed per point: no noise estimate, so no interval (not an invented one)
    assert resumed.indistinguishable is None and set(resumed.interval.values()) == {None}
    if choice:
        assert resumed.fitted["human.model"] in ("internal", "reactive")


PERSON_TRUTH = {"human.reaction_time_s": 0.27, "human.speed_mean_units": 55.0}


@pytest.mark.slow
def test_a_hidden_person_is_recovered_within_20_percent(tmp_path) -> None:
    """A synthetic person (the reactive model, which holds a speed drawn per leg; reaction
    time 1.5x, speed 1.4x the defaults; seed 7) driving 24 motions: 30 TPE points at seeds 1000
    and 1001 recover each hidden parameter within 20 % of the truth or inside its reported
    spread, from the defaults. (The internal model with its default full stick never reads
    `human.speed_mean_units`, so it could not be recovered from that person.)"""
    cfg = with_values(
        Config(),
        {"trial.motions": 24, "seed": 7, "operator.kind": "human", "human.model": "reactive",
         **PERSON_TRUTH},
    )  # fmt: skip
    simulate(cfg, tmp_path / "person")
    args = [a for k in PERSON_TRUTH for a in ("--fit", k)]
    out = pavsig(
        "calibrate", tmp_path / "person", *args, "--budget", "30", "--batch", "10",
        "--jobs", "2", "--out", tmp_path / "person.toml", "--json", "--quiet",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    for key, truth in PERSON_TRUTH.items():
        got, sd = res["fitted"][key], res["spread"][key]
        assert abs(got - truth) <= max(0.2 * truth, sd), (key, got, sd, res["fitted"])
    assert load_config(tmp_path / "person.toml").operator.kind == "human"


def test_choice_and_flag_leaves_are_searched_over_their_values() -> None:
    """A choice leaf's spec holds its schema's choices, a flag's False and True, each starting
    from the configuration's value; a numeric leaf keeps its range."""
    specs = parse_specs(["human.model", "plant.backlash_deg"], [], Config())
    model, backlash = specs
    assert model.categorical and set(model.choices) == {"internal", "reactive"}
    assert model.start == "internal"
    assert not backlash.categorical and backlash.lo < backlash.start < backlash.hi
    flag = next(k for k, v in leaves(Config()).items() if isinstance(v, bool))
    (spec,) = parse_specs([flag], [], Config())
    assert spec.choices == (False, True) and spec.start is leaves(Config())[flag]


def _reactive_target(path) -> None:
    """A person driven by the reactive model, against the calibration's default (internal)."""
    assert leaves(Config())["human.model"] == "internal"
    cfg = with_values(
        Config(),
        {"trial.motions": 8, "seed": 7, "operator.kind": "human", "human.model": "reactive"},
    )
    simulate(cfg, path)


@pytest.mark.parametrize("method", ["grid", "tpe"])
def test_a_hidden_choice_is_recovered_and_written_as_its_value(tmp_path, method) -> None:
    """A target made with human.model = reactive, fitted from the default (internal) by the
    grid (every choice) or by TPE with a numeric leaf beside it: the fitted TOML and --json
    carry "reactive" as a string, its spread as the share of the best points that chose it."""
    _reactive_target(tmp_path / "target")
    extra = ["--method", "grid"] if method == "grid" else [
        "--fit", "human.reaction_time_s", "--budget", "12", "--batch", "4"]  # fmt: skip
    out = pavsig(
        "calibrate", tmp_path / "target", "--fit", "human.model", *extra, "--seeds", "2",
        "--jobs", "1", "--out", tmp_path / "fit.toml", "--json", "--quiet",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res["fitted"]["human.model"] == "reactive"
    assert res["per_seed"]["human.model"] == ["reactive", "reactive"]
    assert 0 < res["spread"]["human.model"] <= 1 and res["seed_spread"]["human.model"] == 1
    assert {e["values"]["human.model"] for e in res["evaluations"]} == {"internal", "reactive"}
    fitted = load_config(tmp_path / "fit.toml")
    assert fitted.human.model == "reactive" and fitted.operator.kind == "human"
    header = (tmp_path / "fit.toml").read_text()
    assert '# human.model = "reactive" (chosen by' in header
    # the interval over the points the score's noise cannot tell from the best holds the fit
    assert 1 <= res["indistinguishable"] <= len(res["evaluations"]) and res["score_noise_sd"] >= 0
    assert "reactive" in res["interval"]["human.model"]
    if method == "tpe":
        lo, hi = res["interval"]["human.reaction_time_s"]
        assert lo <= res["fitted"]["human.reaction_time_s"] <= hi
    assert f"{res['indistinguishable']} of {len(res['evaluations'])} points" in header
