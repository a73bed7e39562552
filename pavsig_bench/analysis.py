"""Per-motion views of a record shared by the plots: the motion phase of each tick and the
contact envelope. (Legs, the side-to-side sweeps, are found from the shoulder position by
:func:`pavsig_bench.compare.legs.leg_spans`, which compare and reproduce share.)"""

from __future__ import annotations

import numpy as np

from pavsig_sim.core.records import Record
from pavsig_sim.core.rules import contact_side, rising_edges


def motion_phase(record: Record) -> np.ndarray:
    """Continuous motion coordinate per tick: motion index + fraction of that motion's time."""
    c = record.columns
    motion, t = c["motion"], c["t_s"]
    out = motion.astype(float).copy()
    if len(t) == 0:
        return out
    bounds = np.concatenate([[0], np.flatnonzero(np.diff(motion) != 0) + 1, [len(t)]])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        t0, t1 = t[a], t[b] if b < len(t) else t[b - 1]
        span = t1 - t0
        if span > 0:
            out[a:b] += (t[a:b] - t0) / span
    return out


def contact_envelope(record: Record) -> dict[str, float]:
    """Shoulder positions (ticks) at contact onsets: the innermost per side, for dashed lines."""
    c = record.columns
    idx = rising_edges(c["contact"])
    env: dict[str, float] = {}
    adc = zip(c["adc_left"][idx].tolist(), c["adc_right"][idx].tolist(),
              c["adc_back"][idx].tolist(), strict=True)  # fmt: skip
    sides = np.array([contact_side(a) for a in adc], dtype=object)
    right, left = idx[sides == "right"], idx[sides == "left"]
    if right.size:
        env["right"] = float(np.min(c["shoulder_ticks"][right]))
    if left.size:
        env["left"] = float(np.max(c["shoulder_ticks"][left]))
    return env
