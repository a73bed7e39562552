"""The compiled tick: the trial loop in C, for the configurations it covers.

A control tick of the Python loop costs about 50 us, of which the physics (four 1 ms
Chipmunk steps) is under 5 us. The compiled module ``pavsig_sim.loop._fasttick`` (sources in
``pavsig_sim/loop/fasttick/``, built by ``pip install`` where a C compiler is present) runs
the whole tick in C: the simulated arm's readout and contact callbacks, the signaller and its
learners, the learned look-ahead (its position GVFs, latency estimator and controller; a
timed reversal goes to the Python estimator's median), the automotion sequencer, the
velocity goal, the event queue and the record rows, with their CSV text. What it does not
compile it calls in Python: the human operator (its model changes often; called only on the
ticks its ``hold_until_s`` does not cover, the command reused on the others), the event
log's touch rule (on the few ticks where it can change anything), the loop clock's and the
sensors' random draws (a block at a time), the audio cue's delivery. docs/performance.md
has the measurements behind these choices.

What it covers is declared in the configuration schema, leaf by leaf (``compiled`` in
pavsig_sim/core/schema/leaf.py): a leaf it does not implement (``"python"``) at any value but
its default, or a kind outside a leaf's ``compiled_choices``, runs the Python loop, and
perf.json's ``path_reason`` names the leaf. So it fails closed: a new leaf is run in Python
until the compiled loop is declared to implement it, and tests/loop/test_fast_cases.py holds
both loops byte-identical at a non-default value of every leaf declared otherwise.

The Python code stays the reference. The compiled twin follows it expression by expression
and is held to byte-identical records by tests/loop/test_fast_cases.py; it drives the very
objects the Python path builds (the pymunk space, the learners' arrays, the operator), so
their constants come from one place.

`simulate` (pavsig_sim/loop/run.py) runs the compiled path where it is available and
covers the run (`not_covered` says why not), else the Python path; perf.json says which
(``path``, and ``path_reason`` when the Python path ran). If the module is missing or older
than its sources, the Python path runs and a `CompiledPathUnavailable` warning says so once.
"""

from __future__ import annotations

import warnings
from functools import cache
from pathlib import Path
from typing import Any

from pavsig_sim.core.config import Config, leaf_field, leaves
from pavsig_sim.core.protocol import Learner, Operator, Token
from pavsig_sim.core.records import COLUMNS, NullSink, Sink
from pavsig_sim.loop import _fasttick_build
from pavsig_sim.loop.trial import TrialResult, TrialSetup, finish_result, trial_setup

try:
    from pavsig_sim.loop import _fasttick  # type: ignore[attr-defined]

    _IMPORT_ERROR: str | None = None
except ImportError as exc:  # not built: no C compiler at install time, or another platform
    _fasttick = None
    _IMPORT_ERROR = (
        "it was not built at install time"
        if "_fasttick" in str(exc) and "cannot import name" in str(exc)
        else f"it does not load ({exc})"
    )


class CompiledPathUnavailable(RuntimeWarning):
    """The compiled tick cannot run on this installation; trials take the Python path."""


@cache
def unavailable() -> str | None:
    """Why the compiled tick cannot run here at all (None if it can)."""
    if _fasttick is None:
        return (
            f"the compiled trial loop is unavailable: {_IMPORT_ERROR} (install a C compiler "
            "and the Python headers, then reinstall: pip install -e .)"
        )
    folder = Path(__file__).parent / _fasttick_build.FOLDER.name
    sources_here = (folder / _fasttick_build.SOURCES[0]).exists()  # a source checkout
    if sources_here and _fasttick_build.source_hash(folder) != _fasttick.SOURCE_HASH:
        return "the compiled trial loop is older than its sources (rebuild: pip install -e .)"
    from pavsig_sim.plant.compiled import unavailable as plant_unavailable

    return plant_unavailable(_fasttick.layout())


_warned = False


def warn_unavailable() -> None:
    """Warn once per process that the Python path runs because the compiled one cannot."""
    global _warned
    reason = unavailable()
    if reason is not None and not _warned:
        _warned = True
        warnings.warn(f"{reason}; trials run on the pure-Python loop, several times slower",
                      CompiledPathUnavailable, stacklevel=3)  # fmt: skip


def not_covered(
    cfg: Config, learner: Learner | None, operator: Operator | None, sink: Sink | None
) -> str | None:
    """Why the compiled tick does not cover this run (None if it does); also when it is
    unavailable."""
    reason = unavailable()
    if reason is not None:
        return reason
    if learner is not None:
        return "a learner object was passed in"
    if operator is not None:
        return "an operator object was passed in"
    reason = leaf_not_covered(cfg)
    if reason is not None:
        return reason
    if sink is not None and not hasattr(sink, "append_block"):
        return f"the sink {type(sink).__name__} takes rows one at a time (no append_block)"
    fields = dict(_fasttick.fields())
    for name, kind, _, _ in COLUMNS:
        if fields.get(name) != kind:
            return f"record column {name!r} ({kind}) is not produced by the compiled tick"
    return None


