"""Type stubs of flexlink (the Rust core's Python bindings)."""

import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
from . import rig as rig
import numpy.typing as npt

__version__: str

def kernel() -> str:
    """The compiled copy of the numerical kernels in use: "avx2+fma" or "portable"
    (``FLEXLINK_KERNEL=portable`` in the environment before the import pins the
    portable one, bit-identical on every x86-64)."""

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float]]

class RunError(RuntimeError):
    """A run that started but failed."""

    t_s: Optional[float]
    """The simulated time of the failure (s), if known."""
    reason: str

class Scenario:
    """A validated scenario: the CLI's TOML schema, validation and errors."""

    @staticmethod
    def from_toml(path_or_toml_text: Union[str, os.PathLike[str]]) -> "Scenario":
        """From a TOML file or TOML text; ValueError naming the field if invalid."""
    def set(self, key: str, value: Any) -> "Scenario":
        """A new scenario with the dotted key (as ``--set``) set to value, validated."""
    def get(self, key: str) -> Any:
        """The value of the dotted key as written (``"ampc.q_weights[1]"`` for an entry);
        KeyError if the scenario does not set it (its default applies)."""
    def run(self, compare_nominal: bool = False) -> "RunResult":
        """Run the closed loop (GIL released); RunError if it fails."""
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def step_s(self) -> float: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def initial_state(self) -> list[float]: ...

class RunResult:
    """A finished run: float64 arrays, one entry per sample. Every column of
    ``trajectory.csv`` is an attribute (``theta_dot``, ``q_dot``, ``q2``, ``theta_hat``...)."""

    @property
    def columns(self) -> list[str]:
        """The names of trajectory.csv's columns, in order."""
    @property
    def units(self) -> dict[str, Tuple[str, str]]:
        """{name: (unit, meaning)} of every column."""

    @property
    def t(self) -> npt.NDArray[np.float64]: ...
    @property
    def theta(self) -> npt.NDArray[np.float64]: ...
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """The first modal coordinate."""
    @property
    def u(self) -> npt.NDArray[np.float64]: ...
    @property
    def u_nom(self) -> npt.NDArray[np.float64]: ...
    @property
    def u_ism(self) -> npt.NDArray[np.float64]: ...
    @property
    def s(self) -> npt.NDArray[np.float64]: ...
    @property
    def disturbance(self) -> npt.NDArray[np.float64]: ...
    @property
    def tip_deflection(self) -> npt.NDArray[np.float64]: ...
    @property
    def energy(self) -> npt.NDArray[np.float64]: ...
    @property
    def slack(self) -> npt.NDArray[np.float64]: ...
    @property
    def states(self) -> npt.NDArray[np.float64]:
        """samples x states, columns as trajectory.csv (see state_names)."""
    @property
    def state_names(self) -> list[str]: ...
    @property
    def metrics(self) -> dict[str, Any]:
        """The keys and values of metrics.json."""
    @property
    def nominal(self) -> Optional["RunResult"]: ...
    def to_pandas(self) -> Any:
        """A pandas DataFrame (needs pandas)."""
    def __len__(self) -> int: ...

