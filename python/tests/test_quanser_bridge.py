"""The Quanser HIL bridge (`python/examples/quanser_bridge.py`) against a stand-in
`quanser.hardware` with the same call signatures that plays flexlink's plant (the real
API cannot be installed here): the loop closes and settles, the card's watchdog is armed
and stopped, the amplifier is zeroed at the end, and a card that stops sampling ends the
loop with the amplifier at zero."""

import importlib.util
import math
import os
import sys

import pytest

import flexlink

HERE = os.path.dirname(__file__)
ROOT = os.path.join(HERE, "..", "..")
sys.path.insert(0, os.path.join(HERE, "standin"))
hardware = pytest.importorskip("quanser.hardware")  # the stand-in, from standin/


def load_bridge():
    spec = importlib.util.spec_from_file_location(
        "quanser_bridge", os.path.join(ROOT, "python", "examples", "quanser_bridge.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_bridge_closes_the_loop_and_settles():
    scn = flexlink.Scenario.from_toml(os.path.join(ROOT, "scenarios", "quanser_rfl.toml"))
    hardware.HIL.scenario = scn
    hardware.HIL.stop_after = None
    bridge = load_bridge()
    log = bridge.run(scn, gauge_rad_per_v=1 / hardware.HIL.gauge_v_per_rad, duration_s=4.0,
                     hil=hardware)
    assert log["stop"] == "duration" and len(log["t"]) == 2000
    target = math.pi / 4
    # Settled: the last second within 2 % of the 45° move (the encoder's count is 0.1 %).
    tail = log["encoder"][-500:]
    assert all(abs(th - target) < 0.02 * target for th in tail), (min(tail), max(tail))
    assert max(abs(u) for u in log["u"]) <= 10.0
    calls = [c[0] for c in hardware.HIL.last.calls]
    for name in ["open", "watchdog_set_analog_expiration_state", "watchdog_start",
                 "task_create_reader", "task_start", "task_stop", "task_delete",
                 "watchdog_stop", "close"]:
        assert name in calls, name
    assert calls.index("watchdog_start") < calls.index("task_start")
    # The amplifier is zeroed before the watchdog is let go and the card closed.
    last_write = max(i for i, c in enumerate(hardware.HIL.last.calls) if c[0] == "write_analog")
    assert hardware.HIL.last.calls[last_write][1] == 0.0
    assert last_write < calls.index("watchdog_stop") < calls.index("close")


def test_a_card_that_stops_sampling_ends_the_loop_with_the_amplifier_at_zero():
    scn = flexlink.Scenario.from_toml(os.path.join(ROOT, "scenarios", "quanser_rfl.toml"))
    hardware.HIL.scenario = scn
    hardware.HIL.stop_after = 300
    try:
        log = load_bridge().run(scn, gauge_rad_per_v=1 / hardware.HIL.gauge_v_per_rad,
                                duration_s=4.0, hil=hardware)
    finally:
        hardware.HIL.stop_after = None
    assert log["stop"] == "the card stopped sampling" and len(log["t"]) == 300
    assert hardware.HIL.last.volts_out == 0.0


def test_the_bridge_refuses_a_missing_calibration():
    scn = flexlink.Scenario.from_toml(os.path.join(ROOT, "scenarios", "quanser_rfl.toml"))
    with pytest.raises(ValueError, match="gauge_rad_per_v"):
        load_bridge().run(scn, hil=hardware)
