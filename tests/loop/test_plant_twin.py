"""The compiled arm (pavsig_sim/loop/fasttick/plant.c) against `SimArm` (pavsig_sim/plant/),
kernel by kernel: `plant_read`, `plant_command`, `plant_advance`, `set_goal`, `signed_load`,
`refill_noise` and the three collision callbacks (`pavsig_begin`, `pavsig_pre_solve`,
`pavsig_separate`).

Two SimArms are built alike (one config, one seed): the Python one runs its own `read`,
`command` and `_advance`; the other's space is run by the compiled twin (`PlantTwin`, in
plant_twin.c), with its collision handlers pointed at plant.c's callbacks. Both get the same
calls, and after every call the test compares what it returned, the arm's bookkeeping, every
body and constraint of the two spaces, and each collision callback's call (what it saw, what
it did), so that a mismatch says which kernel and which call: the whole-trial comparisons
(tests/loop/test_fast_cases.py) only say "ticks differ"."""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest

from pavsig_sim.core.config import Config, with_values
from pavsig_sim.core.protocol import JointCommand
from pavsig_sim.core.seeding import spawn_rngs
from pavsig_sim.loop import fast

pytestmark = pytest.mark.skipif(fast.unavailable() is not None, reason="compiled tick not built")

if fast.unavailable() is None:
    from pavsig_sim.plant import SimArm, compiled
    from pavsig_sim.plant import servo as servo_mod
    from pavsig_sim.plant.chipmunk import CP_STAMP, ffi, lib
    from pavsig_sim.plant.contact import ROD_TYPE, WALL_TYPE0

Call = tuple[Any, ...]  # ("read", t) | ("command", t, goal, speed) | ("advance", t)

# The read's values, in PlantTwin.read's order, and the kernel that computes each.
READ_FIELDS = (
    ("sample instant", "plant_advance"),
    ("shoulder position", "plant_read"),
    ("elbow position", "plant_read"),
    ("shoulder speed", "plant_read"),
    ("elbow speed", "plant_read"),
    ("shoulder load", "signed_load"),
    ("elbow load", "signed_load"),
    ("ADC left", "plant_read"),
    ("ADC right", "plant_read"),
    ("ADC back", "plant_read"),
)
# The arm's bookkeeping (PlantTwin.probe), the kernel that keeps each field, and the field as
# SimArm keeps it.
PROBE: dict[str, tuple[str, Callable[[Any], Any]]] = {
    "step": ("plant_advance", lambda a: a._step),
    "target": ("plant_advance", lambda a: a._target),
    "target_t": ("plant_advance", lambda a: a._target_t),
    "sample_s": ("plant_advance", lambda a: a._sample_s),
    "last_call_s": ("plant_advance", lambda a: a._last_call_s),
    "pending": ("plant_command (its queue)", lambda a: list(a._pending)),
    "phases": ("set_goal", lambda a: tuple(j.phase for j in a._joints)),
    "contact_k": ("plant_read (the Arduino line it takes)", lambda a: a._contact_k),
    "closure": ("plant_read (the Arduino line it takes)", lambda a: a._closure),
    "touching": ("pavsig_begin / pavsig_separate", lambda a: a._touching),
    "contact_log": ("pavsig_begin / pavsig_separate", lambda a: list(a._contact_log)),
    "closures_n": ("pavsig_begin / pavsig_separate", lambda a: len(a.closures)),
    "last_closure": (
        "pavsig_begin / pavsig_separate",
        lambda a: a.closures[-1] if a.closures else None,
    ),
    "noise_i": ("refill_noise", lambda a: a._noise_i),
    "noise_n": ("refill_noise", lambda a: len(a._noise)),
    "noise_row": ("refill_noise", lambda a: a._noise[a._noise_i - 1] if a._noise_i else None),
}
ADVANCE = ("step", "target", "target_t", "sample_s", "last_call_s")
BODY_FIELDS = ("position", "angle", "velocity", "angular_velocity")
CONSTRAINT_FIELDS = ("max_force", "max_bias", "error_bias", "impulse")
CALLBACKS = {
    "begin": "pavsig_begin",
    "pre_solve": "pavsig_pre_solve",
    "separate": "pavsig_separate",
}