class Plant:
    """The nonlinear flexible link, x_dot = f(x) + g(x) u."""

    @staticmethod
    def from_scenario(scenario: Scenario, model: bool = False) -> "Plant": ...
    @staticmethod
    def paper(damping_ratio: float = 0.045) -> "Plant": ...
    @property
    def n_states(self) -> int: ...
    @property
    def n_modes(self) -> int: ...
    @property
    def state_names(self) -> list[str]: ...
    def dynamics(self, x: ArrayLike, u: float) -> npt.NDArray[np.float64]: ...
    def linearize(
        self, x: ArrayLike, u: float
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(A, B): A is n x n, B is n x 1."""
    def energy(self, x: ArrayLike) -> float: ...
    def tip_deflection(self, x: ArrayLike) -> float: ...

class Controller:
    """A scenario's controller stack, for the user's own loop or rig."""

    @staticmethod
    def from_scenario(scenario: Scenario) -> "Controller": ...
    def step(self, t: float, x: ArrayLike) -> float:
        """The input for the sample starting at t, from the plant's true state at t
        (the scenario's sensors, if any, are simulated on it)."""
    def step_measured(self, t: float, y: ArrayLike) -> float:
        """The input (in input_unit) for the sample starting at t, from the rig's
        measurement y read at t: one value per channel of measurement_names."""
    @property
    def measurement_names(self) -> list[str]:
        """The channels of y, in order ("encoder", "strain", ...); the plant's state
        names when the scenario has no [sensors]."""
    @property
    def input_unit(self) -> str:
        """ "N m" (a torque) or "V" (a motor's voltage)."""
    @property
    def last_command(self) -> dict[str, Any]:
        """u_nom, u_ism, s, slack, constraint_active of the last step."""
    @property
    def parameters(self) -> dict[str, float]:
        """The EKF's estimates of the adapted keys ([estimator] adapt) after the last
        step, {key: estimate}; empty without adapted keys."""
    @property
    def parameter_std(self) -> dict[str, float]:
        """The standard deviations of parameters, {key: std}."""
    def reset_adaptation(self) -> bool:
        """Return the adapted keys' standard deviations to their start before the next
        step (the estimates stay), when the arm is known to have changed. False when
        no key is adapted."""
    def reset(self) -> None: ...

def montecarlo(
    scn: Scenario,
    vary: Mapping[str, Union[Tuple[float, float], str]],
    samples: int = 200,
    seed: int = 1,
    client: Any = None,
    shards: Optional[int] = None,
) -> Any:
    """A pandas DataFrame, one row per draw, the columns of montecarlo.csv."""

def compare(
    controllers: Iterable[Union[str, "os.PathLike[str]"]] = (),
    conditions: Iterable[Union[str, "os.PathLike[str]"]] = (),
    only: bool = False,
) -> Any:
    """A pandas DataFrame, one row per controller × condition, the columns of compare.csv."""

def sweep(
    scenarios: Union[Scenario, str, "os.PathLike[str]", Iterable[Union[Scenario, str, "os.PathLike[str]"]]],
    set: Mapping[str, Union[Sequence[Any], str]],
) -> Any:
    """A pandas DataFrame, one row per scenario × grid point, the columns of sweep.csv."""


class Identification:
    """The result of `identify`: estimates with standard errors, or the reason the data
    do not determine them."""
    @property
    def criterion(self) -> str:
        """What was minimized: "output-error" or "prediction-error"."""
    @property
    def horizon(self) -> Optional[int]:
        """The prediction-error criterion's horizon (samples), None for output error."""
    def residual_bands(self, validation: bool = False) -> Optional[Dict[str, List[Dict[str, Optional[float]]]]]:
        """Where the residual's power lies, per channel: bands `lo_hz`, `hi_hz` (None: to
        Nyquist), `residual_percent`, `measured_percent` (as `identify.json`'s
        `residual_bands`), over the fit or the validation."""
    def spectrum(self, channel: str, validation: bool = False) -> Optional[Dict[str, Any]]:
        """Channel `channel`'s power spectral densities averaged over the windows: numpy
        arrays `frequency_hz`, `residual`, `measured` (unit²/Hz), as `spectrum.csv`."""
    def to_pandas(self, validation: bool = False) -> Any:
        """The log and the model per sample (the columns of `fit.csv`: `t`, then per
        channel `<channel>` and `<channel>_model`), over the fitted windows or, with
        `validation=True`, the validation's. Needs pandas."""
    @property
    def delay_samples(self) -> Optional[int]:
        """The input delay chosen when `controller.delay_samples` was fitted (profiled
        over 0..=10 samples), else None."""
    @property
    def keys(self) -> list[str]: ...
    @property
    def estimates(self) -> dict[str, float]: ...
    @property
    def std_errors(self) -> Optional[dict[str, float]]: ...
    @property
    def ci95(self) -> Optional[dict[str, Tuple[float, float]]]: ...
    @property
    def correlation(self) -> Optional[list[list[float]]]: ...
    @property
    def fit_percent(self) -> dict[str, float]: ...
    @property
    def validation_fit_percent(self) -> Optional[dict[str, float]]: ...
    @property
    def residual_rms(self) -> dict[str, float]: ...
    @property
    def identifiable(self) -> bool: ...
    @property
    def unidentifiable_reason(self) -> Optional[str]: ...
    @property
    def converged(self) -> bool: ...
    @property
    def iterations(self) -> int: ...
    @property
    def cost(self) -> float: ...
    @property
    def condition_number(self) -> float: ...
    @property
    def scenario(self) -> Scenario: ...
    def to_toml(self) -> str: ...

def identify(
    log: Any,
    scenario: Union[Scenario, str, os.PathLike, None] = None,
    fit: Union[Sequence[str], str] = (),
    validate: Any = None,
    columns: Union[Mapping[str, str], str, None] = None,
    range: Optional[Tuple[float, float]] = None,
    validate_range: Optional[Tuple[float, float]] = None,
    windows: int = 1,
    initial_state: str = "auto",
    max_evaluations: int = 200,
    criterion: str = "output-error",
    horizon: Optional[int] = None,
) -> Identification:
    """Fit the keys `fit` of `scenario` to `log` (a path, DataFrame or dict of columns
    `t`, `u` and the channels) by output error, or with `criterion="prediction-error"`
    by `horizon`-step-ahead predictions through the EKF; see `flexlink identify`."""

def excite(
    scenario: Union[Scenario, str, os.PathLike, None],
    signal: str = "prbs",
    duration_s: float = 20.0,
    amplitude: Optional[float] = None,
    band_hz: Optional[Tuple[float, float]] = None,
    closed_loop_kp: Optional[float] = None,
    seed: int = 1,
) -> Any:
    """An identification experiment simulated on the scenario's arm: a DataFrame (dict
    without pandas) with `t`, `excitation`, `u` and the channels."""

class Tuned:
    """The outcome of `tune`: the best candidate, the start and the history."""
    scenario: Scenario
    params: Dict[str, float]
    objective: float
    feasible: bool
    metrics: Dict[str, Optional[Dict[str, Any]]]
    start_params: Dict[str, float]
    start_objective: float
    history: Any
    nearby: Dict[str, Any]
    def to_toml(self) -> str: ...

def tune(
    spec: Union[str, os.PathLike],
    budget: int = 200,
    seed: int = 1,
    client: Any = None,
) -> Tuned:
    """Search the spec's [[param]] keys with CMA-ES (`flexlink tune`), locally or on a
    dask.distributed client; the same result either way for the same seed."""
