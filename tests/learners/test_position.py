"""Position GVFs: the discounted future displacement at several horizons (the paper's S3)."""

from __future__ import annotations

import numpy as np
import pytest

from pavsig_sim.learners import PositionGVF, TileCoder, geometric_horizons
from pavsig_sim.learners.reference import DenseTrueOnlineTD

HORIZONS = geometric_horizons(0.125, 4)  # 0.125, 0.25, 0.5, 1.0 s
SPEED = 0.152  # normalized units per second: 40 speed units over the 180 deg range
VEL = (40 + 67) / 134  # the normalized velocity reading of +40 units
CODER = TileCoder(2, 32, 32, velocity_offset=0.5)


def sweep(gvf: PositionGVF, dts: list[float], laps: int = 40) -> None:
    """Scripted constant-speed legs from 0.2 to 0.8, each ended by a cut (rho = 0), with
    control periods drawn from `dts`."""
    rng = np.random.default_rng(0)
    for _ in range(laps):
        p, x_last = 0.2, CODER.active((0.2, 0.5), (VEL, 0.5))
        while p < 0.8:
            dt = float(rng.choice(dts))
            x = CODER.active((p + SPEED * dt, 0.5), (VEL, 0.5))
            gvf.update(x_last, SPEED * dt, x, dt)
            x_last, p = x, p + SPEED * dt
        gvf.update(x_last, 0.0, x_last, 0.0, rho=0.0)


@pytest.mark.parametrize("dts", [[0.004], [0.002, 0.003, 0.004, 0.005, 0.006]])
def test_constant_speed_prediction_is_speed_times_horizon(dts: list[float]) -> None:
    """On a constant-speed scripted trajectory each horizon's value is the analytic discounted
    future displacement, speed x horizon, within 2 % (steady or jittered 2-6 ms periods:
    the discount is per second, not per tick); the cut at each leg's end is not learned as a
    stop."""
    gvf = PositionGVF(CODER.n_features, HORIZONS, alpha=0.1, lam=0.9)
    sweep(gvf, dts)
    for p in (0.3, 0.5, 0.7):
        x = CODER.active((p, 0.5), (VEL, 0.5))
        got = gvf.predict(x)
        assert got == pytest.approx([SPEED * h for h in HORIZONS], rel=0.02)
        assert gvf.at(x, 0.375) == pytest.approx(SPEED * 0.375, rel=0.02)  # interpolated
        assert gvf.at(x, 2.0) == pytest.approx(SPEED * 2.0, rel=0.02)  # past the last


def test_lazy_form_is_the_dense_true_online_algorithm() -> None:
    """Over a long random stream (random tiles, periods, cumulants and cuts) the O(active)
    learner's weights equal the dense transcription's to rounding."""
    rng = np.random.default_rng(1)
    n, hs = 64, (0.01, 0.05, 0.3)
    fast, dense = PositionGVF(n, hs, 0.1, 0.9), DenseTrueOnlineTD(n, hs, 0.1, 0.9)
    x_last = [0, 40]
    for _ in range(5000):
        x = [int(rng.integers(0, 32)), 32 + int(rng.integers(0, 4))]
        c, dt = float(rng.normal()), float(rng.uniform(0.002, 0.02))
        rho = 0.0 if rng.random() < 0.02 else 1.0
        fast.update(x_last, c, x, dt, rho)
        dense.update(x_last, c, x, dt, rho)
        x_last = x
    for h in range(len(hs)):
        assert np.allclose(fast.weights(h), dense.weights[h], rtol=0, atol=1e-9)
    assert np.abs(dense.weights).max() > 0.1  # it learned something


def test_rho_zero_learns_nothing_and_cuts_the_traces() -> None:
    """A step with rho = 0 leaves every weight as it was, and the next step credits only the
    state it starts from (the traces were cut)."""
    gvf = PositionGVF(CODER.n_features, HORIZONS)
    a, b, c = (CODER.active((p, 0.5), (VEL, 0.5)) for p in (0.3, 0.4, 0.5))
    gvf.update(a, 0.01, b, 0.004)
    before = [gvf.weights(h) for h in range(len(HORIZONS))]
    gvf.update(b, 5.0, c, 0.004, rho=0.0)
    assert [gvf.weights(h) for h in range(len(HORIZONS))] == before
    gvf.update(c, 0.01, c, 0.004)
    after = gvf.weights(0)
    changed = {i for i, (u, v) in enumerate(zip(before[0], after, strict=True)) if u != v}
    assert changed == set(c)  # not a's or b's tiles: their traces were cut


def test_bad_parameters_name_the_parameter() -> None:
    """Horizons must be positive and increasing; lambda in (0, 1]."""
    with pytest.raises(ValueError, match="horizons_s"):
        PositionGVF(16, (0.5, 0.25))
    with pytest.raises(ValueError, match="lam"):
        PositionGVF(16, (0.5,), lam=0.0)
    with pytest.raises(ValueError, match="horizons"):
        geometric_horizons(0.0, 3)