@cache
def _limited() -> tuple[tuple[str, tuple[Any, ...], bool], ...]:
    """(path, the values the compiled loop implements, whether they are kinds) of every leaf
    it does not implement at every value: a "python" leaf at its default only, a "read" leaf
    with ``compiled_choices`` at those. A leaf without a valid declaration counts as "python"
    (fail closed; tests/core/test_schema.py refuses it)."""
    out = []
    for path, default in leaves(Config()).items():
        meta = leaf_field(path).metadata
        compiled = meta.get("compiled")
        if compiled == "read" and "compiled_choices" in meta:
            out.append((path, tuple(meta["compiled_choices"]), True))
        elif compiled not in ("read", "setup"):
            out.append((path, (default,), False))
    return tuple(out)


def _same(a: Any, b: Any) -> bool:
    # repr too: -0.0 == 0.0, and True == 1, yet the Python loop may tell them apart
    return bool(a == b) and repr(a) == repr(b)


def leaf_not_covered(cfg: Config) -> str | None:
    """The first leaf of `cfg` (in schema order) at a value the compiled loop does not
    implement, said as perf.json's ``path_reason`` says it (None if there is none)."""
    values = leaves(cfg)
    for path, allowed, kinds in _limited():
        value = values[path]
        if not any(_same(value, a) for a in allowed):
            if kinds:
                compiled_kinds = ", ".join(map(repr, allowed))
                return f"{path} {value!r} has no compiled twin (only {compiled_kinds} have)"
            return (
                f"{path} {value!r} is not implemented by the compiled loop (only its default "
                f"{allowed[0]!r} is)"
            )
    return None


def _parts_not_covered(parts: TrialSetup) -> str | None:
    """Why the parts built for this run are not the ones the compiled twin mirrors."""
    from pavsig_sim.core.rules import DirectionOfMotion, Normaliser
    from pavsig_sim.core.timing import LoopClock
    from pavsig_sim.learners import DirectionalGTD, PositionGVF, TDLambda, TileCoder
    from pavsig_sim.loop.lookahead import LatencyEstimator, LearnedLookahead
    from pavsig_sim.loop.signalling import Signaller
    from pavsig_sim.operators.automotion import Automotion
    from pavsig_sim.operators.human import HumanOperator
    from pavsig_sim.operators.internal import InternalModelHuman

    s = parts.signaller
    la = s.learned
    learned = la is None or (
        type(la) is LearnedLookahead
        and type(la.gvf) is PositionGVF
        and type(la.latency) is LatencyEstimator
    )
    checks = (
        (type(s) is Signaller, "signaller"),
        (type(s.learner) in (TDLambda, DirectionalGTD), "learner"),
        (type(s.coder) is TileCoder and s.coder.n_joints == 2, "tile coder"),
        (type(s.normaliser) is Normaliser, "normaliser"),
        (learned, "learned look-ahead"),
        (type(s.direction_rule) is DirectionOfMotion, "direction rule"),
        # Both person models are Python objects the compiled tick calls, as the Python loop does.
        (type(parts.operator) in (Automotion, HumanOperator, InternalModelHuman), "operator"),
        (isinstance(getattr(parts.period, "__self__", None), LoopClock), "loop clock"),
    )
    for ok, what in checks:
        if not ok:
            return f"the {what} is not the one the compiled tick mirrors"
    return None


def signaller_spec(s: Any) -> dict[str, Any]:
    """What the compiled signaller step reads from the Signaller `s` (its learner's arrays it
    drives in place); also tests/loop/test_twins.py's, to run that step on its own."""
    from pavsig_sim.learners import DirectionalGTD, td

    n, c, rule = s.normaliser, s.coder, s.direction_rule
    return {
        "learner": s.learner,
        "directional": int(isinstance(s.learner, DirectionalGTD)),
        # Normaliser's own numbers (not recomputed: the twin divides by the very same floats)
        "s_lo": n._s_lo,
        "s_range": n._s_range,
        "e_lo": n._e_lo,
        "e_range": n._e_range,
        "s_cap": n._s_cap,
        "s_vrange": n._s_vrange,
        "e_cap": n._e_cap,
        "e_vrange": n._e_vrange,
        "position_bins": c.position_bins,
        "velocity_bins": c.velocity_bins,
        "grid_size": c.grid_size,
        "layout": ("per_joint", "conjunctive", "shoulder_only").index(c.layout),
        "coded_joints": c.coded_joints,
        "n_joints": c.n_joints,
        "velocity_offset": c.velocity_offset,
        "still_speed_units": rule.still_speed_units,
        "zero_when_still": int(rule._zero_when_still),
        "heading": rule.heading,
        "direction": rule.direction,
        "lookahead": s.lookahead,
        "threshold": s.threshold,
        "cumulant_scale": s.cumulant_scale,
        "contact_threshold_adc": s.contact_threshold_adc,
        "x_last": list(s._x_last),
        "ticks": s.ticks,
        "g_min": td.G_MIN,
        "learned": None if s.learned is None else learned_spec(s.learned),
    }


