"""Type stubs of ``rpr3.ident``, the identification submodule of rpr3's compiled core."""

from collections.abc import Callable
from typing import Literal, final

import numpy as np
import numpy.typing as npt

# The pure-Python helper: its signature and docstring are the module's own (rpr3/_ident.py).
from ._ident import track_pendulum as track_pendulum
from ._rpr3 import IdentificationError as IdentificationError
from ._rpr3 import Robot

__all__ = [
    "BaseParameters",
    "Excitation",
    "Identification",
    "IdentificationError",
    "LinearizingController",
    "Pendulum",
    "PendulumObservability",
    "PendulumReconstruction",
    "PendulumTrajectory",
    "Regressor",
    "base_parameters",
    "design_excitation",
    "identify",
    "parameter_values",
    "pendulum_observability",
    "reconstruct_pendulum",
    "regressor",
    "savgol",
    "track_pendulum",
]

_F64 = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike

@final
class PendulumObservability:
    """The observability study of the pendulum's augmented system at one point."""

    @property
    def matrix(self) -> _F64:
        """The codistribution's generators, one row per Lie derivative, (rows, n)."""
    @property
    def rows(self) -> list[str]:
        """The rows' names: "dh", "dLfh", "dLf2h", "dLgLfh", …."""
    @property
    def singular_values(self) -> _F64:
        """Singular values of ``matrix``, decreasing."""
    @property
    def rank(self) -> int:
        """Rank of ``matrix`` to the tolerance."""
    @property
    def kernel(self) -> _F64:
        """Orthonormal basis of the kernel, as columns, (n, n - rank)."""
    @property
    def input_matrix(self) -> _F64:
        """∂(y, ẏ, …, y⁽ⁿ⁻¹⁾)/∂ξ at the given input (τ, τ̇, τ̈), (n, n)."""
    @property
    def input_singular_values(self) -> _F64:
        """Singular values of ``input_matrix``."""
    @property
    def input_rank(self) -> int:
        """Rank of ``input_matrix``."""
    @property
    def input_kernel(self) -> _F64:
        """Kernel basis of ``input_matrix``, as columns."""
    @property
    def minors(self) -> _F64 | None:
        """Linear parametrisation: (det D11, det D21, det D31); None for the physical one."""
    @property
    def tolerance(self) -> float:
        """The relative rank tolerance used."""

@final
class PendulumTrajectory:
    """A simulated pendulum run."""

    @property
    def t(self) -> _F64:
        """Time (N,)."""
    @property
    def theta(self) -> _F64:
        """The angle θ (N,), rad."""
    @property
    def theta_dot(self) -> _F64:
        """The angular rate θ̇ (N,), rad/s."""
    @property
    def theta_ddot(self) -> _F64:
        """The angular acceleration θ̈ (N,), rad/s²."""
    @property
    def torque(self) -> _F64:
        """The torque τ applied (N,), N·m."""
    def __len__(self) -> int:
        """Return len(self)."""

@final
class Pendulum:
    """The report's one-link pendulum τ = π1·θ̈ + π2·cos θ."""

    def __new__(cls, pi1: float, pi2: float) -> Pendulum:
        """From the linear parameters π1 > 0 (kg·m²), π2 (N·m). Raises ValueError for π1 ≤ 0
        or a non-finite value."""
    @staticmethod
    def physical(mass: float, distance: float, inertia: float, gravity: float = 9.81) -> Pendulum:
        """From mass m > 0 (kg), centre-of-mass distance d (m), inertia I_z1 ≥ 0 (kg·m²) and
        gravity g (m/s²): π1 = m·d² + I_z1, π2 = m·g·d. Raises ValueError for m ≤ 0,
        I_z1 < 0, m·d² + I_z1 = 0 or a non-finite value."""
    @property
    def pi1(self) -> float:
        """π1 = m·d² + I_z1."""
    @property
    def pi2(self) -> float:
        """π2 = m·g·d."""
    def acceleration(self, theta: float, tau: float) -> float:
        """θ̈ = (τ − π2·cos θ)/π1 (rad/s²) at θ (rad) under τ (N·m). Raises ValueError for an
        argument that is not finite or exceeds 1e15 in magnitude, NumericalError if the result
        is not finite."""
    def torque(self, theta: float, theta_ddot: float) -> float:
        """τ = π1·θ̈ + π2·cos θ (N·m) at θ (rad) and θ̈ (rad/s²). Raises ValueError for an
        argument that is not finite or exceeds 1e15 in magnitude, NumericalError if the result
        is not finite."""
    def simulate(
        self,
        theta0: float,
        theta_dot0: float = 0.0,
        torque: float | Callable[[float, float, float], float] | None = None,
        duration: float = 10.0,
        dt: float = 1e-3,
    ) -> PendulumTrajectory:
        """Simulate from (θ0 rad, θ̇0 rad/s) under ``torque`` (N·m): a number (default 0) or a
        callable (t, θ, θ̇) → τ (called at every RK4 stage), for ``duration`` seconds with
        step ``dt`` seconds. Returns a PendulumTrajectory. Raises ValueError for bad
        settings or a torque that is neither a number nor a callable; an exception raised by
        the callable propagates unchanged; a non-finite state raises SimulationError."""

