"""flexlink.rig from Python: a server thread and the lockstep emulator over loopback give
Scenario.run()'s trajectory bit for bit; bad addresses are ValueErrors."""

import socket
import threading

import numpy as np
import pytest

import flexlink
from conftest import REPO


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serve_and_emulate_equal_run():
    scn = flexlink.Scenario.from_toml(REPO / "scenarios" / "quanser_rfl.toml")
    addr = f"127.0.0.1:{free_port()}"
    out = {}
    # A patient watchdog: a lockstep loop on a loaded test machine may pause past the
    # scenario's 20 ms.
    server = threading.Thread(
        target=lambda: out.update(flexlink.rig.serve(scn, listen=addr, watchdog_ms=5000)))
    server.start()
    res = flexlink.rig.emulate(scn, controller=addr)
    server.join(timeout=30)
    assert not server.is_alive()
    want = scn.run()
    np.testing.assert_array_equal(res.u, want.u)
    np.testing.assert_array_equal(res.states, want.states)
    assert out["samples"] == len(want.t) and out["stop"] == "the rig ended the experiment"
    assert not out["safety_stop"] and out["rejected"] == 0 and out["repeated"] == 0


def test_bad_addresses_and_flags_are_value_errors():
    scn = flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case3.toml")
    with pytest.raises(ValueError, match="listen"):
        flexlink.rig.serve(scn, listen="nowhere")
    with pytest.raises(ValueError, match="controller"):
        flexlink.rig.emulate(scn, controller="127.0.0.1")
    with pytest.raises(ValueError, match="loss"):
        flexlink.rig.emulate(scn, controller="127.0.0.1:9", loss=0.5)
    with pytest.raises(ValueError, match="watchdog_ms"):
        flexlink.rig.serve(scn, watchdog_ms=0)
