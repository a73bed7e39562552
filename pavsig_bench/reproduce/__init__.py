"""`pavsig reproduce`: the paper's protocol in simulation, and a report claim by claim.

Conditions (Parker, Dawson & Pilarski 2022, Methods): automotion with TD(0), TD(0.9), GTD(0.9),
and TD(0.9) with look-ahead 1 and 2, 5 trials each; the human model with TD(0.9), look-ahead 2
and look-ahead 4, 3 trials each. Trial i of every condition uses seed `base_seed + i` (common
random numbers across conditions). The trials run through the sweep engine
(:func:`protocol` is a sweep of one named point per condition), so any of its executors can
run them, local processes or a Dask cluster. Each trial's record is kept under
``OUT/records/<condition>/seed-<n>/`` next to the sweep's ``summary.csv``; a re-run skips the
trials that finished, so an interrupted reproduction resumes.

Every claim of DESIGN §6 is measured on the records, with means and 95 % t intervals over trials,
and judged *holds* / *does not hold* by the rule written next to it in REPORT.md. The rules are
fixed in advance here; nothing is tuned to make a claim hold.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pavsig_bench.analysis import legs
from pavsig_bench.sweep.executors import Executor
from pavsig_bench.sweep.grid import CONDITION, Point, PointList
from pavsig_bench.sweep.plan import Sweep
from pavsig_bench.sweep.runner import SweepOutcome, run_sweep
from pavsig_bench.sweep.stats import mean_interval
from pavsig_bench.sweep.store import read_summary, record_path
from pavsig_sim.core.config import Config, with_values
from pavsig_sim.core.records import Record, read_record

WARMUP_MOTIONS = 5  # "contacts after the first 5 motions": learning the boundaries first
REPORT = "REPORT.md"


@dataclass(frozen=True)
class Condition:
    """One arm of the protocol: a label as in the paper and the config leaves it sets."""

    name: str
    label: str
    values: dict[str, Any]
    trials: int


def conditions(quick: bool = False) -> list[Condition]:
    """The paper's conditions; `quick` runs fewer trials and motions."""
    n_auto, n_human = (2, 2) if quick else (5, 3)
    auto = {"operator.kind": "automotion", "learner.kind": "td", "learner.lam": 0.9}
    human = {"operator.kind": "human", "learner.kind": "td", "learner.lam": 0.9}
    return [
        Condition("auto-td0", "TD(0)", {**auto, "learner.lam": 0.0}, n_auto),
        Condition("auto-td09", "TD(0.9)", auto, n_auto),
        Condition("auto-gtd", "GTD(0.9)", {**auto, "learner.kind": "gtd"}, n_auto),
        Condition("auto-la1", "LA1 TD(0.9)", {**auto, "learner.lookahead": 1}, n_auto),
        Condition("auto-la2", "LA2 TD(0.9)", {**auto, "learner.lookahead": 2}, n_auto),
        Condition("human-td09", "human TD(0.9)", human, n_human),
        Condition("human-la2", "human LA2 TD(0.9)", {**human, "learner.lookahead": 2}, n_human),
        Condition("human-la4", "human LA4 TD(0.9)", {**human, "learner.lookahead": 4}, n_human),
    ]


def protocol(base: Config, quick: bool = False, base_seed: int = 0) -> Sweep:
    """The protocol as a sweep: one named point per condition, with that condition's seeds
    ``base_seed, base_seed + 1, ...``; `quick` caps every trial at 30 motions. The sweep
    engine runs it (any executor), keeps each record under ``records/<condition>/seed-<n>/``
    and resumes an interrupted run."""
    base = with_values(base, {"seed": base_seed})
    motions = {"trial.motions": min(base.trial.motions, 30)} if quick else {}
    points = tuple(
        Point(
            {CONDITION: c.name},
            {**c.values, **motions},
            name=c.name,
            seeds=tuple(range(base_seed, base_seed + c.trials)),
        )
        for c in conditions(quick)
    )
    return Sweep(base, PointList((CONDITION,), points), seeds=1)


# ----------------------------------------------------------------------------- measures


@dataclass
class TrialMeasures:
    """What the claims look at in one trial."""

    contacts: int
    contacts_after_warmup: int
    repeat_contacts: int  # contacts beyond the first one on each side
    first_contact_motions: list[int]
    sim_time_s: float
    # Median over stretches between contacts of the last/first peak prediction met on the
    # approach to the wall: < 1 means the prediction the arm meets there decays.
    peak_signal_ratio: float
    peak_visited_ratio: float
    stretches: int  # inter-contact stretches of >= 3 legs that the ratios come from
    creep_fraction: float  # stretches whose stops end closer to the wall than they began
    retract_fraction: float  # contacts followed by a same-side stop farther from the wall