def exact(x: Any) -> Any:
    """`x` with each float as its bits (so -0.0 differs from 0.0 and nan equals nan) and bools
    told from ints, for comparisons that must hold bit for bit."""
    if isinstance(x, bool):
        return ("bool", x)
    if isinstance(x, float):
        return struct.pack("<d", x)
    if isinstance(x, (tuple, list)):
        return tuple(exact(v) for v in x)
    return x


def arm_of(cfg: Config) -> SimArm:
    rngs = spawn_rngs(cfg.seed)
    return SimArm(cfg, rngs["plant"], rngs["sensors"])


def traced_python_callbacks(arm: SimArm, trace: list[dict[str, Any]]) -> None:
    """Wrap the Python arm's collision callbacks so each call is logged in `trace` as
    PlantTwin.take_trace logs plant.c's: what it saw, then what it did."""
    fore = arm._fore

    def wrap(cb: Any, kind: str, wall: int) -> Any:
        def call(arbiter: Any, space: Any, data: Any) -> None:
            seen: dict[str, Any] = {
                "step": int(CP_STAMP(arm._cp_space)),
                "touching": arm._touching[wall],
            }
            if kind == "pre_solve":
                ps = arbiter.contact_point_set
                seen["normal"] = tuple(ps.normal)
                seen["points"] = [
                    (tuple(p.point_a), tuple(p.point_b), p.distance) for p in ps.points
                ]
                seen["forearm velocity"] = tuple(fore.velocity)
                seen["forearm angular velocity"] = fore.angular_velocity
            seen["force"], seen["torque"] = tuple(fore.force), fore.torque
            n = len(arm.closures)
            cb(arbiter, space, data)
            did = {
                "touching": arm._touching[wall],
                "logged": None if kind == "pre_solve" else arm._contact_log[-1],
                "closure": arm.closures[-1] if len(arm.closures) > n else None,
                "force": tuple(fore.force),
                "torque": fore.torque,
            }
            trace.append({"callback": CALLBACKS[kind], "wall": wall, "seen": seen, "did": did})

        return call

    for wall in range(3):
        handler = arm._space._handlers[(ROD_TYPE, WALL_TYPE0 + wall)]
        for kind in CALLBACKS:
            cb = getattr(handler, kind)
            if cb is not None:
                setattr(handler, kind, wrap(cb, kind, wall))


