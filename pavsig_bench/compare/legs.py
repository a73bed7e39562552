"""Per-leg metrics of one record: the unit of comparison between runs.

Two runs never share ticks: the simulator, the physical arm and an imported log tick at
different rates and run for different lengths. What they share are *legs*, the side-to-side
sweeps of the shoulder. A leg ends at a reversal, found from the shoulder position alone with a
hysteresis of `hysteresis_ticks` (a reversal counts once the shoulder has come back that far
from its extreme), so that encoder noise, pauses and a positions-only log all give the same
legs. Every metric is then one value per leg, in SI or servo units, and two runs are compared
as distributions of those values.

Per leg (direction +1 = rightward sweep ending at a right-hand extreme):

- ``extreme_ticks``: the shoulder position where the sweep stopped (paper Figs 3 and 4);
- ``contact``: 1 if a contact began during the leg;
- ``overshoot_ticks``: from the position at the leg's first token to the extreme, in the
  direction of motion (NaN without a token);
- ``latency_s``: from that token to the reversal (the last tick at the extreme);
- ``dwell_s``: time spent at the extreme (arrival to departure, within `stop_tol_ticks`),
  which gear play and pauses lengthen;
- ``speed_units``: median |shoulder speed| on the way out, over the ticks the record's direction
  rule counts as moving (:meth:`pavsig_sim.core.rules.DirectionOfMotion.moving`);
- ``pred_signal`` / ``pred_visited``: the predictions at the arrival tick (pre-update);
- ``false_tokens``: prediction-token onsets more than `false_margin_ticks` short of the wall
  on that side (the wall estimated from contact positions; NaN while unknown);
- ``period_s``: the median control period over the leg.

The operator's terms (what a person's record can be matched on, with or without the plant's):

- ``leg_duration_s``: time from the previous leg's extreme to this one's (NaN for the first);
- ``leg_spread``: the same leg durations, which compare judges by their spread alone
  (:func:`pavsig_bench.compare.distance.spread_distance`);
- ``stop_spread_ticks``: |extreme - the median extreme on that side|: the spread of the stops,
  apart from where they lie;
- ``pause``: 1 if the approach holds a pause or a slowing (:func:`pause_flags`), a slowing
  counted down to `stop_tol_ticks` short of the extreme (the reproduction's
  ``pause_or_slow_fraction`` stops one bin short);
- ``cue_latency_s``: from the token that caused the reversal ending this leg to the start of
  that reversal (operators that log their cue tokens: the human model);
- ``wrong_wall_cue``: 1 if that token fired in the half of the workspace the arm was leaving,
  a warning of the wall just left (:func:`leaving_half`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pavsig_sim.core.config import SignallingConfig
from pavsig_sim.core.records import Record
from pavsig_sim.core.rules import DirectionOfMotion, rising_edges

# Metric name -> (unit, one-line meaning); the order is the table's order.
METRICS: dict[str, tuple[str, str]] = {
    "extreme_ticks": ("tick", "shoulder position at the motion stop"),
    "contact": ("per leg", "a contact began in the leg"),
    "overshoot_ticks": ("tick", "token position to the reversal extreme"),
    "latency_s": ("s", "token to reversal"),
    "dwell_s": ("s", "time at the extreme before reversing"),
    "speed_units": ("0.114 rpm", "median |shoulder speed| while moving"),
    "pred_signal": ("", "signalling prediction at the stop"),
    "pred_visited": ("", "visited-state prediction at the stop"),
    "false_tokens": ("per leg", "prediction tokens far short of the wall"),
    "period_s": ("s", "median control period"),
    "leg_duration_s": ("s", "extreme to extreme"),
    "leg_spread": ("s", "extreme to extreme, compared by its sd"),
    "stop_spread_ticks": ("tick", "|extreme - median extreme that side|"),
    "pause": ("per leg", "a pause or slowing on the approach"),
    "cue_latency_s": ("s", "causing token to reversal start"),
    "wrong_wall_cue": ("per leg", "reversal cued by a warning of the wall just left"),
}
# Record columns a metric needs; an imported record that lacks one skips the metric.
NEEDS: dict[str, tuple[str, ...]] = {
    "contact": ("contact",),
    "overshoot_ticks": ("token",),
    "latency_s": ("token",),
    "speed_units": ("shoulder_speed_units",),
    "pred_signal": ("pred_signal",),
    "pred_visited": ("pred_visited",),
    "false_tokens": ("token", "token_source", "contact"),
    "pause": ("shoulder_speed_units",),
    "cue_latency_s": ("operator_state",),
    "wrong_wall_cue": ("operator_state", "shoulder_pos_norm"),
}

DEFAULT_HYSTERESIS_TICKS = (
    64  # one shoulder-position bin (2045 ticks / 32): the learner's resolution
)
PAUSE_MIN_S = 0.1  # a kinematic pause: at least this long nearly still...
SLOW_FRACTION = 0.7  # ... and a slowing: at least that long below this share of the leg's speed
DEFAULT_STOP_TOL_TICKS = 3  # a few ticks of encoder noise around the extreme
DEFAULT_FALSE_MARGIN_TICKS = 384  # 6 shoulder-position bins of 32 over 1028..3073


@dataclass
class LegTable:
    """One row per completed leg of a record; `values[name]` is an array over legs."""

    direction: np.ndarray
    motion: np.ndarray
    start: np.ndarray  # tick index where the leg begins
    arrive: np.ndarray  # first tick within stop_tol of the extreme
    depart: np.ndarray  # last tick within stop_tol of the extreme (the reversal)
    values: dict[str, np.ndarray]
    available: frozenset[str]  # metrics this record can give
    contact_onsets: np.ndarray  # tick indices
    contact_motions: list[int] = field(default_factory=list)
    contact_positions: dict[int, np.ndarray] = field(default_factory=dict)  # direction -> ticks

    def __len__(self) -> int:
        return len(self.direction)

    def select(self, mask: np.ndarray) -> dict[str, np.ndarray]:
        """The metric values of the legs where `mask` holds."""
        return {k: v[mask] for k, v in self.values.items()}


def available_columns(record: Record) -> frozenset[str]:
    """Columns that hold real data: all, unless an importer marked some as absent."""
    imported = record.meta.get("import")
    if isinstance(imported, dict) and "available_columns" in imported:
        return frozenset(imported["available_columns"])
    return frozenset(record.columns)


def reversals(pos: np.ndarray, hysteresis_ticks: float) -> list[tuple[int, int]]:
    """(tick index of the extreme, direction) of each completed sweep, in order.

    A zig-zag detector: the running extreme in the current direction is confirmed as a
    reversal once the position retreats `hysteresis_ticks` from it. The first direction is the
    first departure from the starting position by that much.
    """
    p = pos.tolist()
    out: list[tuple[int, int]] = []
    if not p:
        return out
    d, ext = 0, 0
    start = p[0]
    for i, x in enumerate(p):
        if d == 0:
            if x - start >= hysteresis_ticks:
                d = 1
                ext = int(np.argmax(pos[: i + 1]))
            elif start - x >= hysteresis_ticks:
                d = -1
                ext = int(np.argmin(pos[: i + 1]))
            continue
        if d > 0:
            if x > p[ext]:
                ext = i
            elif p[ext] - x >= hysteresis_ticks:
                out.append((ext, 1))
                d, ext = -1, i
        else:
            if x < p[ext]:
                ext = i
            elif x - p[ext] >= hysteresis_ticks:
                out.append((ext, -1))
                d, ext = 1, i
    return out


def leg_spans(
    pos: np.ndarray, hysteresis_ticks: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(extreme tick, direction, start, end) of each completed leg of a shoulder-position
    series (ticks), from :func:`reversals`. Leg k covers ticks [start_k, end_k): from the
    previous reversal's confirmation (where the detector knew the sweep had turned) to its
    own, so events a tick after the extreme (a contact read late, encoder noise at the wall)
    still belong to the leg that caused them."""
    pos = np.asarray(pos, dtype=float)
    n = len(pos)
    revs = reversals(pos, hysteresis_ticks)
    m = len(revs)
    ext_idx = np.array([e for e, _ in revs], dtype=np.int64)
    dirs = np.array([d for _, d in revs], dtype=np.int64)
    confirm = np.empty(m, dtype=np.int64)
    for k, (e, d) in enumerate(revs):
        nxt = revs[k + 1][0] if k + 1 < m else n
        seg = pos[e:nxt]
        back = np.flatnonzero(d * (pos[e] - seg) >= hysteresis_ticks)
        confirm[k] = e + (int(back[0]) if back.size else len(seg) - 1)
    start = np.concatenate([[0], confirm[:-1]]) if m else np.zeros(0, dtype=np.int64)
    end = confirm + 1 if m else np.zeros(0, dtype=np.int64)
    return ext_idx, dirs, start.astype(np.int64), end


