"""ROBUSTNESS.md, robustness.json and the tornado figures of a robustness run.

Every number comes from this run's trials. Per claim: its verdict at the defaults, "holds in k
of n" one-at-a-time settings and which of them flip it, "holds in k of n" Latin-hypercube
settings and which parameters split them most, and a tornado figure: for each parameter, the
claim's estimate over that parameter's levels (everything else at its default) against the
default estimate and the threshold, the parameters that move it most on top. The human
hypotheses: which combinations of the human model's choices reproduce the paper's human
ordering (every ordering claim holds) and what their motion looks like.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from pavsig_bench.reproduce.claims import Claims, ClaimSpec
from pavsig_bench.reproduce.measures import COUNTS
from pavsig_bench.reproduce.report import fmt
from pavsig_bench.reproduce.robustness import (
    ROBUSTNESS,
    WALL_FRACTION,
    Plan,
    SettingResult,
    tally,
)
from pavsig_bench.reproduce.verdicts import FAILS, HOLDS, OPEN, Verdict
from pavsig_bench.sweep.stats import fixed_mean
from pavsig_bench.units import COUNT, DIMENSIONLESS, axis_label
from pavsig_sim.core.config import Config, leaves

VERDICT_COLOURS = {HOLDS: "bluish_green", FAILS: "vermillion", OPEN: "grey"}


def _default_value(key: str, base: Config | None = None) -> Any:
    if key == WALL_FRACTION:
        return "about 0.45 (0.43 m)"
    return leaves(base or Config()).get(key)


def _param_of(setting_name: str) -> tuple[str, str]:
    key, _, level = setting_name.partition("=")
    return key, level


def flips(results: Sequence[SettingResult], claim_id: str) -> list[str]:
    """One-at-a-time settings whose verdict differs from the default's, as "key=level: v"."""
    default = next(r for r in results if r.setting.study == "default").verdicts.get(claim_id)
    if default is None:
        return []
    return [
        f"{r.setting.name}: {r.verdicts[claim_id].verdict}"
        for r in results
        if r.setting.study == "one_at_a_time"
        and claim_id in r.verdicts
        and r.verdicts[claim_id].verdict != default.verdict
    ]


#: (parameter key, spread of the holds fractions, [(group label, holds, n), ...])
Split = tuple[str, float, list[tuple[str, int, int]]]


def lhs_splits(claims: Claims, results: Sequence[SettingResult], claim_id: str) -> list[Split]:
    """Per parameter: (key, spread, groups) where groups are (label, holds, n) of the
    Latin-hypercube settings in the parameter's lower / upper half (or per choice), and
    spread the largest difference of their holds fractions; largest spread first."""
    lhs = [r for r in results if r.setting.study == "latin_hypercube" and claim_id in r.verdicts]
    out: list[Split] = []
    for p in claims.robustness["parameter"]:
        key = p["key"]
        keys: list[tuple[str, Callable[[Any], bool]]]
        if "choices" in p:
            keys = [(str(c), partial(operator.eq, c)) for c in p["choices"]]
        else:
            mid = 0.5 * (p["range"][0] + p["range"][1])
            keys = [
                (f"< {mid:g}", partial(operator.gt, mid)),  # mid > v
                (f">= {mid:g}", partial(operator.le, mid)),  # mid <= v
            ]
        groups: list[tuple[str, int, int]] = []
        for label, pick in keys:
            sel = [r for r in lhs if pick(r.setting.values[key])]
            groups.append(
                (label, sum(r.verdicts[claim_id].verdict == HOLDS for r in sel), len(sel))
            )
        fr = [h / n for _, h, n in groups if n]
        out.append((key, (max(fr) - min(fr)) if len(fr) > 1 else 0.0, groups))
    return sorted(out, key=lambda t: -t[1])


def _hypothesis_rows(claims: Claims, results: Sequence[SettingResult]) -> list[SettingResult]:
    return [r for r in results if r.setting.study == "hypotheses"]


def _reproduces(r: SettingResult, ids: Sequence[str]) -> bool:
    return all(r.verdicts.get(i) is not None and r.verdicts[i].verdict == HOLDS for i in ids)


def _consistent(r: SettingResult, ids: Sequence[str]) -> bool:
    return all(r.verdicts.get(i) is None or r.verdicts[i].verdict != FAILS for i in ids)


