"""Sweeps warn about swept keys no run reads ("has no effect"), measured on the simulator."""

from __future__ import annotations

import pytest

from pavsig_bench.sweep.effects import idle_keys, keys_read
from pavsig_sim.core.config import Config, leaves, with_values
from tests.bench.test_compare import pavsig

HUMAN_GTD = {"operator.kind": "human", "learner.kind": "gtd"}


def test_what_a_run_reads_depends_on_its_operator_and_learner() -> None:
    """Automotion with TD reads no human.* and no gtd_* key; the human operator with GTD reads
    every human.* key and no automotion.* key or TD step size; the plant and loop timing are
    read either way."""
    auto_td = keys_read(Config())
    assert not {k for k in auto_td if k.startswith("human.")}
    assert "learner.gtd_beta" not in auto_td and "learner.td_alpha" in auto_td
    assert {"automotion.speed", "plant.backlash_deg", "timing.loop_period_s"} <= auto_td
    human_gtd = keys_read(with_values(Config(), HUMAN_GTD))
    assert {k for k in leaves() if k.startswith("human.")} <= human_gtd
    assert "automotion.speed" not in human_gtd and "learner.td_alpha" not in human_gtd
    assert {"learner.gtd_beta", "plant.backlash_deg"} <= human_gtd


def test_a_key_read_only_later_counts_because_its_section_is_kept(monkeypatch) -> None:
    """human.pause_s is read only at a leg's start, after the probe's few ticks; it counts
    because the human operator keeps its section. The record's flush interval counts when
    the run writes a record; on the Python loop only then (the compiled loop hands its rows
    to any sink in blocks of that interval)."""
    assert "human.pause_s" in keys_read(with_values(Config(), HUMAN_GTD))
    assert "record.flush_interval_s" in keys_read(Config(), records=True)
    monkeypatch.setenv("PAVSIG_LOOP", "python")
    assert "record.flush_interval_s" not in keys_read(Config())


def test_idle_keys_are_those_no_point_reads() -> None:
    """A key counts as effective if any point of the sweep reads it."""
    points = [{"operator.kind": "automotion"}, {"operator.kind": "human"}]
    keys = ["operator.kind", "human.audio_delay_s", "learner.gtd_beta"]
    assert idle_keys(Config(), points, keys) == ["learner.gtd_beta"]
    assert idle_keys(Config(), [{}], ["human.audio_delay_s"]) == ["human.audio_delay_s"]


@pytest.mark.slow
def test_sweep_of_a_key_with_no_effect_warns_and_strict_refuses(tmp_path) -> None:
    """`pavsig sweep --grid human.audio_delay_s=0.03,0.3` with the default automotion operator
    prints one stderr line naming the key with "has no effect"; with --strict it exits 2
    before any trial and writes nothing."""
    strict = pavsig(
        "sweep", "--grid", "human.audio_delay_s=0.03,0.3", "--out", tmp_path / "s", "--strict"
    )
    assert strict.returncode == 2
    lines = strict.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pavsig: error: human.audio_delay_s has no")
    assert "has no effect" in lines[0] and not (tmp_path / "s").exists()

    tiny = ["--seeds", "1", "--set", "trial.motions=1", "--set", "trial.max_time_s=5", "--quiet"]
    warned = pavsig(
        "sweep", "--grid", "human.audio_delay_s=0.03,0.3", *tiny, "--out", tmp_path / "w"
    )
    assert warned.returncode == 0, warned.stderr
    notes = [ln for ln in warned.stderr.splitlines() if "has no effect" in ln]
    assert len(notes) == 1 and notes[0].startswith("pavsig: warning: human.audio_delay_s")

    human = pavsig("sweep", "--grid", "human.audio_delay_s=0.03,0.3", *tiny,
                   "--set", "operator.kind=human", "--out", tmp_path / "h", "--strict")  # fmt: skip
    assert human.returncode == 0 and "has no effect" not in human.stderr, human.stderr


def test_calibrate_warns_about_a_fitted_key_with_no_effect(tmp_path) -> None:
    """Fitting human.audio_delay_s to an automotion record warns that it has no effect."""
    from pavsig_sim.loop.run import simulate

    target = tmp_path / "t"
    simulate(with_values(Config(), {"trial.motions": 2, "seed": 3}), target)
    fit = ["--fit", "human.audio_delay_s", "--points", "2", "--rounds", "1", "--seeds", "1"]
    ran = pavsig("calibrate", target, *fit, "--quiet", "--out", tmp_path / "f.toml")
    assert ran.returncode == 0, ran.stderr
    notes = [ln for ln in ran.stderr.splitlines() if "has no effect" in ln]
    assert len(notes) == 1 and notes[0].startswith("pavsig: warning: human.audio_delay_s")


@pytest.mark.slow
def test_the_probe_runs_on_the_loop_the_run_takes(monkeypatch) -> None:
    """A point the compiled loop covers is probed on it and reads what the Python loop's
    probe reads; a point with a leaf the compiled loop does not implement is probed on the
    Python loop, where that leaf is read (the schema's declarations decide both)."""
    from pavsig_bench.sweep.effects import loop_of, probe
    from pavsig_sim.loop import fast

    if fast.unavailable() is not None:
        assert loop_of(Config()) == "python"
        return
    reads, loop = probe(Config())
    assert loop == loop_of(Config()) == "compiled"
    learned = with_values(Config(), {"learner.lookahead_mode": "learned"})
    learned_reads, learned_loop = probe(learned)
    assert learned_loop == loop_of(learned) == "compiled"
    assert "learner.position_alpha" in learned_reads and "learner.position_alpha" not in reads
    family = with_values(Config(), {"learner.kind": "tdrc"})  # no compiled twin
    family_reads, family_loop = probe(family)
    assert family_loop == loop_of(family) == "python"
    assert "learner.beta" in family_reads and "learner.beta" not in reads
    for kind in ({}, HUMAN_GTD):
        cfg = with_values(Config(), kind)
        on_compiled = probe(cfg)[0]
        with monkeypatch.context() as m:
            m.setenv("PAVSIG_LOOP", "python")
            on_python, loop = probe(cfg)
        assert loop == "python" and on_compiled - {"record.flush_interval_s"} == on_python