def record_direction_rule(record: Record) -> DirectionOfMotion:
    """The direction rule of the configuration that made `record` (defaults where absent)."""
    sig = record.meta.get("config", {}).get("signalling", {})
    default = SignallingConfig()
    return DirectionOfMotion(
        int(sig.get("still_speed_units", default.still_speed_units)),
        rule=str(sig.get("direction_rule", default.direction_rule)),
    )


def still_units(record: Record) -> int:
    """The speed (units) at or below which the arm counts as still (signalling's dead band)."""
    sig = record.meta.get("config", {}).get("signalling", {})
    return int(sig.get("still_speed_units", SignallingConfig().still_speed_units))


def longest_run_s(t: np.ndarray, flag: np.ndarray) -> float:
    """The longest stretch of time (s) over which `flag` holds on consecutive ticks."""
    if not flag.any():
        return 0.0
    f = np.concatenate([[False], flag, [False]])
    edges = np.flatnonzero(np.diff(f.astype(np.int8)))
    best = 0.0
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        best = max(best, float(t[b - 1] - t[a]))
    return best


def pause_flags(
    record: Record,
    start: np.ndarray,
    stop: np.ndarray,
    bin_ticks: float,
    *,
    slow_margin_ticks: float | None = None,
) -> tuple[list[bool], list[bool | None]]:
    """Per leg (start to the extreme at `stop`): whether the approach holds a pause, at least
    PAUSE_MIN_S nearly still (|speed| <= the still band) more than `bin_ticks` short of the
    extreme (a stop at the wall or at the reversal itself is not a pause before the extreme);
    and, for the legs that move at all, a slowing or pause: as long below SLOW_FRACTION of
    the leg's median moving speed, more than `slow_margin_ticks` short of the extreme (default
    `bin_ticks`) and one bin past where the leg began (not the acceleration out of the last
    reversal; None for a leg that never moves)."""
    c = record.columns
    t = c["t_s"]
    still = still_units(record)
    margin = bin_ticks if slow_margin_ticks is None else slow_margin_ticks
    pauses: list[bool] = []
    slowings: list[bool | None] = []
    for k in range(len(stop)):
        a, e = int(start[k]), int(stop[k])
        pos = c["shoulder_ticks"][a:e]
        to_stop = np.abs(pos - c["shoulder_ticks"][e])
        far = to_stop > bin_ticks
        speed = np.abs(c["shoulder_speed_units"][a:e])
        pauses.append(longest_run_s(t[a:e], (speed <= still) & far) >= PAUSE_MIN_S)
        moving = speed[speed > still]
        if moving.size and e > a:
            cruise = float(np.median(moving))
            past = np.abs(pos - pos[0]) > bin_ticks
            low = (speed <= SLOW_FRACTION * cruise) & (to_stop > margin) & past
            slowings.append(longest_run_s(t[a:e], low) >= PAUSE_MIN_S)
        else:
            slowings.append(None)
    return pauses, slowings


