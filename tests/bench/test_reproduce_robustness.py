"""`pavsig reproduce --robustness`: the claims over what the paper leaves unstated, on the
sweep engine (local or Dask), with its table, JSON and figures."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pavsig_bench.cli import app
from pavsig_bench.reproduce import claims_hash, load
from pavsig_bench.reproduce.robustness import latin_hypercube, plan, settings, wall_width
from pavsig_bench.units import known_units
from pavsig_sim.core.config import Config, with_values
from pavsig_sim.plant.geometry import ArmGeometry

TINY = ["--robustness", "--quick", "--set", "trial.motions=2", "--set", "trial.max_time_s=10",
        "--quiet"]  # fmt: skip
TIMING = {"wall_time_s", "realtime_factor", "m_sim_time_s"}


def run(out: Path, *extra: str):
    """`pavsig reproduce --robustness --quick` on tiny trials, in-process."""
    return CliRunner().invoke(app, ["reproduce", *TINY, "--out", str(out), *extra])


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    """One quick robustness run (the CI sample) on two local processes."""
    out = tmp_path_factory.mktemp("robust") / "r"
    done = run(out, "--jobs", "2")
    assert done.exit_code == 0, done.output
    return out


@pytest.mark.slow
def test_quick_robustness_writes_its_table_json_and_figures(quick) -> None:
    """The quick run writes ROBUSTNESS.md with a row per claim ("holds in k of n"), the
    parameters with their sources, the human hypotheses, robustness.json with the claims
    file's hash and a tornado figure per claim."""
    report = (quick / "ROBUSTNESS.md").read_text()
    claims = load()
    assert f"SHA-256 `{claims_hash()}`" in report and "indicative only" in report
    for c in claims.claims:
        assert f"| `{c.id}` |" in report, c.id
        assert (quick / f"robustness_{c.id}.png").stat().st_size > 0, c.id
    for p in claims.robustness["parameter"]:
        assert f"| `{p['key']}` |" in report
    assert "## The human model's hypotheses" in report
    assert (quick / "hypotheses.png").stat().st_size > 0
    data = json.loads((quick / "robustness.json").read_text())
    assert data["claims_hash"] == claims_hash() and len(data["claims"]) == len(claims.claims)
    oat = data["claims"][0]["one_at_a_time"]
    assert oat["n"] == sum(len(p["levels"]) for p in claims.robustness["parameter"]
                           if p["key"] in claims.robustness["quick_parameters"])  # fmt: skip
    assert data["claims"][0]["latin_hypercube"]["n"] == claims.robustness["quick_samples"]


@pytest.mark.slow
def test_a_rerun_resumes_and_runs_nothing(quick) -> None:
    """The same command on a finished folder runs no trial and writes the same table."""
    before = (quick / "ROBUSTNESS.md").read_text().split("\n", 3)[3]
    again = run(quick, "--json")
    assert again.exit_code == 0, again.output
    assert json.loads(again.stdout)["ran"] == 0
    after = (quick / "ROBUSTNESS.md").read_text().split("\n", 3)[3]
    strip = [ln for ln in before.splitlines() if "wall time" not in ln]
    assert strip == [ln for ln in after.splitlines() if "wall time" not in ln]
    # the wall time is the resumed run's alone, and the report says what it leaves out
    trials = json.loads(again.stdout)["trials"]
    assert (
        f"(this run's; {trials} trials had finished before it resumed)"
        in (quick / "ROBUSTNESS.md").read_text()
    )


@pytest.mark.slow
def test_dask_runs_the_study_unchanged(tmp_path) -> None:
    """The same robustness sample on a loopback Dask LocalCluster gives the same rows as on
    local processes (all but wall-clock columns)."""
    distributed = pytest.importorskip("distributed")
    local = run(tmp_path / "local", "--jobs", "2", "--samples", "1")
    assert local.exit_code == 0, local.output
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:  # fmt: skip
        dask = run(tmp_path / "dask", "--samples", "1", "--executor", "dask", "--address",
                   cluster.scheduler_address)  # fmt: skip
    assert dask.exit_code == 0, dask.output

    def rows(folder: Path) -> list[tuple]:
        with (folder / "summary.csv").open() as f:
            return sorted(tuple((k, v) for k, v in r.items() if k not in TIMING)
                          for r in csv.DictReader(f))  # fmt: skip

    assert rows(tmp_path / "local") == rows(tmp_path / "dask")


def test_latin_hypercube_visits_each_stratum_once() -> None:
    """Each numeric parameter's range is cut into n strata and each stratum holds exactly one
    setting; categorical choices come out as evenly as n allows."""
    params = load().robustness["parameter"]
    n = 30
    sample = latin_hypercube(params, n, seed=3)
    for p in params:
        values = [s[p["key"]] for s in sample]
        if "choices" in p:
            counts = [values.count(c) for c in p["choices"]]
            assert max(counts) - min(counts) <= 1, (p["key"], counts)
        else:
            lo, hi = p["range"]
            assert all(lo <= v <= hi for v in values)
            if isinstance(lo, float):
                strata = sorted(min(int((v - lo) / (hi - lo) * n), n - 1) for v in values)
                assert strata == list(range(n)), p["key"]


