"""Grey-box identification and experiment design, as ``flexlink identify`` and
``flexlink excite`` do them, from Python.

    >>> import flexlink
    >>> scn = flexlink.Scenario.from_toml("scenarios/quanser_rfl.toml")
    >>> log = flexlink.excite(scn, signal="prbs", duration_s=10, closed_loop_kp=5)
    >>> start = scn.set("plant.beam.ei", 0.15)
    >>> id = flexlink.identify(log, scenario=start, fit=["plant.beam.ei"])
    >>> id.estimates["plant.beam.ei"], id.std_errors["plant.beam.ei"]
"""

import os

from ._core import Scenario
from ._core import excite as _excite
from ._core import identify_csv as _identify_csv

__all__ = ["excite", "identify"]


def _csv_text(log, what):
    """A log as CSV text: a path (str or os.PathLike), a pandas DataFrame, or a dict of
    equal-length columns (what ``excite`` returns without pandas)."""
    if isinstance(log, (str, os.PathLike)):
        with open(log, encoding="utf-8") as f:
            return f.read(), os.fspath(log)
    if hasattr(log, "to_csv"):
        return log.to_csv(index=False), "a DataFrame"
    if isinstance(log, dict):
        names = list(log)
        rows = zip(*(log[n] for n in names))
        lines = [",".join(names)] + [",".join(repr(float(v)) for v in r) for r in rows]
        return "\n".join(lines) + "\n", "a dict of columns"
    raise TypeError(f"`{what}` must be a path, a pandas DataFrame or a dict of columns, "
                    f"not {type(log).__name__}")


def _scenario(scenario):
    if scenario is None:
        from ._core import default_identify_scenario
        return Scenario.from_toml(default_identify_scenario())
    if isinstance(scenario, Scenario):
        return scenario
    return Scenario.from_toml(scenario)


def identify(log, scenario=None, fit=(), validate=None, columns=None, range=None,
             validate_range=None, windows=1, initial_state="auto", max_evaluations=200,
             criterion="output-error", horizon=None):
    """Fit the keys ``fit`` of ``scenario`` (a ``Scenario``, a path or TOML text; the
    shipped Quanser scenario by default) to ``log`` (a path, a DataFrame or a dict with
    columns ``t``, ``u`` and the scenario's channels; ``columns`` maps other names, e.g.
    ``{"encoder": "theta", "strain": "alpha"}``). Returns an ``Identification`` with
    ``estimates``, ``std_errors``, ``ci95``, ``correlation``, ``fit_percent``,
    ``validation_fit_percent`` (with ``validate``, a second log), ``identifiable``,
    ``converged``, ``scenario`` and ``to_toml()``. ``criterion="prediction-error"``
    fits ``horizon``-step-ahead predictions through the EKF (1 sample by default; for
    closed-loop data) instead of simulations. Raises ``ValueError`` naming the column,
    row or key of bad input."""
    text, source = _csv_text(log, "log")
    vtext = _csv_text(validate, "validate")[0] if validate is not None else None
    if isinstance(fit, str):
        fit = [k for k in fit.split(",") if k.strip()]
    if isinstance(columns, dict):
        columns = ",".join(f"{k}={v}" for k, v in columns.items())
    return _identify_csv(text, _scenario(scenario), list(fit), vtext, columns or "",
                         range, validate_range, windows, initial_state, max_evaluations,
                         source, criterion, horizon)


def excite(scenario, signal="prbs", duration_s=20.0, amplitude=None, band_hz=None,
           closed_loop_kp=None, seed=1):
    """An identification experiment on ``scenario``'s arm (``flexlink excite``): the
    excitation (``prbs``, ``chirp``, ``multisine``) within its limits, simulated on its
    plant and sensors. Returns a pandas DataFrame (a dict without pandas) with columns
    ``t``, ``excitation``, ``u`` (the applied input) and the channels — a log that
    ``identify`` reads as it is."""
    cols = _excite(_scenario(scenario), signal, duration_s, amplitude, band_hz,
                   closed_loop_kp, seed)
    try:
        import pandas
    except ImportError:
        return cols
    return pandas.DataFrame(cols)