def leaving_half(
    record: Record, start: np.ndarray, direction: np.ndarray, ticks: np.ndarray
) -> np.ndarray:
    """Which `ticks` lie in the half of the workspace the arm is leaving (the leg holding the
    tick, by its `start`, heads for the far wall): a token there warns of a wall the arm has
    just turned from."""
    leg = np.searchsorted(start, ticks, side="right") - 1
    ok = (leg >= 0) & (leg < len(direction))
    d = np.zeros(len(ticks), dtype=np.int64)
    d[ok] = direction[leg[ok]]
    leaving: np.ndarray = ok & ((record.columns["shoulder_pos_norm"][ticks] - 0.5) * d < 0)
    return leaving


def cue_reversals(record: Record) -> tuple[np.ndarray, np.ndarray]:
    """(tick index where each reversal starts, tick index of the token that caused it), for an
    operator that logs its cue tokens (the summary's `operator_cue_token_times_s`); empty
    arrays for one that does not."""
    c = record.columns
    tokens = (record.summary or {}).get("operator_cue_token_times_s")
    if not tokens or "operator_state" not in c:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    starts = rising_edges(c["operator_state"] == "reversing")
    n = min(len(starts), len(tokens))
    at = np.searchsorted(c["t_s"], np.asarray(tokens[:n], dtype=float))
    return starts[:n], np.minimum(at, len(c["t_s"]) - 1)