class Pair:
    """A Python SimArm and the compiled arm driving a second one's space, called alike."""

    def __init__(self, cfg: Config) -> None:
        self.py, self.arm_c = arm_of(cfg), arm_of(cfg)
        probes = {
            n: int(ffi.cast("uintptr_t", ffi.addressof(lib, n)))
            for n in ("cpBodyGetForce", "cpBodyGetTorque", "cpBodyGetVelocity")
        }
        self.c = fast._fasttick.PlantTwin(compiled.compiled_spec(self.arm_c), probes)
        self.saved = compiled.install_callbacks(
            self.arm_c,
            fast._fasttick.PlantTwin.callbacks(),
            [self.c.wall_data(i) for i in range(3)],
        )
        self.trace: list[dict[str, Any]] = []
        traced_python_callbacks(self.py, self.trace)
        self.n = 0  # calls so far
        self.seen: dict[str, int] = {}  # how often each edge case came up

    def close(self) -> None:
        compiled.restore_callbacks(self.saved)  # before the twin (their user data) goes

    def fail(self, call: Call, kernel: str, what: str, a: Any, b: Any) -> None:
        pytest.fail(f"call {self.n} {call!r}: {kernel} {what} differs: Python {a!r}, C {b!r}")

    def call(self, call: Call) -> None:
        """Make `call` on both arms and compare everything after it (see the module doc)."""
        kind, t = call[0], call[1]
        self.n += 1
        out: list[Any] = []
        for side in ("python", "c"):
            try:
                out.append(self._make(side, kind, t, call[2:]))
            except Exception as exc:  # both must refuse a bad call, and change nothing
                out.append(exc)
        refused = [isinstance(o, Exception) for o in out]
        if refused[0] != refused[1]:
            kernel = {"read": "plant_read", "command": "plant_command"}.get(kind, "plant_advance")
            self.fail(call, kernel, "refusal", out[0], out[1])
        if refused[0]:
            self.seen["refused"] = self.seen.get("refused", 0) + 1
        probe = self.c.probe()
        self._compare_probe(call, probe, ADVANCE)  # a wrong step count would show everywhere
        self._compare_trace(call)
        self._compare_probe(call, probe, tuple(PROBE))
        if kind == "read" and not refused[0]:
            obs = out[0]
            (s, e), adc = obs.joints, obs.contact_adc
            want = (
                obs.t_s,
                s.position_ticks,
                e.position_ticks,
                s.speed_units,
                e.speed_units,
                s.load_units,
                e.load_units,
                *adc,
            )
            t_c, pos, speed, load, adc_c = out[1]
            got = (t_c, *pos, *speed, *load, *adc_c)
            for (what, kernel), a, b in zip(READ_FIELDS, want, got, strict=True):
                if exact(a) != exact(b):
                    self.fail(call, kernel, what, a, b)
            if speed[0] == 0 or speed[1] == 0:
                self.seen["still"] = self.seen.get("still", 0) + 1
        self._compare_state(call)

    def _make(self, side: str, kind: str, t: float, args: tuple[Any, ...]) -> Any:
        if side == "python":
            if kind == "read":
                return self.py.read(t)
            if kind == "command":
                return self.py.command(t, (JointCommand(*args), None))
            return self.py._advance(t)
        return getattr(self.c, kind)(t, *args) if kind == "command" else getattr(self.c, kind)(t)

    def _compare_trace(self, call: Call) -> None:
        got, want = self.c.take_trace(), self.trace[:]
        self.trace.clear()
        for i, (a, b) in enumerate(zip(want, got, strict=False)):
            where = f"callback {i} ({a['callback']}, wall {a['wall']}, step {a['seen']['step']})"
            if (a["callback"], a["wall"]) != (b["callback"], b["wall"]):
                self.fail(call, where, "which callback ran", a, b)
            for part, whose in (
                ("seen", "the physics before it (its inputs)"),
                ("did", a["callback"]),
            ):
                if a[part].keys() != b[part].keys():
                    self.fail(call, where, f"{part} keys", sorted(a[part]), sorted(b[part]))
                for key, x in a[part].items():
                    if exact(x) != exact(b[part][key]):
                        self.fail(call, f"{where}: {whose}", key, x, b[part][key])
        if len(want) != len(got):
            self.fail(call, "the physics", "number of collision callbacks", want, got)
        kinds = [(a["callback"], a["wall"]) for a in want]
        for wall in range(3):
            if ("pavsig_begin", wall) in kinds and ("pavsig_separate", wall) in kinds:
                self.seen["begin and separate in one call"] = (
                    self.seen.get("begin and separate in one call", 0) + 1
                )
        for name, _ in kinds:
            self.seen[name] = self.seen.get(name, 0) + 1

    def _compare_probe(self, call: Call, probe: dict[str, Any], keys: tuple[str, ...]) -> None:
        for key in keys:
            kernel, of = PROBE[key]
            a, b = of(self.py), probe[key]
            if exact(a) != exact(b):
                self.fail(call, kernel, key, a, b)

    def _compare_state(self, call: Call) -> None:
        """Every body and constraint of the two spaces (the physics, and what set_goal and
        the read's torque cap wrote into the servos)."""
        if self.c.probe()["noise_i"] == 1:
            self.seen["noise refill"] = self.seen.get("noise refill", 0) + 1
        py, co = self.py._space, self.arm_c._space
        if CP_STAMP(py._space) != CP_STAMP(co._space):
            self.fail(
                call,
                "plant_advance",
                "physics steps taken",
                CP_STAMP(py._space),
                CP_STAMP(co._space),
            )
        for i, (a, b) in enumerate(zip(py.bodies, co.bodies, strict=True)):
            for f in BODY_FIELDS:
                x, y = getattr(a, f), getattr(b, f)
                if exact(x) != exact(y):
                    self.fail(call, "the physics steps (plant_advance)", f"body {i} {f}", x, y)
        servos = {
            id(j.servo): n for j, n in zip(self.py._joints, ("shoulder", "elbow"), strict=True)
        }
        for a, b in zip(py.constraints, co.constraints, strict=True):
            name = servos.get(id(a))
            fields = CONSTRAINT_FIELDS + (("phase",) if name else ())
            for f in fields:
                x, y = getattr(a, f), getattr(b, f)
                if exact(x) != exact(y):
                    kernel = (
                        "set_goal"
                        if f in ("phase", "max_bias")
                        else "set_goal / plant_read's torque cap"
                    )
                    if name is None or f in ("impulse", "error_bias"):
                        kernel = "the physics steps (plant_advance)"
                    self.fail(call, kernel, f"{name or type(a).__name__} {f}", x, y)


