"""The learned look-ahead's compiled twins against the Python units, kernel by kernel, so that a
mismatch names the kernel and the step: PositionGVF (update, predict, at), LatencyEstimator.step
and LearnedLookahead's target and observe, on random streams and on the stream of a real
trial; and the signaller step in learned mode. The twin drives its own copy of the Python
objects' arrays (fast.learned_spec), so both sides start alike and are compared after every
call."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from pavsig_sim.core.config import Config, with_values
from pavsig_sim.core.records import MemorySink
from pavsig_sim.loop import fast
from pavsig_sim.loop.lookahead import LatencyEstimator, LearnedLookahead
from pavsig_sim.loop.replay import observations
from pavsig_sim.loop.run import simulate
from pavsig_sim.loop.signalling import Signaller
from tests.loop.test_twins import FIELDS, SOURCES, learner_state, sweep

pytestmark = pytest.mark.skipif(fast.unavailable() is not None, reason="compiled tick not built")

LEARNED = {"learner.lookahead_mode": "learned"}


def same(a: Any, b: Any) -> bool:
    """Equal as a record or a later step would tell them apart (nan equals nan; -0.0 is not
    0.0; an int and the float of it are alike: the Python estimator keeps a speed as either)."""
    if isinstance(a, float) or isinstance(b, float):
        a, b = float(a), float(b)
        return (a != a and b != b) or (a == b and math.copysign(1, a) == math.copysign(1, b))
    if isinstance(a, tuple | list) and isinstance(b, tuple | list):
        return len(a) == len(b) and all(same(u, v) for u, v in zip(a, b, strict=True))
    return bool(a == b) and type(a) is type(b)


def lookahead(cfg: Config) -> LearnedLookahead:
    la = Signaller.from_config(cfg).learned
    assert la is not None
    return la


def check_state(
    py: LearnedLookahead, state: dict[str, Any], co: LearnedLookahead, where: str
) -> None:
    """A twin's scalars (its `state()`) and arrays (`co`'s) against the Python objects' after
    the same calls."""
    for part, obj, kernel in (
        ("latency", py.latency, "LatencyEstimator.step"),
        ("gvf", py.gvf, "PositionGVF.update"),
        ("lookahead", py, "LearnedLookahead.observe"),
    ):
        for name, got in state[part].items():
            want = getattr(obj, name)
            assert same(want, got), (
                f"{where}: {kernel} differs: {name} {want!r} (Python) vs {got!r} (C)"
            )
    for h in range(len(py.gvf.horizons_s)):
        for name in ("_k", "_s"):
            a, b = getattr(py.gvf, name)[h], getattr(co.gvf, name)[h]
            assert a.tobytes() == b.tobytes(), f"{where}: PositionGVF.update differs: {name}[{h}]"
    seen = py.gvf._seen.tobytes() == co.gvf._seen.tobytes()
    assert seen, f"{where}: PositionGVF.update differs: _seen"
    assert same(samples(py), samples(co)), f"{where}: LatencyEstimator samples"


def samples(la: LearnedLookahead) -> list[tuple[float, float]]:
    """The timed reversals (a stopping distance may be nan)."""
    return [(s.latency_s, s.stop_norm) for s in la.latency.samples]


def trial_stream(values: dict[str, Any], motions: int) -> list[tuple[str, tuple[Any, ...]]]:
    """The calls a learned-mode Signaller makes to its LearnedLookahead (target, observe) over
    the record of a real trial of `values` (Python loop), in order."""
    cfg = with_values(Config(), {**LEARNED, **values, "trial.motions": motions})
    sink = MemorySink()
    simulate(cfg, sink=sink, loop="python")
    signaller = Signaller.from_config(cfg)
    la = signaller.learned
    assert la is not None
    calls: list[tuple[str, tuple[Any, ...]]] = []
    target, observe = la.target, la.observe

    def logged_target(*args: Any) -> tuple[int, float]:
        calls.append(("target", tuple(list(a) if isinstance(a, list) else a for a in args)))
        return target(*args)

    def logged_observe(*args: Any) -> None:
        calls.append(("observe", tuple(list(a) if isinstance(a, list) else a for a in args)))
        observe(*args)

    la.target, la.observe = logged_target, logged_observe  # type: ignore[method-assign]
    for obs in observations(sink.to_record({})):
        signaller.step(obs)
    return calls


STREAMS = {
    "automotion": ({"seed": 2}, 8),
    "human": ({"operator.kind": "human", "seed": 1}, 6),
    "on-policy-shoulder-only": (
        {"learner.position_on_policy": True, "features.layout": "shoulder_only", "seed": 4},
        4,
    ),
}


@pytest.mark.parametrize("name", sorted(STREAMS))
def test_the_lookahead_twin_follows_a_real_trial_call_by_call(name: str) -> None:
    """target and observe over a real trial's stream: the same (k, displacement) every tick,
    and the same estimator, GVF and controller state after every call."""
    values, motions = STREAMS[name]
    calls = trial_stream(values, motions)
    cfg = with_values(Config(), {**LEARNED, **values})
    py, co = lookahead(cfg), lookahead(cfg)
    twin = fast._fasttick.LookaheadTwin(fast.learned_spec(co))
    ks = set()
    for i, (method, args) in enumerate(calls):
        want = getattr(py, method)(*args)
        got = getattr(twin, method)(*args)
        if method == "target":
            assert same(want, got), f"call {i}: LearnedLookahead.target {want!r} vs {got!r} (C)"
            ks.add(want[0])
        elif i % 7 == 0 or py.latency.n != co.latency.n:
            check_state(py, twin.state(), co, f"call {i}")
    check_state(py, twin.state(), co, "end")
    # reversals were found and timed, and k moved
    assert py.latency.reversals >= 4 and py.latency.n >= 1 and len(ks) >= 2


def test_the_position_gvf_twin_matches_it_on_a_random_stream() -> None:
    """PositionGVF.update, predict and at on random transitions: long steps (gamma = 0), cuts
    (rho = 0), repeated states and every horizon read, with and without trust."""
    cfg = with_values(Config(), {**LEARNED, "learner.position_horizons": 5})
    py, co = lookahead(cfg), lookahead(cfg)
    for la in (py, co):  # what a flush must visit beside the features learned on: -0 weights
        for h in range(5):  # (which adding +0 makes +0), and traces no step here writes
            la.gvf._k[h][500] = la.gvf._k[h][3] = -0.0
            la.gvf._s[h][900] = 1e-3 * (h + 1)
    twin = fast._fasttick.LookaheadTwin(fast.learned_spec(co))
    rng = np.random.default_rng(11)
    n = py.gvf.n_features
    x_last = [3, 1030]
    for i in range(4000):
        x = [int(rng.integers(0, 40)), int(rng.integers(1024, 1064))]
        if rng.random() < 0.3:
            x = x_last
        cumulant = float(rng.normal(0.01, 0.02))
        dt = float(rng.choice([0.016, 0.004, 0.0, 0.3, float(rng.uniform(0.0, 2.5))]))
        rho = 0.0 if rng.random() < 0.03 else 1.0
        py.gvf.update(x_last, cumulant, x, dt, rho)
        twin.gvf_update(x_last, cumulant, x, dt, rho)
        where = f"step {i}"
        assert same(py.gvf.predict(x), twin.gvf_predict(x)), f"{where}: PositionGVF.predict"
        for horizon in (0.0, 0.05, 0.125, 0.3, 0.7, 1.9, 3.0):
            for trust in (0.0, 0.5, 2.0):
                a, b = py.gvf.at(x, horizon, trust), twin.gvf_at(x, horizon, trust)
                assert same(a, b), f"{where}: PositionGVF.at({x}, {horizon}, {trust}): {a} vs {b}"
        if i % 50 == 0:
            check_state(py, twin.state(), co, where)
        x_last = x
    check_state(py, twin.state(), co, "end")
    assert n == co.gvf.n_features


def test_the_latency_estimator_twin_matches_it_on_a_random_stream() -> None:
    """LatencyEstimator.step on a random motion: reversals through zero, pauses, contacts,
    token flicker and storms, each step's state compared."""
    cfg = with_values(Config(), {**LEARNED, "learner.latency_window": 3})
    py, co = lookahead(cfg), lookahead(cfg)
    twin = fast._fasttick.LookaheadTwin(fast.learned_spec(co))
    assert isinstance(py.latency, LatencyEstimator)
    rng = np.random.default_rng(5)
    t, pos, v, goal, heading = 0.0, 0.5, 0.0, 40.0, 1
    for i in range(20000):
        t += float(rng.choice([0.004, 0.0041, 0.0039]))
        if rng.random() < 0.006:  # a partner turns, pauses, or goes on
            goal = float(rng.choice([-goal, -goal, 0.0, 40.0 if goal <= 0 else -40.0]))
        step = float(rng.choice([2.0, 4.0, 40.0]))  # slow and sudden turns
        v = min(v + step, goal) if v < goal else max(v - step, goal)
        speed = int(round(v + rng.normal(0, 2)))
        if speed > 2:
            heading = 1
        elif speed < -2:
            heading = -1
        pos = min(1.0, max(0.0, pos + speed * 1e-5))
        token = bool(rng.random() < (0.3 if (i // 250) % 4 == 1 else 0.002))
        contact = bool(pos in (0.0, 1.0) or rng.random() < 0.001)
        py.latency.step(t, token, speed, heading, pos, contact)
        twin.est_step(t, token, speed, heading, pos, contact)
        if i % 10 == 0 or py.latency.n != co.latency.n:
            check_state(py, twin.state(), co, f"step {i}")
    assert py.latency.reversals > 20 and py.latency.n > 3


@pytest.mark.parametrize(
    "values",
    [{}, {"features.layout": "conjunctive"}, {"features.layout": "shoulder_only"},
     {"learner.kind": "gtd", "learner.lookahead_beyond_bins": 2}],
    ids=["per-joint", "conjunctive", "shoulder-only", "gtd-beyond2"],
)  # fmt: skip
def test_the_signaller_step_twin_matches_it_in_learned_mode(values: dict[str, Any]) -> None:
    """The learned-mode signaller step (the highest prediction over the bins read) and its
    three record columns, tick by tick."""
    cfg = with_values(Config(), {**LEARNED, **values})
    python, compiled = Signaller.from_config(cfg), Signaller.from_config(cfg)
    twin = fast._fasttick.SignallerTwin(fast.signaller_spec(compiled))
    fields = {**FIELDS, "lookahead_bins": ("lookahead_bins", "LearnedLookahead.target (k)"),
              "pred_displacement": ("pred_displacement", "LearnedLookahead.target"),
              "learned_latency_s": ("learned_latency_s", "LatencyEstimator")}  # fmt: skip
    ks = set()
    for i, obs in enumerate(sweep(6000, seed=9)):
        want = python.step(obs)
        (sh, el) = obs.joints
        got = twin.step(obs.t_s, (sh.position_ticks, el.position_ticks),
                        (sh.speed_units, el.speed_units), (sh.load_units, el.load_units),
                        obs.contact_adc)  # fmt: skip
        got["source"] = SOURCES[got["source"]]
        for key, (field, kernel) in fields.items():
            a, b = getattr(want, field), got[key]
            ok = (a == b and repr(a) == repr(type(a)(b))) or (a != a and b != b)
            assert ok, f"tick {i}: {kernel} differs: {field} {a!r} (Python) vs {b!r} (C)"
        ks.add(want.lookahead_bins)
    assert len(ks) >= 2
    state = twin.state()
    assert (state["x_last"], state["ticks"]) == (list(python._x_last), python.ticks)
    assert learner_state(compiled.learner) == learner_state(python.learner), "learner state"
    assert python.learned is not None and compiled.learned is not None
    check_state(python.learned, state["learned"], compiled.learned, "end")