def cue_latencies_s(record: Record, starts: np.ndarray, tokens: np.ndarray) -> np.ndarray:
    """Time (s) from each causing token to its reversal's start (:func:`cue_reversals`): the
    token's own time as logged, not its tick's."""
    t = record.columns["t_s"]
    logged = np.asarray((record.summary or {})["operator_cue_token_times_s"][: len(starts)])
    return t[starts] - logged.astype(float) if len(starts) else np.zeros(0)


def leg_table(
    record: Record,
    *,
    hysteresis_ticks: float = DEFAULT_HYSTERESIS_TICKS,
    stop_tol_ticks: float = DEFAULT_STOP_TOL_TICKS,
    direction_rule: DirectionOfMotion | None = None,
    false_margin_ticks: float = DEFAULT_FALSE_MARGIN_TICKS,
    walls: dict[int, float] | None = None,
) -> LegTable:
    """Per-leg metrics of `record` (see the module doc). `walls` maps direction to the
    shoulder ticks of contact on that side (default: this record's median contact position)."""
    c = record.columns
    pos = c["shoulder_ticks"].astype(float)
    t = c["t_s"]
    n = len(pos)
    have = available_columns(record)
    ext_idx, dirs, start, end = leg_spans(pos, hysteresis_ticks)
    m = len(ext_idx)
    contact = c["contact"] if "contact" in have else np.zeros(n, dtype=np.int64)
    cont_on = rising_edges(contact)
    tok_on = rising_edges(c["token"]) if "token" in have else np.zeros(0, dtype=np.int64)
    tok_src = c["token_source"] if "token_source" in have else np.full(n, "", dtype=object)
    speed = np.abs(c["shoulder_speed_units"]).astype(float)
    # "Moving" as the signaller's direction rule has it (the record's own, by default).
    rule = direction_rule or record_direction_rule(record)
    is_moving = rule.moving(c["shoulder_speed_units"])

    # Walls: where contacts begin, per side (side = direction of the leg holding the onset).
    leg_of_contact = np.searchsorted(end, cont_on, side="right") if m else np.zeros(0, int)
    contact_positions: dict[int, np.ndarray] = {}
    for d in (1, -1):
        sel = [i for i, k in zip(cont_on, leg_of_contact, strict=True) if k < m and dirs[k] == d]
        contact_positions[d] = pos[np.asarray(sel, dtype=np.int64)]
    if walls is None:
        walls = {d: float(np.median(v)) for d, v in contact_positions.items() if v.size}

    names = list(METRICS)
    vals = {k: np.full(m, np.nan) for k in names}
    arrive = np.zeros(m, dtype=np.int64)
    depart = np.zeros(m, dtype=np.int64)
    period = np.diff(t)
    for k in range(m):
        a, b, e, d = int(start[k]), int(end[k]), int(ext_idx[k]), int(dirs[k])
        near = np.flatnonzero(d * (pos[a : e + 1] - pos[e]) >= -stop_tol_ticks)
        arr = a + int(near[0])
        # The departure: the last tick before the shoulder leaves the extreme's neighbourhood.
        gone = np.flatnonzero(d * (pos[e] - pos[e:b]) > stop_tol_ticks)
        dep = e + int(gone[0]) - 1 if gone.size else b - 1
        arrive[k], depart[k] = arr, dep
        vals["extreme_ticks"][k] = pos[e]
        vals["contact"][k] = float(np.any((cont_on >= a) & (cont_on < b)))
        toks = tok_on[(tok_on >= a) & (tok_on <= dep)]
        if toks.size:
            ti = int(toks[0])
            vals["overshoot_ticks"][k] = d * (pos[e] - pos[ti])
            vals["latency_s"][k] = t[dep] - t[ti]
        vals["dwell_s"][k] = t[dep] - t[arr]
        out_sp = speed[a:arr]
        moving = out_sp[is_moving[a:arr]]
        if moving.size:
            vals["speed_units"][k] = float(np.median(moving))
        vals["pred_signal"][k] = c["pred_signal"][arr]
        vals["pred_visited"][k] = c["pred_visited"][arr]
        if d in walls:
            ptoks = tok_on[(tok_on >= a) & (tok_on < b)]
            ptoks = ptoks[tok_src[ptoks] == "prediction"]
            vals["false_tokens"][k] = float(
                np.sum(d * (walls[d] - pos[ptoks]) > false_margin_ticks)
            )
        if b - a > 1:
            vals["period_s"][k] = float(np.median(period[a : b - 1]))

    _operator_values(record, vals, ext_idx, dirs, start, hysteresis_ticks, stop_tol_ticks)
    avail = frozenset(name for name in names if all(col in have for col in NEEDS.get(name, ())))
    for name in names:
        if name not in avail:
            vals[name][:] = np.nan
    motion = c["motion"][ext_idx] if m else np.zeros(0, dtype=np.int64)
    return LegTable(
        direction=dirs,
        motion=motion,
        start=start,
        arrive=arrive,
        depart=depart,
        values=vals,
        available=avail,
        contact_onsets=cont_on,
        contact_motions=[int(x) for x in c["motion"][cont_on]],
        contact_positions=contact_positions,
    )