@dataclass(frozen=True)
class _Leg:
    start: int  # first tick
    end: int  # one past the last tick
    stop_ticks: int  # extreme shoulder position reached
    stop_bin: int  # shoulder-position bin of that extreme
    direction: int  # +1 toward the right wall, -1 toward the left
    contact: bool  # touched the wall during the leg


def _side_legs(rec: Record) -> dict[int, list[_Leg]]:
    """Legs of at least 3 ticks, per direction of motion (+1 right, -1 left)."""
    c = rec.columns
    lg = legs(rec)
    bins = _bins(rec)
    ends = np.concatenate([lg.start[1:], [len(c["t_s"])]])
    out: dict[int, list[_Leg]] = {1: [], -1: []}
    for a, b, d, stop in zip(lg.start, ends, lg.direction, lg.stop, strict=True):
        if b - a >= 3:
            leg = _Leg(
                int(a),
                int(b),
                int(c["shoulder_ticks"][stop]),
                int(bins[stop]),
                int(d),
                bool(c["contact"][a:b].any()),
            )
            out[int(d)].append(leg)
    return out


def _bins(rec: Record) -> np.ndarray:
    n = int(rec.meta.get("config", {}).get("features", {}).get("position_bins", 32))
    return np.minimum((rec.columns["shoulder_pos_norm"] * n).astype(np.int64), n - 1)


def _approach_decay(rec: Record, stretch: list[_Leg], column: str) -> float | None:
    """How the prediction met on the way to a wall evolves over a stretch of legs between
    contacts: each leg's peak `column` value while it is in the half of the workspace toward
    its wall (which leaves out the back-off from the other wall), last over first (None for
    fewer than 3 legs). Below 1: the prediction the arm meets on its approach decays."""
    c = rec.columns
    half = 0.5
    peaks = []
    for leg in stretch:
        pos = c["shoulder_pos_norm"][leg.start : leg.end]
        toward = (pos - half) * leg.direction > 0
        if toward.any():
            peaks.append(float(c[column][leg.start : leg.end][toward].max()))
    if len(peaks) < 3:
        return None
    return peaks[-1] / max(peaks[0], 1e-9)


def measure(rec: Record) -> TrialMeasures:
    """The claim measures of one record."""
    s = rec.summary or {}
    motions = list(s.get("contact_motions", []))
    sides = list(s.get("contact_sides", []))
    seen: set[str] = set()
    repeat = 0
    firsts = []
    for m, side in zip(motions, sides, strict=True):
        if side in seen:
            repeat += 1
        else:
            seen.add(side)
            firsts.append(m)
    sig_ratios: list[float] = []
    vis_ratios: list[float] = []
    creeps: list[bool] = []
    retracts: list[bool] = []

    def close(stretch: list[_Leg], d: int) -> None:
        if len(stretch) < 3:
            return
        sig = _approach_decay(rec, stretch, "pred_signal")
        vis = _approach_decay(rec, stretch, "pred_visited")
        if sig is not None and vis is not None:
            sig_ratios.append(sig)
            vis_ratios.append(vis)
        creeps.append(d * (stretch[-1].stop_ticks - stretch[0].stop_ticks) > 0)

    for d, seq in _side_legs(rec).items():
        stretch: list[_Leg] = []
        for i, leg in enumerate(seq):
            if leg.contact:
                if i + 1 < len(seq):  # does the next same-side stop retract from the wall?
                    retracts.append(d * (seq[i + 1].stop_ticks - leg.stop_ticks) < 0)
                close(stretch, d)
                stretch = []
            else:
                stretch.append(leg)
        close(stretch, d)  # the stretch after the last contact counts too
    return TrialMeasures(
        contacts=int(s.get("contacts", 0)),
        contacts_after_warmup=sum(1 for m in motions if m >= WARMUP_MOTIONS),
        repeat_contacts=repeat,
        first_contact_motions=firsts,
        sim_time_s=float(s.get("sim_time_s", 0.0)),
        peak_signal_ratio=float(np.median(sig_ratios)) if sig_ratios else float("nan"),
        peak_visited_ratio=float(np.median(vis_ratios)) if vis_ratios else float("nan"),
        stretches=len(sig_ratios),
        creep_fraction=float(np.mean(creeps)) if creeps else float("nan"),
        retract_fraction=float(np.mean(retracts)) if retracts else float("nan"),
    )


