"""Non-default values of configuration leaves, from their declared choices and bounds, and the
byte-identity cases made of them: what holds the compiled loop to the schema's declarations
(tests/loop/test_fast_cases.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pavsig_sim.core.config import Config, ConfigError, leaf_field, leaves, with_values


def declared(compiled: str) -> list[str]:
    """Every leaf declared `compiled` ("read", "setup" or "python"), in schema order."""
    return [p for p in leaves() if leaf_field(p).metadata.get("compiled") == compiled]


def _nice(x: float) -> float:
    return float(f"{x:.4g}")


def candidates(path: str) -> list[Any]:
    """Values of leaf `path` other than its default, inside its own bounds, best first: each
    choice (the compiled ones, for a kind); for a number, one toward its upper bound, then
    one toward its lower: half way to the bound, but at most a quarter of the default away
    (0.05 from a default of 0; one from an integer's), so that a trial stays a trial; then
    the same at a quarter and a sixteenth of that distance."""
    f = leaf_field(path)
    meta, default = f.metadata, f.default
    if isinstance(default, bool):
        return [not default]
    if isinstance(default, str):  # a free string (no choices) has its value in VALUES
        values = meta.get("compiled_choices", meta.get("choices", VALUES.get(path, ())))
        return [v for v in values if v != default]
    lo, hi = meta.get("min"), meta.get("max")
    out: list[Any] = []
    for shrink in (1.0, 0.25, 0.0625):  # nearer the default where the arm refuses more
        for sign, end in ((1, hi), (-1, lo)):
            room = abs(end - default) if end is not None else float("inf")
            step = shrink * min(room / 2.0, 0.25 * abs(default) if default else 0.05)
            v = default + sign * step
            v = round(v) if isinstance(default, int) else _nice(v)
            if isinstance(default, int) and v == default:
                v = default + sign
            if v != default and v not in out:
                out.append(v)
    return out


def valid_values(path: str, base: Config | None = None, build: bool = False) -> list[Any]:
    """`candidates(path)` that `base` (the defaults) accepts with every other leaf as it is;
    with `build`, only those the simulated arm also builds with (its geometry and contact
    checks: a start pose inside a wall, a contact too stiff for the physics step)."""
    base = base or Config()
    out = []
    for v in candidates(path):
        try:
            cfg = with_values(base, {path: v})
            if build:
                _build_arm(cfg)
        except ConfigError:
            continue
        out.append(v)
    return out


def _build_arm(cfg: Config) -> None:
    import numpy as np

    from pavsig_sim.plant import SimArm

    SimArm(cfg, np.random.default_rng(0), np.random.default_rng(0)).close()


# ----------------------------------------------------------------------------- generated cases

#: The short trial every generated case runs (2-3 motions keep the whole set near a minute).
BASE: dict[str, Any] = {"trial.motions": 3, "seed": 7}
#: Where a leaf acts only with another setting, the setting its case runs with (by leaf, then
#: by section): a human.* leaf needs the human operator, a GTD step size GTD...
CONTEXT: dict[str, dict[str, Any]] = {
    "human.": {"operator.kind": "human"},
    # the reactive person's own leaves act only under human.model = "reactive"
    "human.cue_policy": {"operator.kind": "human", "human.model": "reactive"},
    "human.speed_mean_units": {"operator.kind": "human", "human.model": "reactive"},
    "human.speed_sd_units": {"operator.kind": "human", "human.model": "reactive"},
    "human.refractory_s": {
        "operator.kind": "human",
        "human.model": "reactive",
        "human.cue_policy": "refractory",
    },
    "human.slow_fraction": {"operator.kind": "human", "human.anticipation": "slow"},
    # the internal person anticipates in some legs: in every leg, so a short trial shows it
    "human.anticipation_fraction": {"operator.kind": "human", "human.pause_probability": 0.9},
    # the OS timer's tick acts only on the sequencer's own timer
    "timing.timer_granularity_s": {"automotion.poll_period_s": 0.015},
    # the learned look-ahead's own leaves act only in learned mode
    **{
        f"learner.{name}": {"learner.lookahead_mode": "learned"}
        for name in (
            "position_horizon_s",
            "position_horizons",
            "position_alpha",
            "position_lam",
            "position_on_policy",
            "position_trust",
            "position_every_ticks",
            "latency_onset_fraction",
            "latency_max_s",
            "latency_quiet_s",
            "latency_window",
            "lookahead_beyond_bins",
            "latency_margin_sd",
        )
    },  # fmt: skip
    # the horizons past the first are read once a partner takes longer than it to react, and
    # before their tiles have the experience position_trust asks for
    "learner.position_horizons": {
        "learner.lookahead_mode": "learned",
        "automotion.reaction_delay_s": 0.3,
        "learner.position_trust": 0.0,
    },
    # the goal horizon acts only on the horizon command semantics (goal_at_limit is default)
    "plant.goal_horizon_s": {"motion.velocity_mode": "horizon"},
    # the person's memory of legs shows only once more legs than it holds have passed
    "human.memory_legs": {"operator.kind": "human", "trial.motions": 6},
    # a touch is contacts apart by less than both separations: each one acts with the
    # other wide (in a 3-motion trial the default touches are far apart on both)
    "touches.separation_ticks": {"touches.separation_s": 5.0},
    "touches.separation_s": {"touches.separation_ticks": 2000},
    "learner.gtd_alpha": {"learner.kind": "gtd"},
    "learner.gtd_beta": {"learner.kind": "gtd"},
    "signalling.direction_rule": {"learner.kind": "gtd"},
    "signalling.still_speed_units": {
        "learner.kind": "gtd",
        "signalling.direction_rule": "keep_last",
    },
}
#: Values for leaves whose own bounds give no value that shows in a short trial.
VALUES: dict[str, list[Any]] = {
    "trial.motions": [2],
    "trial.max_time_s": [2.0],
    "plant.torque_limit": [0.2],  # the push on a wall is below the cap until it is low
    "sensors.contact_transport_s": [0.004],  # a shift under one 2 ms sample shows rarely
    "sensors.contact_host_read_s": [0.004],
    "sensors.contact_threshold_adc": [1010],  # above the contact's 1000 counts
    "timing.stall_probability": [0.05],  # a few stalls in a few thousand loops otherwise
    # values at which a 3-motion trial of the person shows the leaf (nearer its default, or
    # at the first candidate, the few decisions it takes there come out the same)
    "human.pause_probability": [0.225],
    "human.cue_repeat_s": [0.375],
    "human.refractory_s": [0.3],
    "human.timing_cv": [0.5],
    "human.memory_legs": [1],
    "human.attribution_fraction": [0.375],
    "human.anticipation_fraction": [1.0],
    "signalling.still_speed_units": [4],
    "human.miss_probability": [0.5],
    "touches.separation_ticks": [2000],
    "touches.separation_s": [5.0],
    "sensors.still_below_units": [0.0],  # noise on still joints too (2.5 rarely shows)
    "learner.gvf": ["tdrc"],  # a family kind, as learner.kind = gvf names one
    # values of the learned look-ahead's that move a 3-motion trial's ticks (it times only a
    # few reversals; nearer the defaults they time the same ones alike)
    "learner.position_horizons": [2],
    "learner.latency_onset_fraction": [0.3],
    "learner.latency_quiet_s": [3.0],
    "learner.latency_window": [2],
}
#: Leaves whose value is not in the bytes of a record, with why (their cases still run).
NO_EFFECT: dict[str, str] = {
    "record.flush_interval_s": "when rows reach the disk is not in them",
    "plant.contact_mass_kg": "nothing reads it",
    "plant.rod_length_m": "the walls meet the rod near its tip; where it starts shows only there",
}
#: Combinations that single leaves do not reach: a case of their own each.
COMBINATIONS: dict[str, dict[str, Any]] = {
    "human-gtd-la1": {"operator.kind": "human", "learner.kind": "gtd", "learner.lookahead": 1},
    "human-reactive-la2": {
        "operator.kind": "human",
        "human.model": "reactive",
        "learner.lookahead": 2,
    },
    # the internal person's other branches: every-tick corrections, a drawn speed, slowing,
    # and no attribution, so that the refractory period queues second responses
    "human-internal-variants": {
        "operator.kind": "human",
        "human.correction_interval_s": 0.0,
        "human.stick": "drawn",
        "human.anticipation": "slow",
        "human.pause_probability": 1.0,
        "human.attribution_fraction": 0.0,
    },
    "conjunctive-la1": {"features.layout": "conjunctive", "learner.lookahead": 1},
    "gtd-still-neither": {"learner.kind": "gtd", "signalling.direction_rule": "still_neither"},
    "gtd-lam0": {"learner.kind": "gtd", "learner.lam": 0.0},
    "rigid-walls-la2": {"plant.contact_compliance_m_per_n": 0.0, "learner.lookahead": 2},
    "slow-sequencer-la1": {"automotion.reaction_delay_s": 0.3, "learner.lookahead": 1},
    "human-horizon": {"operator.kind": "human", "motion.velocity_mode": "horizon"},
    "human-noisy-when-still": {"operator.kind": "human", "sensors.still_below_units": 0.0},
}


def context(path: str) -> dict[str, Any]:
    """The base leaves of `path`'s case: BASE, and its CONTEXT by leaf or else by section."""
    extra = CONTEXT.get(path, CONTEXT.get(path.split(".")[0] + ".", {}))
    return {**BASE, **extra}


def cases(compiled: tuple[str, ...] = ("read", "setup")) -> dict[str, dict[str, Any]]:
    """One case per leaf declared one of `compiled` and per choice of it (or per VALUES entry;
    else its first valid candidate), named ``path=value``, plus COMBINATIONS: the leaves each
    runs with (on top of the defaults)."""
    out: dict[str, dict[str, Any]] = {}
    for c in compiled:
        for path in declared(c):
            base = context(path)
            values = VALUES.get(path) or valid_values(path, with_values(Config(), base), build=True)
            f = leaf_field(path)
            if not isinstance(f.default, str | bool):
                values = values[:1]
            assert values, f"{path}: no valid non-default value to test"
            for v in values:
                out[f"{path}={v}"] = {**base, path: v}
    for name, extra in COMBINATIONS.items():
        out[name] = {**BASE, **extra}
    return out


def both_loops(values: dict[str, Any], folder: Path) -> dict[str, list[bytes]]:
    """ticks.csv and summary.json of `values` run on each loop, by loop ("python",
    "compiled"); AssertionError if the compiled loop did not run."""
    from pavsig_sim.loop.run import simulate

    cfg = with_values(Config(), values)
    out = {}
    for loop in ("python", "compiled"):
        summary = simulate(cfg, folder / loop, loop=loop)
        assert summary["path"] == loop, summary.get("path_reason")
        out[loop] = [(folder / loop / f).read_bytes() for f in ("ticks.csv", "summary.json")]
    return out
