"""The paper's views of one run (Figs 1-3 and S1), and the reproduction's figures.

Builders return matplotlib Figures (``record_figures``, ``reproduce_figure_set``) so that they
can be checked before they are written; the writers (``plot_record``, ``reproduce_figures``)
save them in the format asked for. Style (size, palette, legend, titles) is figstyle's.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pavsig_bench.analysis import contact_envelope, motion_phase
from pavsig_bench.figstyle import COLOURS, figure, legend, run_title, save_all
from pavsig_bench.units import COUNT, axis_label
from pavsig_sim.core.records import Record
from pavsig_sim.core.rules import rising_edges

MOTION = axis_label("motion", COUNT)
TIME = axis_label("time", "s")
SHOULDER = axis_label("shoulder position", "ticks")
RECORD_FIGURES = ("contacts", "stops", "prediction", "zoom_contact")
REPRODUCE_FIGURES = (
    "fig1_touches", "fig2_stops", "fig3a_touches", "fig3bc_stops", "fig4a_touches",
    "fig4bc_stops", "figS1_zoom", "onset_touches",
)  # fmt: skip


def _threshold(record: Record) -> float:
    return float(record.meta.get("config", {}).get("signalling", {}).get("threshold", 400.0))


def _threshold_line(ax: Any, thr: float) -> None:
    ax.axhline(thr, ls="--", color=COLOURS["threshold"], lw=1.0, label=f"threshold ({thr:g})")


def raster(ax: Any, records: Sequence[Record], labels: Sequence[str] | None = None) -> None:
    """Contacts (long ticks) and prediction tokens (short ticks) over motions, a row per run."""
    for row, rec in enumerate(records):
        c = rec.columns
        phase = motion_phase(rec)
        tok = rising_edges(c["token"])
        pred = tok[c["token_source"][tok] == "prediction"]
        cont = rising_edges(c["contact"])
        ax.vlines(phase[pred], row - 0.15, row + 0.15, color=COLOURS["prediction_token"],
                  lw=0.8, label="prediction token")  # fmt: skip
        ax.vlines(phase[cont], row - 0.4, row + 0.4, color=COLOURS["contact"], lw=1.6,
                  label="contact")  # fmt: skip
    ax.set_yticks(range(len(records)))
    ax.set_yticklabels(labels or [f"seed {r.meta.get('seed')}" for r in records])
    ax.set_ylim(-0.6, len(records) - 0.4)
    ax.set_xlabel(MOTION)


def position_prediction(a1: Any, a2: Any, record: Record, sl: slice, thr: float) -> None:
    """Shoulder position (top) and the signalling and visited predictions (bottom) over time."""
    c = record.columns
    t = c["t_s"][sl]
    a1.plot(t, c["shoulder_ticks"][sl], lw=0.6, color=COLOURS["position"], label="shoulder")
    idx = rising_edges(c["contact"])
    idx = idx[(idx >= (sl.start or 0)) & (idx < (sl.stop or len(c["t_s"])))]
    a1.plot(c["t_s"][idx], c["shoulder_ticks"][idx], "D", color=COLOURS["contact"], ms=5,
            label="contact")  # fmt: skip
    a1.set_ylabel(SHOULDER)
    a2.plot(t, c["pred_signal"][sl], lw=0.6, color=COLOURS["signal"],
            label="signalling prediction")  # fmt: skip
    a2.plot(t, c["pred_visited"][sl], lw=0.5, color=COLOURS["visited"], alpha=0.8,
            label="visited-state prediction")  # fmt: skip
    _threshold_line(a2, thr)
    a2.set_ylabel(axis_label("prediction", "counts"))
    a2.set_xlabel(TIME)


def zoom_before_contact(a1: Any, a2: Any, record: Record, before: int = 3) -> str:
    """Fig S1: position and predictions over the `before` motions leading to the last contact
    after the first few motions (the prediction decaying below threshold, then the touch).
    Returns what the panels show, for the title."""
    c = record.columns
    cont = rising_edges(c["contact"])
    later = cont[c["motion"][cont] >= before]
    target = later[-1] if later.size else (cont[-1] if cont.size else None)
    if target is None:
        position_prediction(a1, a2, record, slice(None), _threshold(record))
        return "no contact in this run"
    m = c["motion"][target]
    window = np.flatnonzero((c["motion"] >= m - before) & (c["motion"] <= m))
    position_prediction(a1, a2, record, slice(window[0], window[-1] + 1), _threshold(record))
    return f"the motions before the contact in motion {m}"


def _two_panels(width_in: float = 9.0, height_in: float = 6.0) -> tuple[Any, Any, Any]:
    fig = figure(width_in, height_in)
    a1, a2 = fig.subplots(2, 1, sharex=True)
    return fig, a1, a2


def record_figures(record: Record) -> dict[str, Any]:
    """The four views of one run, each titled with the record, its condition and seed."""
    figs: dict[str, Any] = {}
    fig = figure(9.0, 2.6)
    ax = fig.subplots()
    raster(ax, [record])
    ax.set_title(run_title(record, "contacts and prediction tokens"), fontsize="medium")
    legend(fig)
    figs["contacts"] = fig

    fig, a1, a2 = _two_panels()
    approach_panels(a1, a2, record)
    fig.suptitle(run_title(record, "motion stops and approach peaks"), fontsize="medium")
    legend(fig)
    figs["stops"] = fig

    fig, a1, a2 = _two_panels(11.0)
    position_prediction(a1, a2, record, slice(None), _threshold(record))
    fig.suptitle(run_title(record, "position and predictions"), fontsize="medium")
    legend(fig)
    figs["prediction"] = fig

    fig, a1, a2 = _two_panels()
    what = zoom_before_contact(a1, a2, record)
    fig.suptitle(run_title(record, what), fontsize="medium")
    legend(fig)
    figs["zoom_contact"] = fig
    return figs


def plot_record(record: Record, out_dir: str | Path, fmt: str = "png") -> list[Path]:
    """Write the four views of one run into `out_dir`; return their paths."""
    return save_all(record_figures(record), Path(out_dir), fmt)


def _panel_title(label: str, rec: Record) -> str:
    where = "/".join(rec.directory.parts[-2:])
    return f"{label}, seed {rec.meta.get('seed')} ({where})"


def touch_raster(ax: Any, records: Sequence[Record]) -> None:
    """Touches (long ticks) and prediction-token onsets (short ticks) over motions, one row
    per trial (the paper's Figs 1, 3a and 4a, with touches: physical contact episodes)."""
    from pavsig_bench.reproduce.measures import approaches

    for row, rec in enumerate(records):
        phase = motion_phase(rec)
        ap = approaches(rec)
        ax.vlines(phase[ap.token_ticks], row - 0.15, row + 0.15,
                  color=COLOURS["prediction_token"], lw=0.8, label="prediction token")  # fmt: skip
        ax.vlines(phase[ap.touch_ticks], row - 0.4, row + 0.4, color=COLOURS["contact"],
                  lw=1.6, label="touch")  # fmt: skip
    ax.set_yticks(range(len(records)))
    ax.set_yticklabels([f"seed {r.meta.get('seed')}" for r in records], fontsize="x-small")
    ax.set_ylim(-0.6, len(records) - 0.4)
    ax.set_xlabel(MOTION)


def approach_panels(
    a1: Any, a2: Any, record: Record, warmup: int | None = None, title: str = ""
) -> None:
    """Top: the shoulder at each motion stop against motion, the touches and the contact
    envelope; bottom: the signalling prediction at each approach peak and at each
    prediction-token onset, with the threshold, so its decay between touches shows (the
    paper's Figs 2-4; the prediction at the stop itself is that of a near-still cell and says
    little). `warmup` (motions) draws where the reproduction's warm-up ends."""
    from pavsig_bench.reproduce.measures import approaches

    c = record.columns
    ap = approaches(record)
    for d, side in ((1, "right"), (-1, "left")):
        m = ap.direction == d
        a1.plot(ap.motion[m], ap.stop_ticks[m], ".", color=COLOURS[side], label=f"{side} stops")
        a2.plot(ap.motion[m], ap.peak_signal[m], ".", color=COLOURS[side],
                label=f"{side} approach peaks")  # fmt: skip
    for pos in contact_envelope(record).values():
        a1.axhline(pos, ls="--", color=COLOURS["envelope"], lw=0.8, label="contact envelope")
    t = ap.touch_ticks
    a1.plot(c["motion"][t], c["shoulder_ticks"][t], "D", color=COLOURS["contact"], ms=5,
            label="touch")  # fmt: skip
    a2.plot(c["motion"][ap.token_ticks], c["pred_signal"][ap.token_ticks], "x",
            color=COLOURS["prediction_token"], ms=3, label="at a prediction token")  # fmt: skip
    for ax in (a1, a2) if warmup is not None else ():
        ax.axvline(warmup, color=COLOURS["envelope"], lw=0.6, ls=":", label="end of warm-up")
    a1.set_ylabel(axis_label("shoulder at stops", "ticks"))
    if title:
        a1.set_title(title, fontsize="medium")
    _threshold_line(a2, _threshold(record))
    a2.set_ylabel(axis_label("signalling prediction", "counts"))
    a2.set_xlabel(MOTION)


def reproduce_figure_set(
    records: dict[str, list[Record]], labels: dict[str, str], warmup: int = 5
) -> dict[str, Any]:
    """Figures like the paper's Figs 1-4 and S1 from the reproduction's records, conditions
    in protocol order (`labels` is in that order) in every figure: touches and tokens over
    motions for every condition, stops and approach peaks, the zoom before a touch."""
    order = list(labels)
    figs: dict[str, Any] = {}

    def present(names: list[str]) -> list[str]:
        return [n for n in sorted(names, key=order.index) if records.get(n)]

    def raster_fig(names: list[str], stem: str, title: str) -> None:
        shown = present([n for n in names if n in labels])
        if not shown:
            return
        rows = sum(len(records[n]) for n in shown)
        fig = figure(9.0, 1.4 + 0.32 * rows + 0.3 * len(shown))
        axes = fig.subplots(len(shown), 1, sharex=True, squeeze=False)[:, 0]
        for ax, name in zip(axes, shown, strict=True):
            touch_raster(ax, records[name])
            ax.set_title(labels[name], fontsize="small", loc="left")
        for ax in axes[:-1]:
            ax.set_xlabel("")
        fig.suptitle(f"{title}: touches and prediction tokens of every trial", fontsize="medium")
        legend(fig)
        figs[stem] = fig

    def stops_fig(names: list[str], stem: str, title: str) -> None:
        shown = present(names)
        if not shown:
            return
        fig = figure(6.0 * len(shown) + 2.5, 6.5)
        axes = fig.subplots(2, len(shown), squeeze=False, sharex="col")
        for col, name in enumerate(shown):
            rec = records[name][0]
            approach_panels(
                axes[0, col], axes[1, col], rec, warmup, _panel_title(labels[name], rec)
            )
        fig.suptitle(f"{title}: stops and approach peaks of each condition's first seed",
                     fontsize="medium")  # fmt: skip
        legend(fig)
        figs[stem] = fig

    raster_fig(["auto-td0", "auto-td09", "auto-gtd"], "fig1_touches", "automotion")
    stops_fig(["auto-td09", "auto-gtd"], "fig2_stops", "automotion")
    raster_fig(["auto-td09", "auto-la1", "auto-la2"], "fig3a_touches", "automotion, look-ahead")
    stops_fig(["auto-la1", "auto-la2"], "fig3bc_stops", "automotion, look-ahead")
    raster_fig(["human-td09", "human-la2", "human-la4"], "fig4a_touches", "human model")
    stops_fig(["human-la2", "human-la4"], "fig4bc_stops", "human model")
    raster_fig(["human-la2", "human-la2-onset300"], "onset_touches", "human model, audio onset")
    if records.get("auto-td09"):
        rec = records["auto-td09"][0]
        fig, a1, a2 = _two_panels()
        what = zoom_before_contact(a1, a2, rec)
        fig.suptitle(f"{what}: {_panel_title(labels['auto-td09'], rec)}", fontsize="medium")
        legend(fig)
        figs["figS1_zoom"] = fig
    return figs


def reproduce_figures(
    records: dict[str, list[Record]],
    labels: dict[str, str],
    out_dir: str | Path,
    fmt: str = "png",
    warmup: int = 5,
) -> list[Path]:
    """Write the reproduction's figures into `out_dir`; return their paths."""
    return save_all(reproduce_figure_set(records, labels, warmup), Path(out_dir), fmt)