# Counts and fractions get a percentile bootstrap over trials, which stays in their range; the
# ratios and times a Student t interval, cut at 0 (none of them can be negative).
COUNTS = ("contacts", "contacts_after_warmup", "repeat_contacts")
FRACTIONS = ("creep_fraction", "retract_fraction")
INTERVALS = (
    "95 % intervals over trials: percentile bootstrap for counts and fractions (within their "
    "range), Student t cut at 0 for ratios and times"
)


@dataclass(frozen=True)
class Interval:
    """A mean with its 95 % interval over `n` trials (the sweep's statistics)."""

    mean: float
    low: float
    high: float
    n: int

    def __str__(self) -> str:
        if self.n == 0:
            return "n/a"
        if self.n == 1:
            return f"{self.mean:.2f} (n=1)"
        return f"{self.mean:.2f} [{self.low:.2f}, {self.high:.2f}]"


def mean_ci(values: list[float], attr: str = "") -> Interval:
    """Mean and 95 % interval of `values` of the measure `attr` (see INTERVALS)."""
    if attr in COUNTS:
        stats = mean_interval(values, "bootstrap", (0.0, math.inf))
    elif attr in FRACTIONS:
        stats = mean_interval(values, "bootstrap", (0.0, 1.0))
    else:
        stats = mean_interval(values, "t", (0.0, math.inf))
    return Interval(*stats, len(values))


def _ci(ms: Iterable[TrialMeasures], attr: str) -> Interval:
    vals = [getattr(m, attr) for m in ms]
    return mean_ci([v for v in vals if not np.isnan(v)], attr)


# ----------------------------------------------------------------------------- claims


@dataclass
class Claim:
    """One row of REPORT.md."""

    claim: str
    rule: str
    measured: str
    holds: bool
    note: str = ""


@dataclass
class Results:
    """Measures per condition name, with labels."""

    by_condition: dict[str, list[TrialMeasures]] = field(default_factory=dict)
    labels: dict[str, str] = field(default_factory=dict)

    def ci(self, name: str, attr: str) -> Interval:
        return _ci(self.by_condition.get(name, []), attr)

    def has(self, *names: str) -> bool:
        return all(self.by_condition.get(n) for n in names)


