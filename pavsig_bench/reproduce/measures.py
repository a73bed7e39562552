"""The claims' measures, one value per trial, from a record (as defined in claims.toml).

:func:`approaches` cuts a record into legs and holds, per leg, what the claims and the paper's
views look at: the stop, the approach peak of the signalling and the visited-state prediction,
the touch (if any) and whether a prediction token came before it. :func:`measure` turns that
into the named measures of ``claims.toml`` (plus descriptive ones for the report: tokens,
spurious tokens, leg durations, pauses). Every count is of touches (core.rules.EventLog).

Legs come from the shoulder position alone (:func:`pavsig_bench.compare.legs.leg_spans`, a
hysteresis of one position bin), so the direction rule, read noise and pauses do not split
them; the same record gives the same legs whichever rule made it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pavsig_bench.compare.legs import (
    cue_latencies_s,
    cue_reversals,
    leaving_half,
    leg_spans,
    pause_flags,
    record_direction_rule,
)
from pavsig_bench.sweep.stats import fixed_mean, fixed_std
from pavsig_sim.core.config import Config
from pavsig_sim.core.records import Record
from pavsig_sim.core.rules import EventLog, TouchRule, rising_edges

HYSTERESIS_TICKS = 64  # one shoulder-position bin (2045 ticks / 32): the learner's resolution
SIDES = {"right": 1, "left": -1}
#: Measures whose values are counts, and fractions (their intervals stay in their range).
COUNTS = (
    "touches", "warmup_touches", "late_touches", "warmup_touches_per_side",
    "touches_after_first_per_side",
)  # fmt: skip
FRACTIONS = (
    "unwarned_fraction", "spike_fraction", "retract_fraction", "creep_fraction",
    "steady_stop_fraction", "warned_fraction", "past_token_fraction",
)  # fmt: skip
#: Every measure a claim may name, in claims.toml's order (tests check the two agree).
CLAIM_MEASURES = (
    *COUNTS[:3], "warmup_touches_per_side", "approach_decay_signal", "approach_decay_visited",
    "decay_signal_minus_visited", *FRACTIONS[:4], "stop_spread_ticks", COUNTS[4],
    *FRACTIONS[4:],
)  # fmt: skip
#: Descriptive measures for the report's tables and mechanism notes (not judged).
DESCRIPTIVE = (
    "prediction_tokens", "spurious_tokens", "tokens_per_motion", "sim_time_s",
    "leg_duration_s", "leg_duration_cv", "pause_fraction", "pause_or_slow_fraction",
    "stretches", "overshoot_ticks",
    "contact_learn_approach", "contact_learn_other", "contact_learn_neither",
    "cue_latency_s", "spurious_cue_fraction", "contact_cue_fraction",
)  # fmt: skip


@dataclass(frozen=True)
class Approaches:
    """Per completed leg of one record (arrays of equal length, one entry per leg)."""

    start: np.ndarray  # first tick index of the leg
    stop: np.ndarray  # tick index of its extreme
    direction: np.ndarray  # +1 toward the right wall, -1 toward the left
    stop_ticks: np.ndarray  # shoulder position at the extreme
    motion: np.ndarray  # motion index at the extreme
    peak_signal: np.ndarray  # approach peak of the signalling prediction (NaN: no approach)
    peak_signal_tick: np.ndarray  # where it was (-1: none)
    peak_visited: np.ndarray  # approach peak of the visited-state prediction
    touch: np.ndarray  # tick index of the touch onset in the leg, -1 if untouched
    warned: np.ndarray  # a prediction token began on the approach before the touch / stop
    touch_ticks: np.ndarray  # all touch onsets of the record (tick indices)
    touch_motions: np.ndarray
    touch_sides: tuple[str, ...]
    token_ticks: np.ndarray  # prediction-token onsets (tick indices)

    @property
    def touched(self) -> np.ndarray:
        """Which legs touched their wall."""
        return self.touch >= 0

    def side(self, d: int) -> np.ndarray:
        """Indices of the legs heading for wall `d` (+1 right, -1 left), in order."""
        return np.flatnonzero(self.direction == d)


def touch_rule(record: Record) -> TouchRule:
    """The touch rule of the configuration that made `record`."""
    t = record.meta.get("config", {}).get("touches", {})
    default = TouchRule()
    return TouchRule(
        int(t.get("separation_ticks", default.separation_ticks)),
        float(t.get("separation_s", default.separation_s)),
    )


def approaches(record: Record) -> Approaches:
    """The legs of `record` with their approach peaks, touches and warnings (module doc)."""
    c = record.columns
    pos = c["shoulder_ticks"].astype(float)
    n = len(pos)
    ext, dirs, start, end = leg_spans(pos, HYSTERESIS_TICKS)
    log = EventLog.from_columns(c, touch_rule(record))
    t = c["t_s"]
    touch_ticks = np.searchsorted(t, np.asarray(log.touch_times_s, dtype=float)).astype(np.int64)
    tok = rising_edges(c["token"])
    tok = tok[c["token_source"][tok] == "prediction"]
    m = len(ext)
    touch = np.full(m, -1, dtype=np.int64)
    for k, side in zip(touch_ticks.tolist(), log.touch_sides, strict=True):
        d = SIDES.get(side)
        same = np.flatnonzero(dirs == d) if d is not None else np.arange(m)
        if same.size == 0:
            continue
        inside = same[(start[same] <= k) & (k < end[same])]
        leg = int(inside[0]) if inside.size else int(same[np.argmin(np.abs(ext[same] - k))])
        if touch[leg] < 0:
            touch[leg] = k
    norm = c["shoulder_pos_norm"]
    sig, vis = c["pred_signal"], c["pred_visited"]
    peak_s = np.full(m, np.nan)
    peak_v = np.full(m, np.nan)
    peak_at = np.full(m, -1, dtype=np.int64)
    warned = np.zeros(m, dtype=bool)
    for k in range(m):
        a = int(start[k])
        b = int(touch[k]) if touch[k] >= 0 else int(ext[k]) + 1  # up to the touch or the stop
        b = max(min(b, n), a)
        toward = np.flatnonzero((norm[a:b] - 0.5) * dirs[k] > 0)
        if toward.size:
            idx = a + toward
            j = int(np.argmax(sig[idx]))
            peak_s[k], peak_at[k] = float(sig[idx][j]), int(idx[j])
            peak_v[k] = float(np.max(vis[idx]))
        warned[k] = bool(np.any((tok >= a) & (tok < b)))
    return Approaches(
        start=start, stop=ext, direction=dirs, stop_ticks=pos[ext].astype(np.int64),
        motion=c["motion"][ext] if m else np.zeros(0, dtype=np.int64),
        peak_signal=peak_s, peak_signal_tick=peak_at, peak_visited=peak_v, touch=touch,
        warned=warned, touch_ticks=touch_ticks,
        touch_motions=np.asarray(log.touch_motions, dtype=np.int64),
        touch_sides=tuple(log.touch_sides), token_ticks=tok,
    )  # fmt: skip


def stretches(ap: Approaches) -> list[tuple[int, np.ndarray]]:
    """(wall, leg indices) of every stretch: a run of >= 3 consecutive approaches to one wall
    from the first approach after a touch of it, untouched except possibly the last."""
    out: list[tuple[int, np.ndarray]] = []
    for d in (1, -1):
        legs = ap.side(d)
        touched = ap.touched[legs]
        hits = np.flatnonzero(touched)
        if not hits.size:
            continue
        for h0, h1 in zip(hits, [*hits[1:], len(legs) - 1], strict=True):
            run = legs[h0 + 1 : h1 + 1]  # after the touch, through the next touch (or the end)
            if len(run) >= 3:
                out.append((d, run))
    return out


def _ratio(last: float, first: float) -> float:
    """last / first of two approach peaks; NaN when the first is not positive."""
    if not (first > 0.0) or math.isnan(last):
        return math.nan
    return last / first


def _share(mask: np.ndarray) -> float:
    """The fraction of `mask` that is true (a count over a size: exact in any order)."""
    return float(np.count_nonzero(mask)) / mask.size


def _fraction(flags: list[bool]) -> float:
    return float(np.count_nonzero(flags)) / len(flags) if flags else math.nan


def measure(record: Record, warmup_motions: int) -> dict[str, float]:
    """Every measure of claims.toml (and the descriptive ones) for one record."""
    ap = approaches(record)
    w = warmup_motions
    tm, sides = ap.touch_motions, ap.touch_sides
    walls = np.array([s in SIDES for s in sides], dtype=bool)
    out: dict[str, float] = {
        "touches": float(len(tm)),
        "warmup_touches": float(np.count_nonzero(tm < w)),
        "late_touches": float(np.count_nonzero(tm >= w)),
        "warmup_touches_per_side": float(np.count_nonzero((tm < w) & walls)) / 2.0,
        # every touch of a wall but its first ("no contacts after an initial one per side")
        "touches_after_first_per_side": float(
            sum(max(sides.count(s) - 1, 0) for s in SIDES)  # exact: integer counts
        ),
    }
    late = ap.motion >= w
    runs = stretches(ap)
    sig = [_ratio(ap.peak_signal[r[-1]], ap.peak_signal[r[0]]) for _, r in runs]
    vis = [_ratio(ap.peak_visited[r[-1]], ap.peak_visited[r[0]]) for _, r in runs]
    both = [(s, v) for s, v in zip(sig, vis, strict=True) if not (math.isnan(s) or math.isnan(v))]
    out["approach_decay_signal"] = float(np.median([s for s, _ in both])) if both else math.nan
    out["approach_decay_visited"] = float(np.median([v for _, v in both])) if both else math.nan
    out["decay_signal_minus_visited"] = out["approach_decay_signal"] - out["approach_decay_visited"]
    out["stretches"] = float(len(both))

    unwarned, spikes, retracts, creeps = [], [], [], []
    spread = []
    for d in (1, -1):
        legs = ap.side(d)
        for i, leg in enumerate(legs):
            if not (ap.touched[leg] and late[leg]):
                continue
            unwarned.append(not ap.warned[leg])
            if i + 1 < len(legs):
                nxt = legs[i + 1]
                if not (math.isnan(ap.peak_signal[nxt]) or math.isnan(ap.peak_signal[leg])):
                    spikes.append(bool(ap.peak_signal[nxt] > ap.peak_signal[leg]))
                if i > 0 and not ap.touched[legs[i - 1]] and not ap.touched[nxt]:
                    moved = ap.stop_ticks[nxt] - ap.stop_ticks[legs[i - 1]]
                    retracts.append(bool(d * moved < 0))
        free = legs[late[legs] & ~ap.touched[legs]]
        if free.size >= 2:
            spread.append(fixed_std(ap.stop_ticks[free], ddof=1))
    for d, run in runs:
        free = run[~ap.touched[run]]
        if ap.motion[run[0]] >= w and free.size >= 2:
            creeps.append(bool(d * (ap.stop_ticks[free[-1]] - ap.stop_ticks[free[0]]) > 0))
    out["unwarned_fraction"] = _fraction(unwarned)
    out["spike_fraction"] = _fraction(spikes)
    out["retract_fraction"] = _fraction(retracts)
    out["creep_fraction"] = _fraction(creeps)
    out["stop_spread_ticks"] = fixed_mean(spread) if len(spread) == 2 else math.nan
    travel = _token_travel(record, ap)
    out.update(_late_approaches(ap, late, travel))
    out.update(_descriptive(record, ap, travel))
    return out


def _late_approaches(ap: Approaches, late: np.ndarray, travel: np.ndarray) -> dict[str, float]:
    """Of the legs after the warm-up: the share whose stop lies within one position bin of
    the median late stop of its wall, the share warned by a prediction token, and of the warned
    ones the share that travelled a bin or more past the token's position (`travel`: per leg,
    from `_token_travel`)."""
    steady = []
    for d in (1, -1):
        legs = ap.side(d)
        legs = legs[late[legs]]
        if legs.size:
            stops = ap.stop_ticks[legs].astype(float)
            steady.extend((np.abs(stops - float(np.median(stops))) <= HYSTERESIS_TICKS).tolist())
    legs = np.flatnonzero(late)
    travel = travel[legs]
    warned = travel[~np.isnan(travel)]
    return {
        "steady_stop_fraction": _fraction(steady),
        "warned_fraction": _share(ap.warned[legs]) if legs.size else math.nan,
        "past_token_fraction": _share(warned >= HYSTERESIS_TICKS) if warned.size else math.nan,
    }


def _descriptive(record: Record, ap: Approaches, travel: np.ndarray) -> dict[str, float]:
    """Tokens, spurious tokens, leg durations and pauses: the report's motion statistics
    (`travel`: per leg, from `_token_travel`)."""
    c = record.columns
    t = c["t_s"]
    s = record.summary or {}
    motions = max(int(s.get("motions", 0)), 1)
    tok = ap.token_ticks
    # A spurious token: fired in the half of the workspace the arm was leaving.
    spurious = int(np.count_nonzero(_leaving_half(record, ap, tok)))
    durations = np.diff(t[ap.stop]) if len(ap.stop) > 1 else np.zeros(0)
    pauses, slowings = pause_flags(record, ap.start, ap.stop, HYSTERESIS_TICKS)
    out = {
        "prediction_tokens": float(len(tok)),
        "spurious_tokens": float(spurious),
        "tokens_per_motion": float(len(tok)) / motions,
        "sim_time_s": float(s.get("sim_time_s", t[-1] - t[0] if len(t) else 0.0)),
        "leg_duration_s": float(np.median(durations)) if durations.size else math.nan,
        "leg_duration_cv": (
            fixed_std(durations) / fixed_mean(durations) if durations.size > 1 else math.nan
        ),
        "pause_fraction": _fraction(pauses),
        "pause_or_slow_fraction": _fraction([w for w in slowings if w is not None]),
        "overshoot_ticks": _overshoot(travel),
    }
    out.update(_contact_learning(record, ap))
    out.update(_cues(record, ap))
    return out


def _leg_of(ap: Approaches, ticks: np.ndarray) -> np.ndarray:
    """The leg holding each tick (-1 before the first)."""
    return np.searchsorted(ap.start, ticks, side="right") - 1


def _leaving_half(record: Record, ap: Approaches, ticks: np.ndarray) -> np.ndarray:
    return leaving_half(record, ap.start, ap.direction, ticks)


def _token_travel(record: Record, ap: Approaches) -> np.ndarray:
    """Per leg, the travel (ticks) from its first prediction token on the approach (in the half
    it heads for) to its stop; NaN for a leg without one."""
    pos = record.columns["shoulder_ticks"]
    out = np.full(len(ap.stop), np.nan)
    tt = ap.token_ticks
    heading = tt[~_leaving_half(record, ap, tt)]  # tick by tick, so once for them all
    for k in range(len(ap.stop)):
        toks = heading[(heading >= ap.start[k]) & (heading <= ap.stop[k])]
        if toks.size:
            out[k] = float(ap.direction[k] * (pos[ap.stop[k]] - pos[toks[0]]))
    return out


def _overshoot(travel: np.ndarray) -> float:
    """Median over legs of the travel (ticks) from the first prediction token on the approach to
    the stop (`travel`, from `_token_travel`): how far the arm goes after the token that turned
    it."""
    travel = travel[~np.isnan(travel)]
    return float(np.median(travel)) if travel.size else math.nan


def _contact_learning(record: Record, ap: Approaches) -> dict[str, float]:
    """Of the ticks that read contact, the fractions on which the GVF of the approach direction
    learned, the other direction's, or neither (by the record's direction rule: GTD's rho)."""
    c = record.columns
    ticks = np.flatnonzero(c["contact"])
    leg = _leg_of(ap, ticks)
    ok = (leg >= 0) & (leg < len(ap.direction))
    if not ok.any():
        nan = math.nan
        return {"contact_learn_approach": nan, "contact_learn_other": nan,
                "contact_learn_neither": nan}  # fmt: skip
    learning = record_direction_rule(record).series(c["shoulder_speed_units"])[ticks[ok]]
    d = ap.direction[leg[ok]]
    return {
        "contact_learn_approach": _share(learning == d),
        "contact_learn_other": _share(learning == -d),
        "contact_learn_neither": _share(learning == 0),
    }


def _cues(record: Record, ap: Approaches) -> dict[str, float]:
    """For an operator that logs the token behind each reversal (the human model): the median
    time from that token to the reversal's start, and the fractions of reversals caused by a
    token fired in the half the arm was leaving, and by a contact token."""
    starts, at = cue_reversals(record)
    if not starts.size:
        nan = math.nan
        return {"cue_latency_s": nan, "spurious_cue_fraction": nan, "contact_cue_fraction": nan}
    return {
        "cue_latency_s": float(np.median(cue_latencies_s(record, starts, at))),
        "spurious_cue_fraction": _share(_leaving_half(record, ap, at)),
        "contact_cue_fraction": _share(record.columns["token_source"][at] == "contact"),
    }


def memory_meta(cfg: Config) -> dict[str, Any]:
    """The meta a record kept in memory needs for :func:`measure` (its configuration)."""
    from pavsig_sim.core.config import to_dict

    return {"config": to_dict(cfg), "seed": cfg.seed}