def _operator_values(
    record: Record,
    vals: dict[str, np.ndarray],
    ext: np.ndarray,
    dirs: np.ndarray,
    start: np.ndarray,
    bin_ticks: float,
    stop_tol_ticks: float,
) -> None:
    """Fill the operator's per-leg terms (module doc) into `vals`. A slowing counts down to
    `stop_tol_ticks` short of the extreme (where the leg is at its stop), not one bin as in
    the reproduction's measure: most of a person's pauses begin within a bin of the extreme."""
    t, pos = record.columns["t_s"], record.columns["shoulder_ticks"].astype(float)
    m = len(ext)
    if m > 1:
        vals["leg_duration_s"][1:] = np.diff(t[ext])
    vals["leg_spread"][:] = vals["leg_duration_s"]
    for d in (1, -1):
        side = np.flatnonzero(dirs == d)
        if side.size:
            vals["stop_spread_ticks"][side] = np.abs(pos[ext[side]] - np.median(pos[ext[side]]))
    pauses, slowings = pause_flags(record, start, ext, bin_ticks, slow_margin_ticks=stop_tol_ticks)
    vals["pause"][:] = [float(p or bool(w)) for p, w in zip(pauses, slowings, strict=True)]
    starts, tokens = cue_reversals(record)
    if starts.size and m:
        lat = cue_latencies_s(record, starts, tokens)
        wrong = leaving_half(record, start, dirs, tokens)
        # The leg a reversal ends: the first whose extreme is at or after the reversal's start.
        leg = np.searchsorted(ext, starts, side="left")
        for j in np.flatnonzero(leg < m):
            vals["cue_latency_s"][leg[j]] = lat[j]
            vals["wrong_wall_cue"][leg[j]] = float(wrong[j])


def record_summary(table: LegTable) -> dict[str, Any]:
    """Counts per record: legs, contacts and their motions, per direction."""
    out: dict[str, Any] = {
        "legs": len(table),
        "contacts": int(table.contact_onsets.size),
        "contact_motions": table.contact_motions,
    }
    for d, name in ((1, "right"), (-1, "left")):
        sel = table.direction == d
        out[f"{name}_legs"] = int(sel.sum())
        out[f"{name}_contact_legs"] = int(np.nansum(table.values["contact"][sel]))
    return out