def _mean(values: dict[str, dict[str, list[float]]], measure: str, cond: str) -> float:
    x = np.asarray(values.get(measure, {}).get(cond, ()), dtype=float)
    x = x[~np.isnan(x)]
    return fixed_mean(x) if x.size else math.nan


def write_report(
    out: Path,
    *,
    claims: Claims,
    results: Sequence[SettingResult],
    plan: Plan,
    seeds: int,
    wall_s: float,
    where: str,
    trials: int,
    figures: Sequence[Path],
    indicative: bool,
    failed: int = 0,
    resumed: int = 0,
) -> Path:
    """Write OUT/ROBUSTNESS.md; return its path. `resumed` trials (of distinct points'
    seeds) had finished before this run, so `wall_s` does not include them."""
    by_study = {s: sum(r.setting.study == s for r in results) for s in
                ("one_at_a_time", "latin_hypercube", "hypotheses")}  # fmt: skip
    lines = [
        "# Robustness of the reproduction over what the paper leaves unstated",
        "",
        f"Claims file `pavsig_bench/reproduce/claims.toml`, SHA-256 `{claims.sha256}`. "
        f"{len(results)} settings: the defaults, {by_study['one_at_a_time']} one at a time, "
        f"{by_study['latin_hypercube']} from a Latin hypercube, {by_study['hypotheses']} human "
        f"hypotheses; {seeds} seeds per condition and setting; {trials} trials "
        f"({len(plan.points)} distinct points: settings that leave a condition's configuration "
        f"as it is share its trials) on {where} in {wall_s:.0f} s of wall time"
        + (f" (this run's; {resumed} trials had finished before it resumed)." if resumed else "."),
        "",
        "Each claim is judged at each setting by its registered rule on that setting's trials "
        f"(95 % stratified bootstrap over {seeds} seeds: with few seeds, many verdicts are "
        "inconclusive; *holds in k of n* counts only intervals wholly on the rule's side).",
        "",
    ]
    if indicative:
        lines += ["**Quick or reduced run: indicative only.**", ""]
    if failed:
        lines += [f"**{failed} trials failed** (see `errors/`); they are left out.", ""]
    lines += [
        "## Parameters",
        "",
        "| parameter | default | one-at-a-time levels | Latin-hypercube range | source |",
        "|---|---|---|---|---|",
    ]
    for p in claims.robustness["parameter"]:
        rng = p.get("range") or p.get("choices")
        levels = ", ".join(str(v) for v in p["levels"])
        lines.append(
            f"| `{p['key']}` | {_default_value(p['key'])} | {levels} | {rng} | {p['source']} |"
        )
    lines += [
        "",
        "## Claims over the settings",
        "",
        "| claim | at the defaults | one at a time: holds in | flipped by | Latin hypercube: "
        "holds / does not hold / inconclusive of | splits most (holds per group) |",
        "|---|---|---|---|---|---|",
    ]
    default = next(r for r in results if r.setting.study == "default")
    for c in claims.claims:
        if c.id not in default.verdicts:
            continue
        oat = tally(results, c.id, "one_at_a_time")
        lhs = tally(results, c.id, "latin_hypercube")
        split = lhs_splits(claims, results, c.id)
        top = ""
        if split and lhs["n"]:
            key, _, groups = split[0]
            top = f"`{key}`: " + ", ".join(f"{g} {h}/{n}" for g, h, n in groups)
        lines.append(
            f"| `{c.id}` | {default.verdicts[c.id].verdict} | {oat[HOLDS]} of {oat['n']} | "
            f"{'; '.join(flips(results, c.id)) or 'none'} | {lhs[HOLDS]} / {lhs[FAILS]} / "
            f"{lhs[OPEN]} of {lhs['n']} | {top} |"
        )
    lines += _hypotheses_section(claims, results)
    lines += ["", "## Figures", ""]
    lines += [f"![{p.stem}]({p.name})" for p in figures]
    path = out / ROBUSTNESS
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _hypotheses_section(claims: Claims, results: Sequence[SettingResult]) -> list[str]:
    rows = _hypothesis_rows(claims, results)
    if not rows:
        return []
    h = claims.hypotheses
    ids = list(h["claims"])
    conds = list(h["conditions"])
    good = [r for r in rows if _reproduces(r, ids)]
    fair = [r for r in rows if _consistent(r, ids)]
    lines = [
        "",
        "## The human model's hypotheses",
        "",
        f"{len(rows)} combinations of the human model's choices, each run on "
        f"{', '.join(conds)} and judged by {', '.join(f'`{i}`' for i in ids)}. "
        f"**{len(good)} reproduce the paper's human ordering** (every one of these claims "
        f"holds); {len(fair)} are consistent with it (none does not hold).",
        "",
        "| factor | level | combinations | reproduce | consistent |",
        "|---|---|---|---|---|",
    ]
    for key, levels in h["factors"].items():
        for level in levels:
            sel = [r for r in rows if r.setting.values.get(key) == level]
            lines.append(
                f"| `{key}` | {level} | {len(sel)} | {sum(r in good for r in sel)} | "
                f"{sum(r in fair for r in sel)} |"
            )
    lines += [
        "",
        "Combinations that reproduce the ordering, or else the consistent ones (late touches per "
        "trial, the model's motion: median leg, share of legs with a pause, trial duration):",
        "",
        "| combination | "
        + " | ".join(f"late touches {c}" for c in conds)
        + " | median leg (s) | legs with a pause | trial (s) |",
        "|---|" + "---|" * (len(conds) + 3),
    ]
    shown = good or fair
    for r in shown[:40]:
        lead = conds[0]
        lines.append(
            f"| {r.setting.name} | "
            + " | ".join(fmt(_mean(r.values, "late_touches", c), 1) for c in conds)
            + f" | {fmt(_mean(r.values, 'leg_duration_s', lead))} | "
            f"{fmt(_mean(r.values, 'pause_fraction', lead))} | "
            f"{fmt(_mean(r.values, 'sim_time_s', lead), 1)} |"
        )
    if not shown:
        lines.append("| (none) |" + " |" * (len(conds) + 3))
    elif len(shown) > 40:
        lines.append(f"| ... {len(shown) - 40} more in robustness.json |" + " |" * (len(conds) + 3))
    return lines