def judge(r: Results) -> list[Claim]:
    """Each claim of DESIGN §6 against fixed rules (written in the report next to the figure)."""
    claims: list[Claim] = []
    after = "contacts_after_warmup"
    if r.has("auto-td0", "auto-td09", "auto-gtd"):
        td0, td9, gtd = (r.ci(n, after) for n in ("auto-td0", "auto-td09", "auto-gtd"))
        c0, c9, cg = (r.ci(n, "contacts") for n in ("auto-td0", "auto-td09", "auto-gtd"))
        claims.append(
            Claim(
                "TD(0) needs the most contacts and keeps making contact often",
                "mean contacts of TD(0) > those of TD(0.9) and of GTD, and TD(0) still touches "
                f"after motion {WARMUP_MOTIONS} (mean >= 2)",
                f"contacts: TD(0) {c0}, TD(0.9) {c9}, GTD {cg}; after motion {WARMUP_MOTIONS}: "
                f"TD(0) {td0}",
                c0.mean > c9.mean and c0.mean > cg.mean and td0.mean >= 2,
            )
        )
        claims.append(
            Claim(
                "GTD(λ) keeps making contact: less often than TD(0), more than TD(0.9)",
                f"mean contacts after motion {WARMUP_MOTIONS}: TD(0.9) < GTD < TD(0)",
                f"after motion {WARMUP_MOTIONS}: TD(0.9) {td9}, GTD {gtd}, TD(0) {td0}",
                td9.mean < gtd.mean < td0.mean,
                note="Here GTD(λ) touches less often than TD(0.9). The result hinges on how "
                "rho is set near stops: with the direction-of-motion threshold at the level of "
                "the speed read noise (signalling.still_speed_units=2), rho flips at every "
                "stop and GTD only matches TD(0.9) (17.6 vs 16.6 contacts after motion 5); "
                "with the default 3-sd threshold (6) each GVF keeps its direction's samples and "
                "GTD, with twice TD's step size (0.2), does better. The paper's explanation, "
                "fewer samples per GVF, suggests its direction signal was noisier than ours.",
            )
        )
        claims.append(
            Claim(
                "TD(0.9) learns quickly and makes contact much less often, but again and again",
                f"TD(0.9) after motion {WARMUP_MOTIONS}: mean >= 1 (recurring) and <= half "
                "of TD(0)",
                f"after motion {WARMUP_MOTIONS}: TD(0.9) {td9}, TD(0) {td0}",
                td9.mean >= 1 and td9.mean <= 0.5 * td0.mean,
            )
        )
    if r.has("auto-td09"):
        vis = r.ci("auto-td09", "peak_visited_ratio")
        creep = r.ci("auto-td09", "creep_fraction")
        retract = r.ci("auto-td09", "retract_fraction")
        claims.append(
            Claim(
                "TD(0.9) forgets: the peak prediction in the bins it keeps visiting decays between "
                "contacts",
                "mean over trials of the median ratio (last / first leg) of the peak prediction "
                "met on the approach to a wall, over stretches between contacts on that side, "
                "< 1 (it decays until the arm goes through)",
                f"ratio {vis} over trials",
                vis.n > 0 and vis.mean < 1.0,
            )
        )
        claims.append(
            Claim(
                "TD(0.9): after a contact the extremes retract; between contacts they creep "
                "outward",
                "fraction of contacts followed by a same-side stop farther from the wall > 0.5, "
                "and fraction of stretches whose stops end closer to the wall than they began "
                "> 0.5",
                f"retract {retract}, creep {creep}",
                retract.n > 0 and creep.n > 0 and retract.mean > 0.5 and creep.mean > 0.5,
            )
        )
    if r.has("auto-la2"):
        rep = r.ci("auto-la2", "repeat_contacts")
        claims.append(
            Claim(
                "Look-ahead 2 (automotion): no contact after an initial one per side",
                "mean contacts beyond the first per side <= 0.2",
                f"repeat contacts: {rep}",
                rep.mean <= 0.2,
                note="In the simulation the first touch on a side lasts only a few control "
                "ticks before the back-off separates the rod, so it lifts the contact bin's "
                "value to just under the threshold and a second touch per side is needed; "
                "after that, look-ahead 2 rarely lets the arm touch. A longer or firmer "
                "contact than this rigid model gives (compliant rod, tape, a larger cumulant "
                "scale) would make one touch enough.",
            )
        )
    if r.has("auto-la1", "auto-td09"):
        la1, td9r = r.ci("auto-la1", "repeat_contacts"), r.ci("auto-td09", "repeat_contacts")
        claims.append(
            Claim(
                "Look-ahead 1 (automotion): occasional contacts (from play, inertia and timing)",
                "mean repeat contacts of LA1 > 0 and < that of TD(0.9)",
                f"repeat contacts: LA1 {la1}, TD(0.9) {td9r}",
                0 < la1.mean < td9r.mean,
            )
        )
    if r.has("auto-la2"):
        sig, vis = r.ci("auto-la2", "peak_signal_ratio"), r.ci("auto-la2", "peak_visited_ratio")
        claims.append(
            Claim(
                "Look-ahead: predictions decay in visited bins but not in the bins used to signal",
                "LA2: last/first approach-peak ratio of the visited prediction < 1 and of the "
                "signalling prediction >= 1",
                f"visited {vis}, signalling {sig}",
                vis.n > 0 and sig.n > 0 and vis.mean < 1.0 and sig.mean >= 1.0,
                note="The look-ahead bins are not visited, but every state also activates one "
                "cell of the elbow grid (the elbow is held, so the same few cells are active "
                "everywhere); that weight is shared and decays wherever the arm goes, and "
                "drags the unvisited look-ahead values down with it. The paper's "
                "representation has the same shared elbow grid; the simulation suggests the "
                "real arm's elbow readings varied more, or its contact values were larger.",
            )
        )
    if r.has("human-td09", "human-la2", "human-la4"):
        h9, h2, h4 = (r.ci(n, "repeat_contacts") for n in ("human-td09", "human-la2", "human-la4"))
        claims.append(
            Claim(
                "Human: TD(0.9) makes repeated contacts; look-ahead 2 fewer but not none; "
                "look-ahead 4 about a single contact",
                "mean repeat contacts: TD(0.9) >= 2, 0 < LA2 < TD(0.9), LA4 <= 1 and LA4 < LA2",
                f"repeat contacts: TD(0.9) {h9}, LA2 {h2}, LA4 {h4}",
                h9.mean >= 2 and 0 < h2.mean < h9.mean and h4.mean <= 1 and h4.mean < h2.mean,
                note="The human model reverses on every cue it hears, and prediction tokens "
                "come many times per motion: at the intended look-ahead distance, but also "
                "right after a reversal next to the wall just left. There the visited and the "
                "look-ahead predictions are both high (400-1100 in human-la4 seed 1, where a "
                "replay shows the shoulder cell at -70 and the elbow cell at +493): the elbow "
                "grid, whose few cells are active in every "
                "state, has absorbed the last touch's value, so for a while every state "
                "predicts contact and the person turns back at once. The automotion sequencer "
                "ignores tokens while it backs off, which hides this. A steadier stick "
                "(human.speed_sd_units=3) and a refractory period after each reversal did "
                "not help.",
            )
        )
    return claims


