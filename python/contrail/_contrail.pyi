"""Type stubs of contrail's C++ extension (python/src). Units are SI throughout.

Arrays are float64 numpy arrays; a method of Model takes one state (shape
(n,)) or a batch of B states (shape (B, n)) and returns the same leading shape.
Equation numbers refer to Zhang, He et al., IEEE Access 8 (2020).
"""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
NDArray = npt.NDArray[np.float64]
Progress = Optional[Callable[[Dict[str, Any]], None]]

__version__: str

class Error(RuntimeError):
    """Base of contrail's errors (a one-line message)."""

class ScenarioError(Error, ValueError):
    """Bad input; the message is the CLI's, located FILE:LINE:COL: key.path: what (expected)."""

class NumericalError(Error, ArithmeticError):
    """A numerical procedure failed (an inertia not positive definite, a synthesis)."""

class Model:
    """The nominal model (4) R u = N(q) qdd + C(q, qd) qd + G(q) at the nominal parameters."""

    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def parameters(self) -> Dict[str, float]: ...
    @property
    def parameter_units(self) -> Dict[str, str]: ...
    @property
    def theta(self) -> NDArray: ...
    @property
    def R(self) -> NDArray: ...
    @property
    def coordinate_names(self) -> List[str]: ...
    @property
    def coordinate_units(self) -> List[str]: ...
    @property
    def exact_derivatives(self) -> bool: ...
    def N(self, q: ArrayLike) -> NDArray:
        """Inertia N(q), (n, n) or (B, n, n)."""
    def C(self, q: ArrayLike, qd: ArrayLike) -> NDArray:
        """Coriolis matrix C(q, qd), (n, n) or (B, n, n)."""
    def G(self, q: ArrayLike) -> NDArray:
        """Gravity G(q) = dV/dq, (n,) or (B, n)."""
    def h(self, q: ArrayLike, qd: ArrayLike) -> NDArray:
        """Bias h(q, qd) = C(q, qd) qd + G(q)."""
    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, u: ArrayLike) -> NDArray:
        """qdd = N(q)^-1 (R u - h(q, qd))."""
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray:
        """u = R^-1 (N(q) qdd + h(q, qd))."""
    def inertia_bias_jvp(
        self, q: ArrayLike, qd: ArrayLike, dq: ArrayLike, dqd: ArrayLike
    ) -> Tuple[NDArray, NDArray, NDArray, NDArray]:
        """(N, h, dN, dh): N, h and their derivatives along (dq, dqd)."""
    def forward_dynamics_derivatives(self, q: ArrayLike, qd: ArrayLike, u: ArrayLike) -> Tuple[NDArray, NDArray]:
        """(dFD/dq, dFD/dqd) at fixed u."""
    def energy(self, q: ArrayLike, qd: ArrayLike) -> NDArray:
        """0.5 qd' N(q) qd + V(q) [J]; a 0-d array for one state."""
    def potential_energy(self, q: ArrayLike) -> NDArray:
        """V(q) [J]."""

class Controller:
    """One controller of a scenario with its own workspace (one per thread)."""

    @property
    def name(self) -> str: ...
    @property
    def type(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def traits(self) -> Dict[str, Any]: ...
    def compute(
        self, t: float, q: ArrayLike, qd: ArrayLike, qr: ArrayLike, qrd: ArrayLike, qrdd: ArrayLike
    ) -> NDArray:
        """The input u (n,) at time t [s] for the state (q, qd) and the reference (qr, qrd, qrdd)."""
    def input_jacobian(
        self, t: float, q: ArrayLike, qd: ArrayLike, qr: ArrayLike, qrd: ArrayLike, qrdd: ArrayLike
    ) -> Tuple[NDArray, NDArray, NDArray]:
        """(u, du/dq, du/dqd)."""
    def incremental_gain(self, q: ArrayLike, qd: ArrayLike, u: ArrayLike) -> Optional[NDArray]:
        """K(x, u) (n, 2n) of (16), (21) or (25); None without one."""

class TruePlant:
    """A fresh copy of a scenario's true plant (5), with its own workspace."""

    @property
    def dof(self) -> int: ...
    @property
    def R(self) -> NDArray: ...
    def acceleration(self, t: float, q: ArrayLike, qd: ArrayLike, u: ArrayLike) -> NDArray:
        """qdd = N^(q)^-1 (R u - h^(q, qd) - F^(t, q, qd))."""
    def input(self, t: float, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray:
        """u = R^-1 (N^(q) qdd + h^(q, qd) + F^(t, q, qd))."""
    def inertia(self, t: float, q: ArrayLike) -> NDArray: ...
    def disturbance(self, t: float, q: ArrayLike, qd: ArrayLike) -> NDArray: ...
    def parameters(self, t: float = 0.0) -> Dict[str, float]: ...

class Scenario:
    """A loaded, validated scenario (immutable)."""

    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def yaml(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def controllers(self) -> List[str]: ...
    @property
    def t0(self) -> float: ...
    @property
    def horizon(self) -> float: ...
    @property
    def q0(self) -> NDArray: ...
    @property
    def dq0(self) -> NDArray: ...
    @property
    def uncertainty(self) -> List[Dict[str, Any]]: ...
    @property
    def model(self) -> Model: ...
    def controller(self, name: str) -> Controller: ...
    def true_plant(self) -> TruePlant: ...
    def reference(self, t: float) -> Tuple[NDArray, NDArray, NDArray]: ...

def default_scenario_yaml() -> str: ...
def mujoco_version() -> str: ...
def _load_file(path: str, overrides: Sequence[str]) -> Scenario: ...
def _load_string(yaml: str, source: str, overrides: Sequence[str]) -> Scenario: ...
def _run(
    scenario: Scenario, controllers: Optional[Sequence[str]], threads: int, out: str, figures: bool, progress: Progress
) -> List[Dict[str, Any]]: ...
def _montecarlo(
    scenario: Scenario,
    samples: int,
    seed: int,
    threads: int,
    distribution: str,
    sigma_fraction: float,
    q0_spread: Optional[NDArray],
    dq0_spread: Optional[NDArray],
    first: int,
    count: int,
    envelope: bool,
    progress: Progress,
) -> Dict[str, Any]: ...
def _certify(
    scenario: Scenario,
    out: str,
    samples: Optional[int],
    seed: Optional[int],
    find_region: bool,
    max_scale: float,
    prove: bool,
    progress: Progress,
) -> str: ...
def _tune(
    scenario: Scenario,
    controller: str,
    samples: int,
    seed: int,
    threads: int,
    input_limit: List[float],
    weights: List[float],
    evaluations: int,
    budget_s: float,
    starts: int,
    gains: List[str],
    bounds: List[str],
    out: str,
    figures: bool,
    progress: Progress,
) -> Tuple[str, str]: ...
def _sweep(
    scenario: Scenario,
    grid: List[str],
    samples: int,
    seed: int,
    threads: int,
    out: str,
    resume: bool,
    figures: bool,
    progress: Progress,
) -> bool: ...
def _rate(
    scenario: Scenario, tolerance: float, min_rate: float, max_rate: float, relative_tol: float, progress: Progress
) -> Dict[str, Dict[str, Any]]: ...