@final
class LinearizingController:
    """Input–state linearisation τ = π2·cos θ + π1·v."""

    def __new__(cls, model: Pendulum, a1: float, a0: float) -> LinearizingController:
        """With the model ``model`` (a Pendulum) and gains a1 > 0 (1/s), a0 > 0 (1/s²). Raises
        ValueError for a gain that is not positive and finite."""
    @property
    def model(self) -> tuple[float, float]:
        """The model's (π1, π2)."""
    @property
    def a1(self) -> float:
        """The gain a1 (1/s) on the rate error θ̇ − ż_d."""
    @property
    def a0(self) -> float:
        """The gain a0 (1/s²) on the error θ − z_d."""
    def torque(
        self, theta: float, theta_dot: float, reference: tuple[float, float, float]
    ) -> float:
        """The torque τ (N·m) at (θ rad, θ̇ rad/s) for the reference (z_d, ż_d, z̈_d). Raises
        ValueError for an argument that is not finite or exceeds 1e15 in magnitude,
        NumericalError if the torque is not finite."""
    def error_response(self, e0: float, e0_dot: float, t: float) -> tuple[float, float]:
        """The closed-form (z̃(t), z̃̇(t)) of z̃̈ + a1·z̃̇ + a0·z̃ = 0 from (e0, e0_dot) at time
        ``t`` (s). Raises ValueError for an argument that is not finite or exceeds 1e15 in
        magnitude, NumericalError if the response is not finite."""

@final
class PendulumReconstruction:
    """The algebraic reconstruction of (π1, π2) over a record."""

    @property
    def index(self) -> npt.NDArray[np.int64]:
        """Indices of the valid samples (M,)."""
    @property
    def t(self) -> _F64:
        """Their times (M,)."""
    @property
    def pi1(self) -> _F64:
        """π1 at the valid samples (M,)."""
    @property
    def pi2(self) -> _F64:
        """π2 at the valid samples (M,)."""
    @property
    def valid(self) -> npt.NDArray[np.bool_]:
        """Per input sample, whether it is valid (N,) bool."""
    @property
    def denominator(self) -> _F64:
        """Per input sample, D = ÿ·ẏ·sin y + y⃛·cos y (N,)."""
    @property
    def derivatives(self) -> _F64:
        """Smoothed y and its derivatives ẏ, ÿ, y⃛, (4, N)."""
    @property
    def tau_dot(self) -> _F64:
        """τ̇ per input sample (N,)."""
    @property
    def median(self) -> tuple[float, float] | None:
        """Median of the pointwise estimates (π1, π2), or None when no sample is valid."""
    @property
    def least_squares(self) -> tuple[float, float] | None:
        """Least squares of π1·ÿ + π2·cos y = τ, or None when not exciting."""

@final
class Regressor:
    """The 3-RPR regressor at one state or a batch."""

    @property
    def matrix(self) -> _F64:
        """Y: τ = Y·π + offset; (3, p), or (N, 3, p) for a batch."""
    @property
    def platform_matrix(self) -> _F64:
        """Y_x: J_Aᵀτ = Y_x·π + platform_offset; (3, p) or (N, 3, p)."""
    @property
    def offset(self) -> _F64:
        """The known forces J_A⁻ᵀ·k_x (friction from the description when not estimated); (3,)
        or (N, 3).
        """
    @property
    def platform_offset(self) -> _F64:
        """k_x; (3,) or (N, 3)."""
    @property
    def parameter_names(self) -> list[str]:
        """The parameters' names (p)."""