def summary_json(claims: Claims, results: Sequence[SettingResult], **extra: Any) -> dict[str, Any]:
    """The robustness run as one object: per claim, its default verdict and the counts per
    study; the hypotheses that reproduce the human ordering."""
    default = next(r for r in results if r.setting.study == "default")
    per = []
    for c in claims.claims:
        if c.id not in default.verdicts:
            continue
        per.append({
            "id": c.id, "default": default.verdicts[c.id].to_json(),
            "one_at_a_time": tally(results, c.id, "one_at_a_time"),
            "latin_hypercube": tally(results, c.id, "latin_hypercube"),
            "flipped_by": flips(results, c.id),
        })  # fmt: skip
    ids = list(claims.hypotheses["claims"])
    hyp = _hypothesis_rows(claims, results)
    return {
        "claims_hash": claims.sha256,
        "claims": per,
        "hypotheses": {
            "combinations": len(hyp),
            "reproduce": [r.setting.values for r in hyp if _reproduces(r, ids)],
            "consistent": [r.setting.values for r in hyp if _consistent(r, ids)],
        },
        **extra,
    }


def _unit(claim: ClaimSpec) -> str:
    if claim.measure in COUNTS:
        return COUNT
    if claim.measure.endswith("_ticks"):
        return "ticks"
    return DIMENSIONLESS