#: The names of what the compiled learned look-ahead keeps of each Python object's state (its
#: end state is written back under them).
_LATENCY_STATE = (
    "latency_s", "spread_s", "stop_norm", "reversals", "_first", "_have_first", "_token_prev",
    "_last_on_s", "_h", "_cruise", "_slowing", "_t_hi", "_p_hi", "_t_on", "_p_far",
    "_still_since", "_from_still", "_t_prev", "_v_prev", "_p_prev", "_react_h", "_react_t",
    "_away_t",
)  # fmt: skip
_GVF_STATE = ("_g", "_d", "_gamma_last", "_v_old", "_cut")
_LOOKAHEAD_STATE = ("_anchor", "_cut", "_since")


def learned_spec(la: Any) -> dict[str, Any]:
    """What the compiled learned look-ahead reads from the LearnedLookahead `la`: its position
    GVFs' arrays (driven in place) and scalars, its latency estimator's state and the Python
    ``_add`` it hands timed reversals to; also tests/loop/test_twins.py's."""
    from pavsig_sim.learners import td
    from pavsig_sim.loop import lookahead

    g, est = la.gvf, la.latency
    return {
        "gvf": {
            "n_features": g.n_features,
            "n_horizons": len(g.horizons_s),
            "horizons_s": list(g.horizons_s),
            "inv_tau": list(g._inv_tau),
            "alpha": g.alpha,
            "lam": g.lam,
            "last": g._last,
            "k": list(g._k),
            "s": list(g._s),
            "seen": g._seen,
            "g_min": td.G_MIN,
            **{name: getattr(g, name) for name in _GVF_STATE},
        },
        "latency": {
            "estimator": est,
            "add": est._add,
            "still": est.still,
            "_moving": est._moving,
            "norm_per_unit_s": est.norm_per_unit_s,
            "onset_fraction": est.onset_fraction,
            "max_wait_s": est.max_wait_s,
            "quiet_s": est.quiet_s,
            "near_full": lookahead._NEAR_FULL,
            "smooth": lookahead._SMOOTH,
            "standstill_s": lookahead._STANDSTILL_S,
            "spoiled": lookahead._SPOILED,
            **{name: getattr(est, name) for name in _LATENCY_STATE},
        },
        "position_bins": la.position_bins,
        "beyond_bins": la.beyond_bins,
        "every_ticks": la.every_ticks,
        "margin_sd": la.margin_sd,
        "trust": la.trust,
        "on_policy": int(la.on_policy),
        **{name: getattr(la, name) for name in _LOOKAHEAD_STATE},
    }


def adopt_learned(la: Any, state: dict[str, Any]) -> None:
    """The compiled learned look-ahead's state (`learned_spec`'s twin's), into `la`."""
    for obj, part, names in (
        (la, "lookahead", _LOOKAHEAD_STATE),
        (la.gvf, "gvf", _GVF_STATE),
        (la.latency, "latency", _LATENCY_STATE),
    ):
        for name in names:
            setattr(obj, name, state[part][name])


def automotion_spec(operator: Any) -> dict[str, Any] | None:
    """What the compiled automotion twin reads from `operator` (None if it is no Automotion)."""
    from pavsig_sim.operators import automotion

    if type(operator) is not automotion.Automotion:
        return None
    timer = operator.timer  # None: the sequencer acts in the control loop (period 0)
    return {
        "speed": operator._speed,
        "min_ticks": operator._min_ticks,
        "max_ticks": operator._max_ticks,
        "backoff_ticks": operator._backoff_ticks,
        "phase": operator._phase,
        "token_pending": int(operator._token_pending),
        "has_goal": int(operator._goal is not None),
        "goal": operator._goal if operator._goal is not None else 0,
        "phase_start_s": operator._phase_start_s,
        "reaction_delay_s": operator._delay_s,
        "act_at_s": operator._act_at_s,
        "timer_period_s": timer.period_s if timer is not None else 0.0,
        "timer_granularity_s": timer.granularity_s if timer is not None else 0.0,
        "timer_phase_s": timer.phase_s if timer is not None else 0.0,
        "timer_tick_phase_s": timer.tick_phase_s if timer is not None else 0.0,
        "motions_done": operator.motions_done,
        "tolerance_ticks": automotion.BACKOFF_TOLERANCE_TICKS,
        "timeout_s": automotion.BACKOFF_TIMEOUT_S,
        "moves": automotion._MOVES,
    }