def collect(sweep: Sweep, directory: Path) -> tuple[Results, dict[str, list[Record]]]:
    """Read and measure the record of every trial of the sweep in `directory` that finished,
    in protocol order."""
    rows = read_summary(directory)
    ok = {(int(r["point"]), int(r["seed"])) for r in rows if r["status"] == "ok"}
    res = Results()
    records: dict[str, list[Record]] = {}
    for spec in sweep.trials():
        cond = spec.labels[CONDITION]
        res.by_condition.setdefault(cond, [])
        if spec.key not in ok:
            continue
        rec = read_record(record_path(directory, spec.record_name))
        records.setdefault(cond, []).append(rec)
        res.by_condition[cond].append(measure(rec))
    return res, records


def write_report(
    out: Path,
    res: Results,
    claims: list[Claim],
    quick: bool,
    figures: list[Path],
    where: str,
    wall_s: float,
    failed: int = 0,
) -> Path:
    """REPORT.md: one row per claim, then per-condition figures."""
    conds = {c.name: c for c in conditions(quick)}
    lines = ["# pavsig reproduction of Parker, Dawson & Pilarski (2022)", ""]
    lines.append(
        f"{'Quick run (fewer trials and motions)' if quick else 'Full protocol'}; "
        f"{sum(len(v) for v in res.by_condition.values())} simulated trials on "
        f"{where} in {wall_s:.0f} s. Means with {INTERVALS}. Each rule was fixed before "
        "the runs; see `pavsig_bench/reproduce.py`."
    )
    if failed:
        lines += ["", f"**{failed} trials failed** (see `errors/`); they are left out below."]
    lines += ["", "| claim (DESIGN §6) | rule | measured | holds |", "|---|---|---|---|"]
    for c in claims:
        verdict = "holds" if c.holds else "**does not hold**"
        lines.append(f"| {c.claim} | {c.rule} | {c.measured} | {verdict} |")
    failed = [c for c in claims if not c.holds]
    if failed:
        lines += ["", "## Where the simulation disagrees with the paper, and why it may", ""]
        for c in failed:
            lines.append(f"- **{c.claim}.** {c.note or 'No hypothesis recorded yet.'}")
    lines += [
        "",
        "## Per condition",
        "",
        "| condition | trials | contacts | after motion 5 | beyond first per side | "
        "first contacts (motions) | sim time (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, ms in res.by_condition.items():
        firsts = [m.first_contact_motions for m in ms]
        lines.append(
            f"| {conds[name].label} | {len(ms)} | {res.ci(name, 'contacts')} | "
            f"{res.ci(name, 'contacts_after_warmup')} | "
            f"{res.ci(name, 'repeat_contacts')} | {firsts} | "
            f"{res.ci(name, 'sim_time_s')} |"
        )
    lines += ["", "## Figures", ""]
    lines += [f"![{p.stem}]({p.name})" for p in figures]
    path = out / REPORT
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@dataclass
class Reproduction:
    """What one `reproduce` did: the claims, the report, and the sweep underneath."""

    claims: list[Claim]
    report: Path
    outcome: SweepOutcome
    figures: list[Path]


def reproduce(
    base: Config,
    out: Path,
    executor: Executor,
    *,
    quick: bool = False,
    base_seed: int = 0,
    progress: bool = True,
    fmt: str = "png",
    force: bool = False,
) -> Reproduction:
    """Run the protocol into `out` (resuming what an earlier run finished, or, with `force`,
    starting again), draw the figures, judge every claim and write REPORT.md. Ctrl-C
    (KeyboardInterrupt) keeps every finished trial and is raised again; the caller closes
    `executor`."""
    from pavsig_bench.outputs import figure_names
    from pavsig_bench.plots import REPRODUCE_FIGURES, reproduce_figures

    sweep = protocol(base, quick, base_seed)
    t0 = time.monotonic()
    outcome = run_sweep(
        sweep, out, executor, records=True, progress=progress, plots=False, force=force,
        also_owned=(REPORT, *figure_names(*REPRODUCE_FIGURES)),
    )  # fmt: skip
    wall = time.monotonic() - t0
    res, records = collect(sweep, outcome.directory)
    res.labels = {c.name: c.label for c in conditions(quick)}
    figures = reproduce_figures(records, res.labels, out, fmt)
    claims = judge(res)
    report = write_report(
        out, res, claims, quick, figures, executor.description, wall, outcome.failed
    )
    return Reproduction(claims, report, outcome, figures)
