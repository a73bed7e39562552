"""Faults that `pavsig hw emulate --inject KIND@SECONDS` can inject into a running VirtualArm."""

from __future__ import annotations

from typing import Any

from hardware_bridge.dynamixel.protocol1 import ErrorBit
from pavsig_sim.core.errors import ConfigError

FAULT_KINDS = (
    "timeout",
    "checksum",
    "error-bits",
    "shutdown",
    "disconnect-bus",
    "disconnect-sensor",
    "drop-lines",
    "garble-lines",
    "pause-sensor",
    "reset-sensor",
    "overheat",
)


def parse_fault(spec: str) -> tuple[str, float]:
    """'KIND@SECONDS' -> (kind, delay_s)."""
    kind, _, at = spec.partition("@")
    if kind not in FAULT_KINDS:
        raise ConfigError("--inject", "KIND@SECONDS, KIND one of " + " | ".join(FAULT_KINDS), spec)
    try:
        delay = float(at)
    except ValueError:
        raise ConfigError("--inject", "KIND@SECONDS with SECONDS a number", spec) from None
    if not delay >= 0:
        raise ConfigError("--inject", "SECONDS >= 0", spec)
    return kind, delay


def inject(arm: Any, kind: str) -> None:
    """Apply one fault to a running VirtualArm."""
    bus, ard = arm.bus, arm.arduino
    actions = {
        "timeout": lambda: bus.timeouts(1000),
        "checksum": lambda: bus.corrupt(1000),
        # An input-voltage error on the shoulder. It is not in the factory Shutdown mask (36:
        # overheating + overload), so the servo reports it and keeps its torque: the bridge
        # must fault on the report alone. (Overheating would also shut the servo down at its
        # next write, so the fault seen would depend on whether a read or a write came first.)
        "error-bits": lambda: bus.set_error_bits(1, ErrorBit.INPUT_VOLTAGE),
        "shutdown": lambda: bus.shutdown(1),
        "disconnect-bus": bus.disconnect,
        "disconnect-sensor": ard.disconnect,
        "drop-lines": lambda: ard.drop_lines(10),
        "garble-lines": lambda: ard.garble_lines(10),
        "pause-sensor": ard.pause,
        "reset-sensor": ard.reset,
        "overheat": lambda: bus.set_temperature(1, 75),  # past the monitor's margin, not the limit
    }
    actions[kind]()
