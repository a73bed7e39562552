"""The configuration schema (pavsig_sim/core/schema/): every leaf declares its unit and how the
compiled loop treats it, so that a key cannot be added without deciding."""

from __future__ import annotations

import dataclasses

import pytest

from pavsig_sim.core.config import Config, describe_keys, leaf_field, leaves
from pavsig_sim.core.schema import COMPILED, UNITS, _f, declaration_problem


def test_every_leaf_declares_a_unit_and_its_compiled_loop_treatment() -> None:
    """No leaf lacks a doc, a unit from UNITS or one of read | setup | python."""
    problems = {p: declaration_problem(leaf_field(p)) for p in leaves()}
    assert {p: why for p, why in problems.items() if why is not None} == {}


def test_a_leaf_without_declarations_is_refused() -> None:
    """A field made without `_f`, or with a made-up declaration, is named as wrong; `_f`
    itself will not make a leaf without a unit and a compiled-loop treatment."""
    bare = dataclasses.field(default=1.0, metadata={"doc": "a new key (s)"})
    assert "unit" in (declaration_problem(bare) or "")
    no_compiled = dataclasses.field(default=1.0, metadata={"doc": "x", "unit": "s"})
    assert "compiled" in (declaration_problem(no_compiled) or "")
    assert "compiled 'yes'" in (declaration_problem(_f(1.0, "x", unit="s", compiled="yes")) or "")
    assert "unit 'sec'" in (declaration_problem(_f(1.0, "x", unit="sec", compiled="read")) or "")
    kinds = _f("a", "x", unit="", compiled="setup", compiled_choices=("a",))
    assert "only for a leaf the compiled loop reads" in (declaration_problem(kinds) or "")
    with pytest.raises(TypeError, match="compiled"):
        _f(1.0, "x", unit="s")  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="unit"):
        _f(1.0, "x", compiled="read")  # type: ignore[call-arg]


def test_the_section_dataclasses_hold_only_declared_leaves() -> None:
    """Every field of every section (and of Config) is a leaf `declaration_problem` accepts,
    or a section: the check above sees the whole tree."""
    for f in dataclasses.fields(Config):
        value = getattr(Config(), f.name)
        fields = dataclasses.fields(value) if dataclasses.is_dataclass(value) else [f]
        for g in fields:
            assert declaration_problem(g) is None, (f.name, g.name)


def test_config_keys_lists_unit_and_treatment() -> None:
    """describe_keys (``pavsig config keys``) gives each leaf's unit and treatment as declared."""
    keys = {k.path: k for k in describe_keys()}
    assert list(keys) == list(leaves())
    assert keys["plant.backlash_deg"].unit == "deg" and keys["human.pause_s"].unit == "s"
    assert keys["learner.lookahead_mode"].compiled == "read"
    assert {k.compiled for k in keys.values()} <= set(COMPILED)
    assert {k.unit for k in keys.values()} <= set(UNITS)
