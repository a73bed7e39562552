"""One look for every figure pavsig draws: size, palette, legend placement, titles, formats.

- At least 1200 px wide (``DPI`` x the width in inches), drawn on matplotlib's Agg canvas with
  no pyplot state, in ``png``, ``pdf`` or ``svg``.
- The Okabe-Ito palette (Okabe & Ito 2008), which stays distinguishable with the common
  colour-vision deficiencies; each meaning keeps its colour in every figure (``COLOURS``) and
  each condition its colour and place (the protocol's order).
- One legend per figure, outside the axes (so it never covers data), one entry per meaning.
- Titles of a run's figures name the record, the condition and the seed (:func:`run_title`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from pavsig_sim.core.errors import ConfigError

DPI = 150
MIN_WIDTH_PX = 1200
FORMATS = ("png", "pdf", "svg")

OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
    "grey": "#999999",
}
_O = OKABE_ITO
COLOURS = {
    "right": _O["blue"],
    "left": _O["vermillion"],
    "contact": _O["black"],
    "prediction_token": _O["grey"],
    "position": _O["black"],
    "signal": _O["bluish_green"],
    "visited": _O["orange"],
    "threshold": _O["reddish_purple"],
    "envelope": _O["black"],
}
#: Colours of things in order (runs A and B, conditions, lines of a sweep plot).
CYCLE = tuple(_O[k] for k in ("blue", "vermillion", "bluish_green", "orange", "sky_blue",
                              "reddish_purple", "yellow", "black"))  # fmt: skip


def check_format(fmt: str) -> str:
    """`fmt` if it is one of FORMATS, else a one-line ConfigError."""
    if fmt not in FORMATS:
        raise ConfigError("--format", " | ".join(FORMATS), fmt)
    return fmt


def figure(width_in: float = 9.0, height_in: float = 5.0) -> Any:
    """A new Figure (constrained layout, Agg canvas) at least MIN_WIDTH_PX wide."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    width_in = max(width_in, MIN_WIDTH_PX / DPI)
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def legend(fig: Any, axes: Iterable[Any] | None = None, **kwargs: Any) -> None:
    """One legend for the whole figure, right of the axes, one entry per label."""
    entries: dict[str, Any] = {}
    for ax in axes if axes is not None else fig.axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label and not label.startswith("_"):
                entries.setdefault(label, handle)
    if entries:
        fig.legend(
            list(entries.values()), list(entries), loc="outside right upper", fontsize="small",
            **kwargs,
        )  # fmt: skip


def save(fig: Any, out_dir: Path, stem: str, fmt: str = "png") -> Path:
    """Write `fig` as OUT_DIR/STEM.FMT; return the path."""
    path = Path(out_dir) / f"{stem}.{check_format(fmt)}"
    fig.savefig(path, dpi=DPI)
    return path


def save_all(figures: Mapping[str, Any], out_dir: Path, fmt: str = "png") -> list[Path]:
    """Write every figure of `figures` (stem -> Figure) into `out_dir`."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    return [save(fig, out_dir, stem, fmt) for stem, fig in figures.items()]


def condition_label(config: Mapping[str, Any]) -> str:
    """A run's condition in words, from its resolved configuration (meta.json's "config"):
    e.g. "automotion, TD(0.9), look-ahead 2"."""
    learner = config.get("learner", {})
    kind = str(learner.get("kind", "?"))
    name = {"td": "TD", "gtd": "GTD"}.get(kind, kind)
    lam = learner.get("lam")
    text = f"{config.get('operator', {}).get('kind', '?')}, {name}"
    if lam is not None:
        text += f"({lam:g})"
    if learner.get("lookahead_mode") == "learned":
        return text + ", learned look-ahead"
    k = learner.get("lookahead", 0)
    return text + (f", look-ahead {k}" if k else "")


def run_title(record: Any, what: str = "") -> str:
    """Title of a figure of one run: what it shows, the record, condition and seed."""
    meta = record.meta
    head = f"{what}: " if what else ""
    name = record.directory.name if str(record.directory) != "<memory>" else "in memory"
    return f"{head}{name} ({condition_label(meta.get('config', {}))}, seed {meta.get('seed', '?')})"