def tornado(claims: Claims, results: Sequence[SettingResult], claim: ClaimSpec) -> Any | None:
    """One claim's tornado: per parameter, its estimate at each one-at-a-time level."""
    from pavsig_bench.figstyle import OKABE_ITO, figure, legend

    default = next(r for r in results if r.setting.study == "default")
    if claim.id not in default.verdicts:
        return None
    base = default.verdicts[claim.id]
    rows: dict[str, list[tuple[str, Verdict]]] = {}
    for r in results:
        if r.setting.study == "one_at_a_time" and claim.id in r.verdicts:
            key, level = _param_of(r.setting.name)
            rows.setdefault(key, []).append((level, r.verdicts[claim.id]))
    if not rows:
        return None

    def swing(item: tuple[str, list[tuple[str, Verdict]]]) -> float:
        est = [v.estimate for _, v in item[1] if not math.isnan(v.estimate)]
        if math.isnan(base.estimate) or not est:
            return 0.0
        return max(abs(e - base.estimate) for e in est)

    ordered = sorted(rows.items(), key=swing)  # the largest swing ends on top
    fig = figure(10.0, 1.6 + 0.45 * len(ordered))
    ax = fig.subplots()
    for y, (_key, levels) in enumerate(ordered):
        est = [v.estimate for _, v in levels if not math.isnan(v.estimate)]
        if est and not math.isnan(base.estimate):
            lo, hi = min([*est, base.estimate]), max([*est, base.estimate])
            bars = ax.barh(y, hi - lo, left=lo, height=0.5, color=OKABE_ITO["sky_blue"],
                           alpha=0.5, label="range over the levels")  # fmt: skip
            for bar in bars:  # a bar's ends are "sticky": the margin would clip the end markers
                bar.sticky_edges.x.clear()
        for i, (level, v) in enumerate(levels):
            if math.isnan(v.estimate):
                continue
            colour = OKABE_ITO[VERDICT_COLOURS[v.verdict]]
            ax.plot([v.estimate], [y], "o", color=colour, label=v.verdict)
            # Labels alternate above and below, so levels with equal estimates stay legible.
            ax.annotate(level, (v.estimate, y), xytext=(0, 7 if i % 2 == 0 else -12),
                        textcoords="offset points", fontsize="x-small", ha="center")  # fmt: skip
    ax.axvline(claim.threshold, color=OKABE_ITO["reddish_purple"], ls="--",
               label=f"threshold ({claim.direction} {claim.threshold:g})")  # fmt: skip
    if not math.isnan(base.estimate):
        ax.axvline(base.estimate, color=OKABE_ITO["black"], lw=0.8,
                   label=f"at the defaults ({base.verdict})")  # fmt: skip
    ax.set_yticks(range(len(ordered)))
    ax.set_yticklabels([k for k, _ in ordered], fontsize="small")
    ax.set_ylim(-0.6, len(ordered) - 0.4)
    ax.set_xlabel(axis_label(f"{claim.statistic} of {claim.measure}", _unit(claim)))
    ax.margins(x=0.08)
    ax.set_title(f"{claim.id}: one unstated parameter at a time", fontsize="medium")
    legend(fig)
    return fig


def hypotheses_figure(claims: Claims, results: Sequence[SettingResult]) -> Any | None:
    """Share of the human model's combinations that reproduce the ordering, per factor level."""
    from pavsig_bench.figstyle import OKABE_ITO, figure, legend

    rows = _hypothesis_rows(claims, results)
    if not rows:
        return None
    ids = list(claims.hypotheses["claims"])
    labels, good, fair = [], [], []
    for key, levels in claims.hypotheses["factors"].items():
        for level in levels:
            sel = [r for r in rows if r.setting.values.get(key) == level]
            if not sel:
                continue
            labels.append(f"{key.split('.', 1)[1]}={level}")
            good.append(fixed_mean([_reproduces(r, ids) for r in sel]))
            fair.append(fixed_mean([_consistent(r, ids) for r in sel]))
    fig = figure(10.0, 1.6 + 0.3 * len(labels))
    ax = fig.subplots()
    y = np.arange(len(labels))
    ax.barh(y + 0.2, fair, height=0.4, color=OKABE_ITO["sky_blue"], label="consistent")
    ax.barh(y - 0.2, good, height=0.4, color=OKABE_ITO["bluish_green"], label="reproduces")
    ax.set_yticks(y)
    ax.set_yticklabels(labels, fontsize="small")
    ax.set_xlim(0, 1)
    ax.set_xlabel(axis_label("share of the combinations with this level", DIMENSIONLESS))
    ax.set_title("human model hypotheses: which choices reproduce the paper's human ordering",
                 fontsize="medium")  # fmt: skip
    legend(fig)
    return fig


def figures(claims: Claims, results: Sequence[SettingResult], out: Path, fmt_: str) -> list[Path]:
    """Write the tornado of every claim and the hypotheses figure; return their paths."""
    from pavsig_bench.figstyle import save_all

    figs = {}
    for c in claims.claims:
        fig = tornado(claims, results, c)
        if fig is not None:
            figs[f"robustness_{c.id}"] = fig
    fig = hypotheses_figure(claims, results)
    if fig is not None:
        figs["hypotheses"] = fig
    return save_all(figs, out, fmt_)
