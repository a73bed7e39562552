"""The human-operator model: reaction-time distribution, reversals, pauses, misses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pavsig_sim.core.config import HumanConfig
from pavsig_sim.core.protocol import Token
from pavsig_sim.operators.human import HumanOperator, ex_gaussian


def test_ex_gaussian_matches_configured_mean_and_sd() -> None:
    """Reaction times have the configured mean (180 ms) and sd (45 ms), right-skewed."""
    rng = np.random.default_rng(0)
    rts = np.array([ex_gaussian(rng, 0.18, 0.045, 0.03) for _ in range(20000)])
    assert rts.mean() == pytest.approx(0.18, abs=0.003)
    assert rts.std() == pytest.approx(0.045, abs=0.003)
    assert ((rts - rts.mean()) ** 3).mean() > 0  # right-skewed, as reaction times are


def run_cues(cfg: HumanConfig, seed: int, n: int = 200) -> tuple[list[float], HumanOperator]:
    """Give the model `n` cues, each well after the previous reversal; return the measured
    delays from cue onset to the first tick of the reversal."""
    op = HumanOperator(cfg, np.random.default_rng(seed), speed_cap_units=67)
    delays, t, dt = [], 1.0, 0.001
    for _ in range(n):
        op.perceive(t, Token(t, "prediction"))
        t_cue, direction = t, op.direction
        while op.direction == direction and t < t_cue + 5.0:
            t += dt
            op.act(t, 0)
        delays.append(t - t_cue)
        t += 2.0
        op.act(t, 0)
    return delays, op


def test_reversal_delay_follows_reaction_time() -> None:
    """The stick starts reversing a reaction time after the cue onset, never before."""
    cfg = dataclasses.replace(HumanConfig(), miss_probability=0.0, pause_probability=0.0)
    delays, op = run_cues(cfg, seed=1)
    delays = np.array(delays)
    assert len(op.reaction_times_s) == 200
    assert delays.min() >= 0.08
    assert delays.mean() == pytest.approx(cfg.reaction_time_s, abs=0.012)
    assert delays.std() == pytest.approx(cfg.reaction_sd_s, abs=0.01)


def test_reversal_ramps_over_reversal_time() -> None:
    """A reversal takes `reversal_s`: the stick passes through zero, not jumps."""
    cfg = dataclasses.replace(
        HumanConfig(),
        miss_probability=0.0,
        pause_probability=0.0,
        reversal_s=0.2,
        start_delay_s=0.0,
        speed_sd_units=0.0,
    )
    op = HumanOperator(cfg, np.random.default_rng(3), speed_cap_units=67)
    t = 0.0
    assert op.act(t, 0).velocity_units == pytest.approx(40.0)
    op.perceive(0.1, Token(0.1, "contact"))
    vs = []
    while t < 1.0:
        t += 0.004
        vs.append(op.act(t, 0).velocity_units)
    vs = np.array(vs)
    assert vs[-1] == pytest.approx(-40.0)
    moving = np.flatnonzero((vs < 39.9) & (vs > -39.9))
    assert moving.size * 0.004 == pytest.approx(0.2, abs=0.01)


def test_misses_are_counted_and_leave_motion_unchanged() -> None:
    """With miss probability 1 no cue reverses the person."""
    cfg = dataclasses.replace(HumanConfig(), miss_probability=1.0, start_delay_s=0.0)
    op = HumanOperator(cfg, np.random.default_rng(0), speed_cap_units=67)
    for i in range(10):
        op.perceive(i * 0.1, Token(i * 0.1, "contact"))
        op.act(i * 0.1 + 0.05, 0)
    assert op.misses == 10 and op.direction == 1


def test_speed_varies_between_legs() -> None:
    """The held speed is drawn per leg, with the configured spread."""
    cfg = dataclasses.replace(HumanConfig(), miss_probability=0.0, pause_probability=0.0)
    op = HumanOperator(cfg, np.random.default_rng(2), speed_cap_units=67)
    speeds, t = [], 1.0
    for _ in range(300):
        op.perceive(t, Token(t, "prediction"))
        t += 1.0
        speeds.append(abs(op.act(t, 0).velocity_units))
    assert np.std(speeds) == pytest.approx(cfg.speed_sd_units, rel=0.2)


def _cue_after_reversal(policy: str, delay_s: float) -> tuple[HumanOperator, int]:
    """Reverse the person on one cue, then cue again `delay_s` after that reversal began;
    return the model and its direction a second after the second cue."""
    cfg = dataclasses.replace(
        HumanConfig(), miss_probability=0.0, pause_probability=0.0, start_delay_s=0.0,
        cue_policy=policy, reaction_distribution="fixed",
    )  # fmt: skip
    op = HumanOperator(cfg, np.random.default_rng(0), speed_cap_units=67)
    t, dt = 0.0, 0.002
    op.perceive(0.1, Token(0.1, "prediction"))
    while op.direction == 1 and t < 5.0:
        t += dt
        op.act(t, 0)
    turned = t
    while t < turned + delay_s:
        t += dt
        op.act(t, 0)
    op.perceive(t, Token(t, "prediction"))
    while t < turned + delay_s + 1.0:
        t += dt
        op.act(t, 0)
    return op, op.direction


@pytest.mark.parametrize(
    ("policy", "delay_s", "turns_back"),
    [
        ("every_cue", 0.25, True),
        ("refractory", 0.25, False),  # within refractory_s (0.4 s) of its own reversal
        ("refractory", 0.6, True),
        ("toward_cued_side", 0.25, False),  # heard moving away from the side last cued
        ("toward_cued_side", 0.6, False),
    ],
)
def test_cue_policies_after_a_reversal(policy, delay_s, turns_back) -> None:
    """A cue soon after one's own reversal turns the person back under every_cue, is ignored
    within the refractory time, and is ignored under toward_cued_side when heard moving away
    from the side of the previous cue (each ignored cue is counted)."""
    op, direction = _cue_after_reversal(policy, delay_s)
    assert (direction == 1) is turns_back
    assert op.ignored_cues == (0 if turns_back else 1)


def test_toward_cued_side_acts_on_the_second_cue_of_a_leg() -> None:
    """Under toward_cued_side, after a cue was set aside, the next cue heard moving the same
    way reverses the person (that cue's token is the one logged)."""
    op, _ = _cue_after_reversal("toward_cued_side", 0.6)
    t = 10.0
    op.perceive(t, Token(t - 0.03, "prediction"))
    for _ in range(500):
        t += 0.002
        op.act(t, 0)
    assert op.direction == 1 and op.cue_token_times_s[-1] == pytest.approx(10.0 - 0.03)


@pytest.mark.parametrize("anticipation", ["pause", "slow", "none"])
def test_anticipation_pauses_slows_or_does_neither(anticipation) -> None:
    """With anticipation on every leg, the person pauses (speed 0) or slows to slow_fraction
    in the second part of a leg timed from the previous one; with none, never."""
    cfg = dataclasses.replace(
        HumanConfig(), miss_probability=0.0, pause_probability=1.0, start_delay_s=0.0,
        speed_sd_units=0.0, anticipation=anticipation, pause_s=0.3,
    )  # fmt: skip
    op = HumanOperator(cfg, np.random.default_rng(4), speed_cap_units=67)
    states, speeds, t = [], [], 0.0
    for leg in range(6):
        end = t + 2.0
        op.perceive(end - 0.2, Token(end - 0.2, "prediction"))
        while t < end:
            t += 0.004
            cmd = op.act(t, 0)
            if leg > 0:
                states.append(cmd.state)
                speeds.append(abs(cmd.velocity_units))
    if anticipation == "pause":
        assert "pause" in states and 0.0 in speeds
    elif anticipation == "slow":
        slow = [v for st, v in zip(states, speeds, strict=True) if st == "slow"]
        assert slow and all(v == pytest.approx(20.0) for v in slow)
    else:
        assert not {"pause", "slow"} & set(states)


def test_fixed_reaction_time_has_no_spread() -> None:
    """reaction_distribution = fixed reverses exactly the mean reaction time after each cue."""
    cfg = dataclasses.replace(
        HumanConfig(), miss_probability=0.0, pause_probability=0.0,
        reaction_distribution="fixed",
    )  # fmt: skip
    _, op = run_cues(cfg, seed=5, n=20)
    assert op.reaction_times_s == pytest.approx([cfg.reaction_time_s] * 20)