@contextmanager
def pair(cfg: Config) -> Iterator[Pair]:
    p = Pair(cfg)
    try:
        yield p
    finally:
        p.close()


def random_stream(seed: int, n: int) -> list[Call]:
    """`n` calls as a host's loop makes them, and some it should not: a read and a command
    per ~4 ms tick (jittered, now and then a late tick, a command alone or an advance), goals
    held for a while then changed: into the walls and back (reversals through the gear play),
    at and beyond the limits, at speeds from 1 to past the cap; a few calls the arm refuses
    (moving speed 0 or 1024, a call earlier than the last)."""
    rng = np.random.default_rng(seed)
    out: list[Call] = []
    t, goal, speed, hold = 0.0, 2048, 67, 0
    for _ in range(n):
        if hold <= 0:
            hold = int(rng.integers(5, 200))
            goal = int(
                rng.choice(
                    [1028, 3073, 1000, 3200, 1689, 2407, 1650, 2450, *rng.integers(1500, 2600, 4)]
                )
            )
            speed = int(rng.choice([1, 2, 30, 67, 67, 68, 400, 1023, *rng.integers(1, 68, 4)]))
        hold -= 1
        u = rng.random()
        if u < 0.6:
            out.append(("read", t))
            out.append(("command", t, goal, speed))
        elif u < 0.8:
            out.append(("read", t))
        elif u < 0.9:
            out.append(("command", t, goal, speed))
        elif u < 0.97:
            out.append(("advance", t))
        elif u < 0.98:
            out.append(("command", t, goal, int(rng.choice([0, 1024, -3]))))  # refused
        elif u < 0.99:
            out.append(("read", t - 0.01))  # earlier than the last call: refused
        else:
            out.append(("read", t - 5e-10))  # within the 1 ns the arm tolerates
        t += float(rng.choice([0.004, 0.004, 0.004, 0.0039, 0.0041, 0.0, 0.02, 0.25]))
    return out


CONFIGS: dict[str, dict[str, object]] = {
    "default": {},
    "rigid": {"plant.contact_compliance_m_per_n": 0.0},
    "play-2deg-noisy-still": {"plant.backlash_deg": 2.0, "sensors.still_below_units": 0.0},
    "slow-bus": {"sensors.bus_latency_s": 0.003, "plant.motor_response_s": 0.0025, "seed": 5},
}


@pytest.mark.parametrize("case", sorted(CONFIGS))
def test_the_compiled_arm_matches_simarm_call_by_call_on_random_streams(case: str) -> None:
    cfg = with_values(Config(), {"seed": 3, **CONFIGS[case]})
    with pair(cfg) as p:
        for call in random_stream(seed=11, n=3000):
            p.call(call)
    # The stream reached the edge cases: refused calls, still joints, a noise block refilled,
    # contacts begun and ended (in one call too), the compliant push.
    for what in ("refused", "still", "noise refill", "pavsig_begin", "pavsig_separate"):
        assert p.seen.get(what, 0) > 0, (what, p.seen)
    assert p.seen.get("noise refill", 0) >= 3, p.seen
    if case != "rigid":
        assert p.seen.get("pavsig_pre_solve", 0) > 100, p.seen
    else:
        assert "pavsig_pre_solve" not in p.seen


def test_a_contact_begun_and_ended_within_one_call_matches() -> None:
    """A touch that begins and ends between two reads (the rod, driven to 1689 ticks at full
    speed, meets the left wall at 0.688 s and leaves it at 0.72 s), so that one call runs
    both callbacks and one Arduino line takes both changes: its closure count is back at 0
    with nothing left in the log."""
    cfg = with_values(Config(), {"seed": 3})
    ticks = [0.004 * i for i in range(150)] + [0.735] + [0.739 + 0.004 * i for i in range(200)]
    with pair(cfg) as p:
        for t in ticks:
            p.call(("read", t))
            if t == 0.735:
                graze = dict(p.seen)
                assert (p.py._closure, list(p.py._contact_log)) == ([0, 0, 0], []), "one line"
            p.call(("command", t, 1689 if t < 1.2 else 2048, 67))
    assert graze.get("begin and separate in one call", 0) == 1, graze
    assert p.seen.get("pavsig_begin", 0) >= 2, p.seen