@final
class BaseParameters:
    """The identifiable combinations β = K·π."""

    @property
    def parameter_names(self) -> list[str]:
        """The full parameters' names (p)."""
    @property
    def names(self) -> list[str]:
        """The base parameters as expressions, e.g. "m2_1 + 0.01·I_E" (r)."""
    @property
    def base(self) -> npt.NDArray[np.int64]:
        """Indices of the independent columns (r,)."""
    @property
    def dependent(self) -> npt.NDArray[np.int64]:
        """Indices of the dependent columns (p − r,)."""
    @property
    def combination(self) -> _F64:
        """K, (r, p): β = K·π."""
    @property
    def rank(self) -> int:
        """The rank r."""
    @property
    def condition_number(self) -> float:
        """Condition number of the equilibrated independent columns."""
    @property
    def singular_values(self) -> _F64:
        """Singular values of the whole equilibrated stacked regressor (p,), decreasing."""
    def apply(self, pi: _ArrayLike) -> _F64:
        """β = K·π for a full parameter vector (p,). Raises ValueError for a vector of another
        length or with a non-finite entry, NumericalError if β is not finite."""

@final
class Excitation:
    """A periodic exciting trajectory."""

    @property
    def center(self) -> _F64:
        """The centre pose (3,)."""
    @property
    def period(self) -> float:
        """The period T."""
    @property
    def sine(self) -> _F64:
        """Sine coefficients A_k, (K, 3)."""
    @property
    def cosine(self) -> _F64:
        """Cosine coefficients B_k, (K, 3)."""
    @property
    def condition_number(self) -> float:
        """The condition number reached."""
    @property
    def evaluations(self) -> int:
        """Objective evaluations spent."""
    def evaluate(self, t: _ArrayLike) -> tuple[_F64, _F64, _F64]:
        """(pose, velocity, acceleration) at t: (3,) each for a number, (N, 3) for (N,).
        Raises ValueError for ``t`` of more than one dimension or a non-finite time."""

@final
class Identification:
    """An identification result."""

    @property
    def values(self) -> _F64:
        """The base parameters' estimate (r,): constrained if ``physical``, else least squares."""
    @property
    def names(self) -> list[str]:
        """Their names (expressions in the parameters)."""
    @property
    def covariance(self) -> _F64:
        """Covariance of the least-squares estimate σ²(W_BᵀW_B)⁻¹, (r, r)."""
    @property
    def consistent(self) -> bool:
        """Whether ``values`` is physically consistent."""
    @property
    def physical(self) -> bool:
        """Whether ``values`` is the constrained estimate."""
    @property
    def parameters(self) -> _F64 | None:
        """A full consistent parameter vector reproducing ``values`` (p,), or None."""
    @property
    def parameter_names(self) -> list[str]:
        """The full parameters' names (p)."""
    @property
    def combination(self) -> _F64:
        """K, (r, p): β = K·π."""
    @property
    def ols(self) -> _F64:
        """The ordinary least-squares estimate (r,)."""
    @property
    def ols_consistent(self) -> bool:
        """Whether it is consistent."""
    @property
    def ols_margin(self) -> float:
        """The constraints' best relative margin for the least squares (< 0: inconsistent)."""
    @property
    def constrained(self) -> _F64:
        """The constrained estimate (r,)."""
    @property
    def noise(self) -> float:
        """The force noise deviation used for the covariance."""
    @property
    def residual_rms(self) -> float:
        """RMS force residual of ``values``."""
    @property
    def rank(self) -> int:
        """The rank r."""
    @property
    def condition_number(self) -> float:
        """Condition number of the equilibrated independent columns."""
    @property
    def samples(self) -> int:
        """Samples used."""
    def predict(self, pose: _ArrayLike, velocity: _ArrayLike, acceleration: _ArrayLike) -> _F64:
        """Predicted forces: (3,) for one state, (N, 3) for a batch. Raises ValueError for a bad
        shape or value (naming the argument), an rpr3.Error subclass where the model cannot be
        evaluated at a state."""

