"""Each compiled kernel against the Python unit it twins, on its own, so that a mismatch names
the kernel (the whole-trial comparisons, tests/loop/test_fast_cases.py, only say "ticks
differ"): the signaller's step (normaliser, tile coder, direction rule, TD or GTD, the token
rule), the automotion sequencer, the velocity goal and the person models' reversal ramp.
docs/performance.md says which behaviours stay twinned and why."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from pavsig_sim.core.config import Config, with_values
from pavsig_sim.core.motion import TICKS_PER_S_PER_SPEED_UNIT, velocity_goal
from pavsig_sim.core.protocol import JointLimits, JointReading, Observation, Token
from pavsig_sim.loop import fast
from pavsig_sim.loop.builtins import automotion_operator
from pavsig_sim.loop.signalling import Signaller
from pavsig_sim.operators.human import ramp_velocity

pytestmark = pytest.mark.skipif(fast.unavailable() is not None, reason="compiled tick not built")

# The SignalStep field each twin output is compared with, and the kernel that computes it.
FIELDS = {
    "sp": ("shoulder_pos", "Normaliser (shoulder position)"),
    "sv": ("shoulder_vel", "Normaliser (shoulder velocity)"),
    "ep": ("elbow_pos", "Normaliser (elbow position)"),
    "ev": ("elbow_vel", "Normaliser (elbow velocity)"),
    "heading": ("direction", "DirectionOfMotion"),
    "cumulant": ("cumulant", "the cumulant (cumulant_scale x max ADC)"),
    "contact": ("contact", "the contact rule"),
    "pred_visited": ("pred_visited", "TileCoder.active + the learner's predict"),
    "pred_signal": ("pred_signal", "TileCoder.shift_position + the learner's predict"),
    "source": ("source", "the token rule"),
    "token": ("token", "the token rule"),
    "delta": ("delta", "the learner's update (TD or GTD)"),
}
SOURCES = ("", "contact", "prediction")

SIGNALLERS: dict[str, dict[str, object]] = {
    "td09": {"learner.kind": "td", "learner.lam": 0.9},
    "td0-la2": {"learner.kind": "td", "learner.lam": 0.0, "learner.lookahead": 2},
    "gtd": {"learner.kind": "gtd"},
    "gtd-la3": {"learner.kind": "gtd", "learner.lookahead": 3},
    "conjunctive": {"features.layout": "conjunctive", "learner.lookahead": 1},
    "shoulder-only": {"features.layout": "shoulder_only"},
    "still-neither": {"signalling.direction_rule": "still_neither", "learner.kind": "gtd"},
    "raw-sign": {"signalling.direction_rule": "raw_sign", "learner.lam": 0.5},
}


def sweep(n: int, seed: int) -> list[Observation]:
    """`n` readings of a noisy side-to-side sweep that presses a wall (ADC) at each end and
    stops now and then (the still-speed rules)."""
    rng = np.random.default_rng(seed)
    out, pos, v = [], 2048.0, 40
    for i in range(n):
        if pos > 3000:
            v = -40
        elif pos < 1100:
            v = 40
        speed = 0 if (i // 50) % 7 == 3 else v + int(rng.integers(-3, 4))
        pos += speed * 0.45
        adc = int(rng.integers(600, 900)) if pos > 2950 or pos < 1150 else int(rng.integers(0, 5))
        elbow = 2177 + int(rng.integers(-30, 31))
        out.append(
            Observation(
                0.004 * i,
                (JointReading(int(pos), speed, int(rng.integers(-50, 50))),
                 JointReading(elbow, int(rng.integers(-5, 6)), 0)),
                (adc if pos > 2000 else 0, adc if pos <= 2000 else 0, int(rng.integers(0, 3))),
            )
        )  # fmt: skip
    return out


def learner_state(learner: Any) -> dict[str, Any]:
    """A learner's every attribute, arrays as bytes (GVFs of a DirectionalGTD by name)."""
    out: dict[str, Any] = {}
    for name, value in vars(learner).items():
        if hasattr(value, "tobytes"):
            out[name] = value.tobytes()
        elif hasattr(value, "__dict__") and not isinstance(value, type):
            out[name] = learner_state(value)
        else:
            out[name] = value
    return out


@pytest.mark.parametrize("case", sorted(SIGNALLERS))
def test_the_signaller_step_twin_matches_it_kernel_by_kernel(case: str) -> None:
    cfg = with_values(Config(), SIGNALLERS[case])
    python, compiled = Signaller.from_config(cfg), Signaller.from_config(cfg)
    twin = fast._fasttick.SignallerTwin(fast.signaller_spec(compiled))
    tokens = 0
    for i, obs in enumerate(sweep(3000, seed=7)):
        want = python.step(obs)
        (sh, el) = obs.joints
        got = twin.step(
            obs.t_s,
            (sh.position_ticks, el.position_ticks),
            (sh.speed_units, el.speed_units),
            (sh.load_units, el.load_units),
            obs.contact_adc,
        )
        got["source"] = SOURCES[got["source"]]
        for key, (field, kernel) in FIELDS.items():
            a, b = getattr(want, field), got[key]
            # repr too: -0.0 == 0.0 and True == 1, yet a record tells them apart
            same = (a == b and repr(a) == repr(type(a)(b))) or (a != a and b != b)
            assert same, f"tick {i}: {kernel} differs: {field} {a!r} (Python) vs {b!r} (C)"
        tokens += want.token
    assert tokens > 0  # the sweep reached the token rule's both branches
    state = twin.state()
    assert (state["x_last"], state["ticks"]) == (list(python._x_last), python.ticks)
    assert learner_state(compiled.learner) == learner_state(python.learner), "learner state"