@pytest.mark.parametrize("fraction", [0.05, 0.5, 0.95])
def test_wall_width_puts_the_wall_where_asked_in_its_bin(fraction) -> None:
    """The derived wall_bin_fraction: the width found puts the right wall's first contact at
    that fraction of the default wall's shoulder-position bin (within a tick)."""
    base = Config()
    width = wall_width(base, fraction)
    p = base.plant
    bin_ticks = (p.shoulder_max_ticks - p.shoulder_min_ticks) / base.features.position_bins
    tick = ArmGeometry.from_config(with_values(base, {"workspace.width_m": width})).contact_ticks(
        "right"
    )
    at = (tick - p.shoulder_min_ticks) / bin_ticks
    assert at % 1.0 == pytest.approx(fraction, abs=1.5 / bin_ticks)


def test_settings_share_the_trials_they_do_not_change() -> None:
    """An automotion-only setting reuses the default's human trials and a human-only one the
    default's automotion trials; a hypothesis combination equal to the defaults reuses the
    default's human trials."""
    claims = load()
    p = plan(Config(), claims, quick=False, samples=2)
    names = [s.name for s in p.settings]
    default = names.index("default")
    speed = names.index("automotion.speed=25")
    spread = names.index("human.speed_sd_units=0.0")
    assert p.serves[(speed, "human-td09")] == p.serves[(default, "human-td09")]
    assert p.serves[(speed, "auto-td09")] != p.serves[(default, "auto-td09")]
    assert p.serves[(spread, "auto-td09")] == p.serves[(default, "auto-td09")]
    first = next(i for i, s in enumerate(p.settings) if s.study == "hypotheses")
    assert p.serves[(first, "human-la2")] == p.serves[(default, "human-la2")]
    counts = {s.study: 0 for s in settings(claims, False, 2)}
    for s in p.settings:
        counts[s.study] += 1
    assert counts["latin_hypercube"] == 2
    assert counts["hypotheses"] == int(
        np.prod([len(v) for v in claims.hypotheses["factors"].values()])
    )


def test_tornado_axes_carry_units() -> None:
    """The tornado's estimate axis names the statistic and a known unit."""
    from tests.bench.test_figures import _robustness_figures

    fig = _robustness_figures()["tornado"]
    label = fig.axes[0].get_xlabel()
    assert label.endswith(")") and label.rsplit("(", 1)[1][:-1] in known_units()


def test_tornado_markers_stand_inside_the_axes() -> None:
    """The extreme levels' markers are drawn inside the axis, not on its edge, half cut off."""
    from tests.bench.test_figures import _robustness_figures

    ax = _robustness_figures()["tornado"].axes[0]
    xs = [x for line in ax.get_lines() if line.get_marker() == "o" for x in line.get_xdata()]
    lo, hi = ax.get_xlim()
    pad = 0.02 * (hi - lo)
    assert xs and lo + pad < min(xs) and max(xs) < hi - pad, (lo, hi, min(xs), max(xs))


@pytest.mark.slow
def test_every_range_end_and_level_builds_a_plant() -> None:
    """No value the robustness design can ask for (each range's two ends, each level) makes a
    plant the simulator refuses: a refused one loses that setting's trials (the first run lost
    two samples' to a compliance too soft for the physics step). The ends, and a value just
    inside each (0 is rigid, a valid special case, where 1e-7 m/N is not), stand for the
    Latin-hypercube samples between them."""
    from pavsig_bench.reproduce.robustness import leaves_of
    from pavsig_sim.core.seeding import spawn_rngs
    from pavsig_sim.plant import SimArm

    base = Config()
    for param in load().robustness["parameter"]:
        lo, hi = param.get("range", (None, None))
        inside = (
            ()
            if lo is None or isinstance(lo, int)
            else (lo + 1e-3 * (hi - lo), hi - 1e-3 * (hi - lo))
        )
        for value in (*param.get("range", ()), *inside, *param["levels"]):
            leaves = leaves_of(base, {param["key"]: value})
            cfg = with_values(base, leaves)
            rngs = spawn_rngs(cfg.seed)
            SimArm(cfg, rngs["plant"], rngs["sensors"])  # raises ConfigError if refused


def test_wall_width_cache_gives_the_bisection_s_own_widths() -> None:
    """A cache shared over fractions (as planning shares it) gives each fraction the width a
    fresh bisection gives it, including fractions whose first reaching tick is the same, and
    the contact tick of every width found is checked by the full geometry."""
    base = Config()
    cache: dict = {}
    fractions = [0.3, 0.3001, 0.3004, 0.62, 0.9, 0.3]
    shared = [wall_width(base, f, cache) for f in fractions]
    assert shared == [wall_width(base, f) for f in fractions]
    assert len([k for k in cache if k != "home"]) < len(fractions)  # some shared a tick
    for w in set(shared):
        ArmGeometry.from_config(with_values(base, {"workspace.width_m": w}))