def run_compiled(cfg: Config, arm: Any, sink: Sink) -> tuple[TrialResult | None, str | None, float]:
    """Run one trial of `cfg` on the fresh SimArm `arm` with the compiled tick, rows to `sink`
    in blocks. Returns (result, None, physics wall s), or (None, reason, 0.0) without having
    touched the arm if the parts built are not the ones the twin mirrors (run the Python
    path then). Ctrl-C ends the trial (``ended_by = "interrupt"``) with every row so far in
    the sink, as run_trial does."""
    from pavsig_sim.core.motion import TICKS_PER_S_PER_SPEED_UNIT, velocity_goal
    from pavsig_sim.plant import compiled

    kernel = _fasttick.Kernel()
    parts = trial_setup(cfg, arm, kernel)
    reason = _parts_not_covered(parts)
    if reason is not None:
        return None, reason, 0.0
    auto = automotion_spec(parts.operator)
    result, lim = parts.result, parts.limits
    spec = {
        "plant": compiled.compiled_spec(arm),
        "signaller": signaller_spec(parts.signaller),
        "operator": parts.operator,
        "hold": None if auto is not None else getattr(parts.operator, "hold_until_s", None),
        "ramp": None if auto is not None else getattr(parts.operator, "ramp_segment", None),
        "automotion": auto,
        "audio": int(parts.audio),
        "deliver": parts.deliver if parts.audio else None,
        "repeat_s": parts.repeat_s,
        "min_ticks": lim.min_ticks,
        "max_ticks": lim.max_ticks,
        "max_speed_units": lim.max_speed_units,
        "limits": lim,
        "horizon_s": parts.horizon_s,
        "goal_at_limit": int(parts.velocity_mode == "goal_at_limit"),
        "ticks_per_s_per_speed_unit": TICKS_PER_S_PER_SPEED_UNIT,
        "velocity_goal": velocity_goal,
        "target_motions": parts.target_motions,
        "max_time_s": parts.max_time_s,
        "flush_interval_s": getattr(sink, "block_interval_s", None) or cfg.record.flush_interval_s,
        "keep_rows": int(not isinstance(sink, NullSink)),
        "columns": [(name, kind) for name, kind, _, _ in COLUMNS],
        "token": Token,
        "note": result.note,
        "result": result,
        "next_periods": parts.period.__self__.next_periods,  # type: ignore[attr-defined]
    }
    trial = _fasttick.Trial(spec, kernel)
    saved = compiled.install_callbacks(
        arm, _fasttick.callbacks(), [trial.wall_data(i) for i in range(3)]
    )
    interrupted = False
    try:
        done = False
        while not done:
            try:
                done = trial.run()
            finally:  # whatever happens, the rows done so far reach the sink
                block = trial.take_rows()
                if len(block):
                    sink.append_block(block)  # type: ignore[attr-defined]
    except KeyboardInterrupt:
        interrupted = True
    finally:
        compiled.restore_callbacks(saved)
        state = trial.state()
        compiled.adopt_state(arm, state["plant"])
        _adopt(parts, state)
    result.ticks, result.sim_time_s = state["ticks"], state["sim_time_s"]
    result.motions = parts.operator.motions_done
    if interrupted:
        result.ended_by = "interrupt"
    elif state["ended"]:
        result.ended_by = state["ended_by"]
    return finish_result(result, parts.operator), None, float(state["plant"]["physics_s"])


def _adopt(parts: TrialSetup, state: dict[str, Any]) -> None:
    """The compiled twins' end state, into the Python signaller and sequencer (the learners
    already hold theirs)."""
    s, sig = parts.signaller, state["signaller"]
    s._x_last, s.ticks = sig["x_last"], sig["ticks"]
    if s.learned is not None:
        adopt_learned(s.learned, sig["learned"])
    s.direction_rule.heading, s.direction_rule.direction = sig["heading"], sig["direction"]
    auto = state["automotion"]
    if auto is not None:
        op: Any = parts.operator
        op._phase, op._token_pending, op._phase_start_s, op._act_at_s = (
            auto["phase"],
            auto["token_pending"],
            auto["phase_start_s"],
            auto["act_at_s"],
        )
        op._goal = auto["goal"] if auto["has_goal"] else None
        op.motions_done = auto["motions_done"]