def pendulum_observability(
    xi: _ArrayLike,
    tau: float = 1.0,
    tau_dot: float = 0.0,
    parametrization: Literal["linear", "physical"] = "linear",
    autonomous: bool = False,
    *,
    tau_ddot: float = 0.0,
    gravity: float = 9.81,
    order: int | None = None,
    tol: float = 1e-9,
) -> PendulumObservability:
    """The observability codistribution of the pendulum's augmented system at ``xi``.

    ``parametrization="linear"``: ``xi = (π1, π2, θ, θ̇)``; ``"physical"``:
    ``xi = (m, d, I_z1, θ, θ̇)`` with ``gravity`` (m/s²) known. The rows of ``matrix`` are the
    differentials of the report's Lie derivatives — linear ``dh, dL_f h, dL_f²h, dL_gL_f h,
    dL_f³h`` (eq. 5.6), physical those and ``dL_f⁴h, dL_gL_f³h`` (eq. 5.8) — or, with
    ``order=k``, of every Lie word in ``f`` and ``g`` of length ≤ k. ``autonomous=True``
    (``τ ≡ 0``) keeps the drift's words only. ``rank`` counts singular values above
    ``tol·σ_max``; ``kernel`` holds an orthonormal basis of the indistinguishable directions
    as columns. ``input_matrix`` is ``∂(y, ẏ, …, y⁽ⁿ⁻¹⁾)/∂ξ`` along the input ``(tau,
    tau_dot, tau_ddot)`` (N·m, N·m/s, N·m/s²) — the Jacobian the algebraic reconstruction
    inverts, with ``det = τ·det D31 + τ̇·det D11`` in the linear case; ``minors`` are the
    report's ``(det D11, det D21, det D31)``. Returns a PendulumObservability. Raises
    ValueError for a ``xi`` of the wrong length or not finite, an unknown parametrization,
    an ``order`` out of range or a ``tol`` outside (0, 1).
    """

def reconstruct_pendulum(
    t: _ArrayLike,
    y: _ArrayLike,
    tau: _ArrayLike,
    tau_dot: _ArrayLike | None = None,
    *,
    window: int = 31,
    order: int = 5,
    mask_tolerance: float = 0.05,
    trim_edges: bool = True,
) -> PendulumReconstruction:
    """Reconstruct ``(π1, π2)`` over a uniformly sampled record of ``y = θ`` (rad) and ``τ``
    (N·m), ``t`` (s), each (N,).

    ``π1 = (τ·ẏ·sin y + τ̇·cos y)/D``, ``π2 = (τ·y⃛ − τ̇·ÿ)/D``, ``D = ÿ·ẏ·sin y + y⃛·cos y``
    (docs/model.md §9's corrected form), the derivatives by Savitzky–Golay (``window`` odd,
    polynomial ``order`` ≥ 3); ``τ̇`` is ``tau_dot`` or the filter's derivative of ``tau``.
    Samples with ``|D| ≤ mask_tolerance·max|D|`` (or at the round-off floor) and, with
    ``trim_edges``, the first and last ``window // 2`` are masked: the result's ``pi1``,
    ``pi2``, ``t``, ``index`` hold the valid samples only and ``valid`` the mask — no NaN is
    returned. ``median`` and ``least_squares`` (of ``π1·ÿ + π2·cos y = τ``) summarise the
    run, or are None when the record holds no information. Returns a PendulumReconstruction.
    Raises ValueError for series of unequal lengths, non-uniform or non-finite samples, or a
    bad window/order.
    """

def savgol(y: _ArrayLike, dt: float, window: int, order: int, derivative: int = 0) -> _F64:
    """Savitzky–Golay smoothing (``derivative=0``) or the ``derivative``-th derivative of a
    series ``y`` (N,) sampled every ``dt`` seconds (the ends from off-centre fits, like
    scipy's ``mode="interp"``): (N,), in y's units per second to the ``derivative``. Raises
    ValueError for an even or too short ``window``, ``order`` ≥ ``window``, a ``derivative``
    above ``order``, a ``dt`` not > 0 or a non-finite ``y``.
    """

