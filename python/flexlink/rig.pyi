from typing import Any, Optional

from . import RunResult, Scenario

def serve(
    scenario: Scenario,
    listen: str = "127.0.0.1:9870",
    peer: Optional[str] = None,
    duration_s: Optional[float] = None,
    watchdog_ms: Optional[int] = None,
    wait_s: int = 600,
) -> dict[str, Any]: ...
def emulate(
    scenario: Scenario,
    controller: str,
    lockstep: bool = True,
    duration_s: Optional[float] = None,
    loss: float = 0.0,
    latency_us: int = 0,
    seed: int = 1,
) -> RunResult: ...
