"""flexlink.rig: the scenario's controller served to a rig over the rig protocol
(``docs/rig-protocol.md``), and the scenario's plant played as a rig — what
``flexlink rig`` and ``flexlink emulate`` do, from Python.

    >>> import threading, flexlink
    >>> scn = flexlink.Scenario.from_toml("scenarios/quanser_rfl.toml")
    >>> server = threading.Thread(target=flexlink.rig.serve, args=(scn,),
    ...                           kwargs={"listen": "127.0.0.1:9871"})
    >>> server.start()
    >>> res = flexlink.rig.emulate(scn, controller="127.0.0.1:9871")   # lockstep: = scn.run()
    >>> server.join()
"""

from ._core import emulate_rig as _emulate_rig
from ._core import serve as _serve

__all__ = ["emulate", "serve"]


def serve(scenario, listen="127.0.0.1:9870", peer=None, duration_s=None, watchdog_ms=None,
          wait_s=600):
    """Answer a rig's measurement packets with ``scenario``'s controller until the rig ends
    the experiment, ``duration_s`` is reached, the watchdog or a ``[safety]`` limit (the
    rig's sample period included) stops it, Ctrl-C, or no rig comes within ``wait_s``
    seconds (0: wait for ever). ``watchdog_ms=None``: the scenario's
    ``[safety] watchdog_samples``, else 20 ms in whole samples. Returns a dict: ``stop``,
    ``safety_stop``, ``samples``, ``rejected``, ``foreign``, ``lost``, ``repeated``,
    ``local`` and per answered sample ``t``, ``u``, ``compute_us``."""
    return _serve(scenario, listen, peer, duration_s, watchdog_ms, wait_s)


def emulate(scenario, controller, lockstep=True, duration_s=None, loss=0.0, latency_us=0, seed=1):
    """Play ``scenario``'s plant as a rig against the controller at ``controller``
    ("HOST:PORT"). With ``lockstep`` the ``RunResult`` equals ``scenario.run()`` bit for
    bit; otherwise the rig runs on the wall clock (``loss``, ``latency_us``)."""
    return _emulate_rig(scenario, controller, lockstep, duration_s, loss, latency_us, seed)