def regressor(
    robot: Robot,
    pose: _ArrayLike,
    velocity: _ArrayLike,
    acceleration: _ArrayLike,
    *,
    shared: bool = False,
    friction: bool = False,
) -> Regressor:
    """The regressor at one state ((3,) pose, velocity, acceleration: ``matrix`` is (3, p)) or
    a batch ((N, 3) each: (N, 3, p)): ``τ = Y·π + offset`` (N) and ``J_Aᵀτ = Y_x·π +
    platform_offset`` (N, N, N·cm), with ``parameter_names``. ``shared``: one set of leg
    parameters; ``friction``: the viscous friction coefficients are parameters (otherwise the
    robot's are in the offset). Returns a Regressor. Raises ValueError for bad shapes or
    non-finite states, SingularityError where ``J_A`` is singular (the batch row named).
    """

def parameter_values(
    robot: Robot, *, shared: bool = False, friction: bool = False
) -> tuple[list[str], _F64]:
    """The parameter names and the values (p,) of ``robot``'s description, in the units of
    ``Robot.parameters``. Raises ValueError with ``shared`` when the legs are not identical.
    """

def base_parameters(
    robot: Robot,
    poses: _ArrayLike,
    velocities: _ArrayLike,
    accelerations: _ArrayLike,
    *,
    shared: bool = False,
    friction: bool = False,
    tol: float = 1e-8,
) -> BaseParameters:
    """The identifiable combinations ``β = K·π`` of the parameters over the states (``poses``,
    ``velocities``, ``accelerations``, (N, 3) each): the stacked regressor's columns,
    equilibrated, are kept in order when independent to ``tol``; ``names`` are the
    combinations (e.g. ``"m2_1 + 0.01·I_E"``), with ``rank`` and ``condition_number``.
    Returns a BaseParameters. Raises ValueError for bad shapes or a ``tol`` outside (0, 1),
    SingularityError at a singular state, IdentificationError when no state excites a
    parameter.
    """

def design_excitation(
    robot: Robot,
    *,
    shared: bool = False,
    friction: bool = False,
    harmonics: int = 2,
    period: float = 10.0,
    samples: int = 100,
    iterations: int = 400,
    stroke_margin: float = 0.1,
    min_measure: float = 0.2,
    seed: int = 1,
) -> Excitation:
    """A periodic trajectory ``x(t) = c + Σ_k A_k sin(kωt) + B_k cos(kωt)`` (``harmonics``
    terms, ``period`` seconds) around the home pose minimising the condition number of the
    stacked regressor over ``samples`` points of a period (``iterations`` of a seeded
    search, ``seed``), every leg inside its stroke (``stroke_margin`` of it kept free at both
    ends) and ``J_A`` away from singular (its conditioning above ``min_measure``).
    ``Excitation.evaluate(t)`` gives ``(pose, velocity, acceleration)``. Raises ValueError
    for settings out of range, IdentificationError when no trajectory meets the bounds.
    """

def identify(
    robot: Robot,
    t: _ArrayLike,
    pose: _ArrayLike,
    force: _ArrayLike,
    velocity: _ArrayLike | None = None,
    acceleration: _ArrayLike | None = None,
    physical: bool = True,
    noise: float | None = None,
    *,
    shared: bool = False,
    friction: bool = False,
    window: int = 21,
    order: int = 5,
    tol: float = 1e-8,
    consistency_tol: float = 1e-6,
) -> Identification:
    """Identify the base parameters from a uniformly sampled record: ``t`` (N,) seconds,
    ``pose`` and ``force`` (N, 3), and ``velocity``/``acceleration`` (N, 3) or None (then
    Savitzky–Golay of the poses, ``window``/``order``, dropping ``window // 2`` samples at
    each end).

    Returns an Identification: ``values`` (the constrained one if ``physical``, else the
    ordinary least squares), ``names``, ``covariance`` (with the force noise deviation
    ``noise``, N, or the residual's if None), ``consistent``, ``parameters`` (a consistent
    full vector, or None), both estimates (``ols``, ``constrained``) and ``predict(pose,
    velocity, acceleration)``; ``tol`` is the rank tolerance, ``consistency_tol`` the margin
    of physical consistency. Raises ValueError for bad shapes or settings, SingularityError
    at a singular sample (its index named), IdentificationError when the data do not excite
    every base parameter or the conic solver fails.
    """
