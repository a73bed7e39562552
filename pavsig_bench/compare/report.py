"""The comparison as a terminal table and as JSON."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from pavsig_bench.compare.distance import SPREAD_TERMS, Comparison


def _num(x: float, unit: str) -> str:
    if math.isnan(x):
        return "-"
    if unit == "s":
        return f"{x * 1000:.1f}ms"
    return f"{x:.4g}"


def table(cmp: Comparison, label_a: str = "A", label_b: str = "B") -> str:
    """A fixed-width table: one row per metric and direction, the overall score last."""
    rows = [
        (
            "metric",
            "dir",
            f"n {label_a}",
            f"n {label_b}",
            f"mean {label_a}",
            f"mean {label_b}",
            "W1",
            "KS",
            "d",
            "d null",
            "excess",
            "excess 95% boot",
        )
    ]
    for m in cmp.distances:
        ci = "-" if math.isnan(m.excess_low) else f"[{m.excess_low:.2f}, {m.excess_high:.2f}]"
        rows.append(
            (
                m.metric,
                m.direction,
                str(m.n_a),
                str(m.n_b),
                _num(m.mean_a, m.unit),
                _num(m.mean_b, m.unit),
                _num(m.w1, "" if m.metric in SPREAD_TERMS else m.unit),  # a log ratio
                f"{m.ks:.2f}",
                f"{m.d:.2f}",
                f"{m.d_null:.2f}",
                f"{m.excess:.2f}",
                ci,
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = [
        "  ".join(
            c.ljust(w) if i < 2 else c.rjust(w)
            for i, (c, w) in enumerate(zip(r, widths, strict=True))
        )
        for r in rows
    ]
    lines.insert(1, "-" * len(lines[0]))
    ci = (
        ""
        if math.isnan(cmp.score_low)
        else f"  (95% bootstrap [{cmp.score_low:.2f}, {cmp.score_high:.2f}])"
    )
    lines.append(
        f"overall score (mean excess of d over its null, each capped at "
        f"{cmp.settings.get('d_cap')}): {cmp.score:.2f}{ci}"
    )
    for label, s in ((label_a, cmp.summary_a), (label_b, cmp.summary_b)):
        lines.append(
            f"{label}: {s['legs']} legs, {s['contacts']} contacts "
            f"(right {s['right_contact_legs']}/{s['right_legs']} legs, left "
            f"{s['left_contact_legs']}/{s['left_legs']}), contact motions "
            f"{s['contact_motions']}"
        )
    for sk in cmp.skipped:
        lines.append(f"skipped {sk['metric']} ({sk['direction']}): {sk['reason']}")
    return "\n".join(lines)


def write_json(cmp: Comparison, path: str | Path, extra: dict[str, Any] | None = None) -> Path:
    """Write the comparison (NaN as null) to `path`."""
    data = {**cmp.to_dict(), **(extra or {})}
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(json_safe(data), indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return p


def json_safe(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_safe(v) for v in x]
    return x