def trial_calls(cfg: Config) -> list[Call]:
    """The plant calls of one real trial of `cfg` on the Python loop, in order."""
    from pavsig_sim.loop.run import simulate

    calls: list[Call] = []
    read, command = SimArm.read, SimArm.command

    def reading(self: SimArm, t_s: float) -> Any:
        calls.append(("read", t_s))
        return read(self, t_s)

    def commanding(self: SimArm, t_s: float, commands: Any) -> None:
        (cmd, elbow) = commands
        assert elbow is None
        calls.append(("command", t_s, cmd.goal_ticks, cmd.speed_units))
        command(self, t_s, commands)

    mp = pytest.MonkeyPatch()
    mp.setattr(SimArm, "read", reading)
    mp.setattr(SimArm, "command", commanding)
    try:
        simulate(cfg, loop="python")
    finally:
        mp.undo()
    return calls


@pytest.mark.parametrize("operator", ["automotion", "human"])
def test_the_compiled_arm_matches_simarm_on_a_real_trials_calls(operator: str) -> None:
    cfg = with_values(Config(), {"trial.motions": 2, "seed": 7, "operator.kind": operator})
    calls = trial_calls(cfg)
    assert len(calls) > 1000
    with pair(cfg) as p:
        for call in calls:
            p.call(call)
    assert p.seen.get("pavsig_begin", 0) >= 2 and p.seen.get("pavsig_pre_solve", 0) > 100, p.seen


def test_set_goal_twin_matches_servo_set_goal() -> None:
    """set_goal on its own, on both joints (the shoulder sets its torque cap from the new
    error, the elbow keeps its own): goals at, inside and past the limits and the encoder's
    range, speeds 0 (set_goal is below the command's refusal), 1, the cap and past the
    motor's no-load speed, with the arm moved between goals."""
    cfg = with_values(Config(), {"seed": 3})
    rng = np.random.default_rng(5)
    goals = [0, 1, 1028, 1689, 2048, 2407, 3073, 4095, 4096, -7, 9000, *rng.integers(900, 3200, 20)]
    speeds = [0, 1, 45, 67, 68, 1023, 5000, *rng.integers(1, 1024, 5)]
    with pair(cfg) as p:
        t = 0.0
        for goal in goals:
            for speed in speeds:
                for joint in (0, 1):
                    p.py._joints[joint].set_goal(int(goal), int(speed))
                    p.c.set_goal(joint, int(goal), int(speed))
                    call = ("set_goal", joint, int(goal), int(speed))
                    p._compare_probe(call, p.c.probe(), ("phases",))
                    p._compare_state(call)
                t += 0.007
                p.call(("advance", t))


def test_signed_load_twin_matches_servo_signed_load() -> None:
    """The present load from a servo's impulse: the sign from the error (+, -, 0 and -0.0),
    round half to even at the ties, the 1023 cap."""
    arm = arm_of(Config())
    lpis = [*arm._load_per_impulse, 1.0, 0.5]
    rng = np.random.default_rng(2)
    impulses = [
        0.0,
        0.5,
        1.5,
        2.5,
        1022.5,
        1023.5,
        1e9,
        math.nextafter(2.5, 0.0),
        *rng.exponential(1.0, 50),
        *rng.exponential(1e-4, 50),
    ]
    errors = [0.0, -0.0, 1e-300, -1e-300, 0.3, -0.3, *rng.normal(0.0, 0.01, 10)]
    n = 0
    for lpi in lpis:
        for impulse in impulses:
            for err in errors:
                want = servo_mod.signed_load(float(err), float(impulse), lpi)
                got = fast._fasttick.signed_load(
                    float(err), float(impulse), lpi, servo_mod.MAX_LOAD_UNITS
                )
                assert got == want, (
                    f"signed_load({err!r}, {impulse!r}, {lpi!r}): Python {want}, C {got}"
                )
                n += 1
    assert n > 1000