#: The sequencer in the loop, on its own timer on the OS's ticks, and on an exact timer.
TIMERS = [
    {},
    {"automotion.poll_period_s": 0.015},
    {"automotion.poll_period_s": 0.05, "timing.timer_granularity_s": 0.0},
    {"automotion.poll_period_s": 0.0071, "timing.timer_granularity_s": 0.001},
]


@pytest.mark.parametrize("timer", TIMERS, ids=["in-loop", "timer", "exact-timer", "fine-ticks"])
def test_the_automotion_twin_matches_the_sequencer(timer: dict) -> None:
    cfg = with_values(Config(), {"automotion.reaction_delay_s": 0.01, **timer})
    python = automotion_operator(cfg, np.random.default_rng(0))
    spec = fast.automotion_spec(automotion_operator(cfg, np.random.default_rng(0)))
    assert spec is not None
    twin = fast._fasttick.AutomotionTwin(spec)
    rng = np.random.default_rng(3)
    shoulder = 2048
    for i in range(4000):
        t = 0.004 * i
        want = python.act(t, shoulder)
        got = twin.act(t, shoulder)
        assert got == (want.velocity_units, want.goal_ticks, want.speed_units, want.state), (
            f"tick {i}: Automotion.act"
        )
        assert twin.motions_done == python.motions_done
        if want.goal_ticks is not None:  # backing off: move toward the goal, sometimes short
            shoulder += int(np.sign(want.goal_ticks - shoulder)) * int(rng.integers(0, 4))
        else:
            shoulder += round(want.velocity_units * 0.2)
        if rng.random() < 0.01 or not 1200 < shoulder < 2900:  # a token
            python.perceive(t, Token(t, "prediction"))
            twin.perceive(t)
    assert python.motions_done >= 3


@pytest.mark.parametrize("timer", TIMERS[1:], ids=["timer", "exact-timer", "fine-ticks"])
def test_the_sequencer_timer_twin_fires_when_sequencertimer_does(timer: dict) -> None:
    """SequencerTimer.next_fire_s against its C twin, bit for bit, at random instants, on the
    firings themselves and one ulp either side of them (where the ceil and the loop turn)."""
    cfg = with_values(Config(), timer)
    python = automotion_operator(cfg, np.random.default_rng(5))
    spec = fast.automotion_spec(automotion_operator(cfg, np.random.default_rng(5)))
    assert python.timer is not None and spec is not None
    twin = fast._fasttick.AutomotionTwin(spec)
    rng = np.random.default_rng(11)
    instants = [float(t) for t in rng.uniform(0.0, 600.0, 2000)] + [0.0]
    for k in (0, 1, 2, 17, 1000, 39999):
        fire = python.timer.fire_s(k)
        instants += [fire, math.nextafter(fire, 0.0), math.nextafter(fire, math.inf)]
    for t in instants:
        want, got = python.timer.next_fire_s(t), twin.next_fire_s(t)
        assert got.hex() == want.hex(), f"t={t!r}: SequencerTimer.next_fire_s {want!r} vs {got!r}"


@pytest.mark.parametrize("mode", ["horizon", "goal_at_limit"])
def test_the_velocity_goal_twin_matches_velocity_goal(mode: str) -> None:
    limits = JointLimits(1028, 3073, 67)
    velocities = [0.0, -0.0, 0.4, -0.99, 1.0, -1.0, 2.5, -2.5, 3.5, 33.333, -66.6, 67.0, 200.0]
    velocities += [-1e9, math.nextafter(1.0, 0.0), 0.5 + 2**-40]
    rng = np.random.default_rng(1)
    velocities += [float(v) for v in rng.uniform(-80, 80, 300)]
    for present in (0, 1028, 1500, 2048, 3073, 5000):
        for v in velocities:
            for horizon_s in (0.05, 0.1, 0.0137):
                want = velocity_goal(present, v, limits, horizon_s, mode)
                got = fast._fasttick.velocity_goal(
                    present, v, (limits.min_ticks, limits.max_ticks, limits.max_speed_units),
                    horizon_s, TICKS_PER_S_PER_SPEED_UNIT, mode == "goal_at_limit",
                )  # fmt: skip
                assert got == (want.goal_ticks, want.speed_units), (present, v, horizon_s)


def test_the_ramp_twin_matches_ramp_velocity_bit_for_bit() -> None:
    """The person models' reversal ramp, as the compiled tick evaluates it on the ticks a
    ``ramp_segment`` covers: the same bits, and the same speed ``max(1, round(abs(v)))``."""
    rng = np.random.default_rng(7)
    ramps = [(0.0, 0.15, 0.0, 30.0), (1.0, 1.15, -67.0, 67.0), (2.5, 2.65, 12.5, -0.5)]
    ramps += [(0.1, 0.1 + 2**-30, 1.0, -1.0), (3.0, 3.15, 0.5, 2.5), (3.0, 3.15, 5.0, 5.0)]
    for _ in range(300):
        t0 = float(rng.uniform(0, 600))
        t1 = t0 + float(rng.choice([0.15, rng.uniform(0.01, 0.5)]))
        ramps.append((t0, t1, float(rng.uniform(-67, 67)), float(rng.uniform(-67, 67))))
    for ramp in ramps:
        t0, t1 = ramp[0], ramp[1]
        times = [t0, t1, math.nextafter(t1, 0.0), math.nextafter(t1, math.inf), t1 + 1.0]
        times += [float(t) for t in rng.uniform(t0, t1, 40)]
        for t in times:
            v = ramp_velocity(ramp, t)
            want = (v, max(1, round(abs(v))))
            got = fast._fasttick.ramp_velocity(ramp, t)
            assert got == want and math.copysign(1, got[0]) == math.copysign(1, v), (
                f"ramp_velocity{ramp, t}: Python {want}, the compiled twin {got}"
            )
