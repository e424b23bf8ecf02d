"""Type stubs of rpr3's compiled core (``rpr3._rpr3``)."""

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal, TypedDict, final, overload

import numpy as np
import numpy.typing as npt

from . import ident as ident

__all__ = [
    "Robot",
    "Mechanism",
    "Error",
    "ConvergenceError",
    "SingularityError",
    "DegenerateLegError",
    "NoSolutionError",
    "NumericalError",
    "MassMatrixError",
    "QpInfeasibleError",
    "SimulationError",
    "WorkspaceError",
    "Trajectory",
    "__version__",
    "planar_mobility",
    "simulate",
    "Reference",
    "clik",
    "ClikResult",
    "JointComputedTorque",
    "OperationalComputedTorque",
    "PdGravity",
    "LimitedOperational",
    "scenarios",
    "scenario_table",
    "run_scenario",
    "ScenarioResult",
    "Logger",
    "LogData",
    "LogError",
    "read_log",
    "RunFile",
    "load_run",
    "evaluate_designs",
    "design_metrics",
    "reference_family",
    "defaults",
    "LiveServer",
    "serve_live",
    "repair_log",
]
__version__: str

_F64 = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike

class Error(Exception):
    """Base class of rpr3's numerical failures (bad arguments raise ValueError instead)."""

class ConvergenceError(Error):
    """An iteration (Newton's, an SVD's) did not meet its tolerance within its cap."""

class SingularityError(Error):
    """A singular Jacobian where it must be inverted."""

class DegenerateLegError(SingularityError):
    """A leg of zero length: its direction, hence the Jacobian, is undefined."""

class NoSolutionError(Error):
    """No pose realises the given leg lengths."""

class NumericalError(Error):
    """A computation on accepted inputs produced NaN or an infinity."""

class MassMatrixError(Error):
    """A controller's mass matrix M(x) is not invertible."""

class QpInfeasibleError(Error):
    """The force-limited controller's QP has no solution (or its solver failed)."""

class SimulationError(Error):
    """A simulation stopped early; ``trajectory`` holds the samples so far, ``time`` when."""

    trajectory: Trajectory | None
    time: float

class WorkspaceError(SimulationError):
    """A simulation left the valid region (a stroke left, a leg of zero length)."""

def planar_mobility(moving_bodies: int, one_dof_joints: int, two_dof_joints: int = 0) -> int:
    """Grübler–Kutzbach mobility of a planar mechanism, 3·b − 2·j1 − j2: ``moving_bodies`` b,
    ``one_dof_joints`` j1, ``two_dof_joints`` j2 (counts). Returns an int (3 for the 3-RPR: 3·7 −
    2·9). Raises OverflowError for a negative count, TypeError for one that is not an integer.
    """

class _Parameters(TypedDict):
    cylinder_length: _F64
    cylinder_mass: _F64
    piston_length: _F64
    piston_mass: _F64
    platform_mass: float
    platform_inertia: float
    gravity: _F64
    actuator_damping: _F64
    base_damping: _F64
    platform_damping: _F64

class _JointAngles(TypedDict):
    alpha: _F64
    gamma: _F64
    theta_dh: _F64
    directions: _F64

class _LoopClosure(TypedDict):
    J: _F64
    B: _F64
    G: _F64
    H: _F64
    A: _F64

class _NullSpaceFacts(TypedDict):
    actuated: int
    passive: int
    platform: int

class _SingularityCurve(TypedDict, total=False):
    kind: Literal["everywhere", "circle", "conic", "empty"]
    center: _F64
    radius: float
    coefficients: _F64
    origin: _F64

class _AssemblyModes(TypedDict):
    poses: _F64
    det: _F64
    branch: npt.NDArray[np.int8]
    alpha: _F64
    gamma: _F64
    residual: _F64
    method: Literal["polynomial", "scan"]

class _Workspace(TypedDict):
    curves: list[_F64]
    arcs: _F64
    area: float
    bounds: _F64 | None

class _WorkspaceMap(TypedDict, total=False):
    x: _F64
    y: _F64
    phi: float
    det: _F64
    conditioning: _F64
    inside: npt.NDArray[np.bool_]

class _SingularityMap(TypedDict):
    x: _F64
    y: _F64
    phi: float
    det: _F64
    inside: npt.NDArray[np.bool_]
    regions: npt.NDArray[np.int32]
    region_sign: npt.NDArray[np.int8]
    region_area: _F64
    region_nodes: npt.NDArray[np.int64]

_ModeChangePath = TypedDict(
    "_ModeChangePath",
    {"from": int, "to": int, "q": _F64, "poses": _F64, "det": _F64, "min_measure": float},
)

class _ModeChanges(TypedDict):
    modes: _F64
    branch: npt.NDArray[np.int8]
    component: npt.NDArray[np.int64]
    paths: list[_ModeChangePath]
    lattice: npt.NDArray[np.int64]
    vertices: int
    edges: int

class _FamilyModeChanges(_ModeChanges):
    working_modes: npt.NDArray[np.int8]

@final
class Robot:
    """A planar 3-RPR parallel manipulator (immutable).

    Every keyword is optional; the defaults are the report's design with the library's
    parameters: base (0,0), (100,0), (50, 86.60); platform (0, −5.77), (5, 2.89), (−5, 2.89);
    cylinder_length 60, cylinder_mass 2, piston_length 30, piston_mass 1, platform_mass 3,
    platform_inertia 25, stroke (30, 90), no gravity, no friction. Leg parameters and the
    viscous friction coefficients (actuator_damping on q̇, base_damping on θ̇,
    platform_damping on γ̇) are a number or three numbers; ``stroke`` is (min, max) or a
    (3, 2) array; ``gravity`` a (2,) vector in the base plane. Raises ValueError for
    invalid values.
    """

    def __new__(
        cls,
        base: _ArrayLike | None = None,
        platform: _ArrayLike | None = None,
        *,
        cylinder_length: _ArrayLike | None = None,
        cylinder_mass: _ArrayLike | None = None,
        piston_length: _ArrayLike | None = None,
        piston_mass: _ArrayLike | None = None,
        platform_mass: float | None = None,
        platform_inertia: float | None = None,
        stroke: _ArrayLike | None = None,
        gravity: _ArrayLike | None = None,
        actuator_damping: _ArrayLike | None = None,
        base_damping: _ArrayLike | None = None,
        platform_damping: _ArrayLike | None = None,
    ) -> Robot:
        """Build and validate a robot. ``base``, ``platform``: anchors (3, 2) [length] in the base
        and the platform frame; ``cylinder_length`` d1, ``cylinder_mass`` m1, ``piston_length``
        d2, ``piston_mass`` m2 [length, mass]: a number or (3,); ``platform_mass`` m_E [mass],
        ``platform_inertia`` I_E about the platform frame's origin [mass·length²]; ``stroke``
        (min, max) or (3, 2) [length]; ``gravity`` (2,) [length/s²]; ``actuator_damping``
        [force/(length/s)], ``base_damping`` and ``platform_damping`` [torque/(rad/s)]: a number
        or (3,). None takes the default (docs/model.md §1, §7).

        Raises ValueError naming the keyword for an invalid value (NaN, a non-positive length or
        mass, coincident anchors, a stroke with min > max, a wrong shape).
        """
    @staticmethod
    def reference() -> Robot:
        """The report's reference design (docs/model.md §1) with the default parameters
        (docs/model.md §7). Raises nothing.
        """
    @property
    def base(self) -> _F64:
        """Base anchors B_i, (3, 2) [length], base frame."""
    @property
    def platform(self) -> _F64:
        """Platform anchors P_i, (3, 2) [length], platform frame."""
    @property
    def stroke(self) -> _F64:
        """Stroke limits, (3, 2) [length]: row i is (min, max) of leg i's length."""
    @property
    def parameters(self) -> _Parameters:
        """The dynamic parameters as a dict: per-leg (3,) arrays ``cylinder_length``,
        ``piston_length`` [length], ``cylinder_mass``, ``piston_mass`` [mass],
        ``actuator_damping`` [force/(length/s)], ``base_damping``, ``platform_damping``
        [torque/(rad/s)]; floats ``platform_mass`` [mass] and ``platform_inertia``
        [mass·length²]; ``gravity`` (2,) [length/s²].
        """
    @property
    def home_pose(self) -> _F64:
        """The home pose (3,) [length, length, rad]: φ = 0, the platform anchors' centroid over the
        base anchors'.
        """
    @property
    def length_scale(self) -> float:
        """Largest anchor-to-anchor distance [length] (100 for the reference design); Newton's
        tolerance is relative to it.
        """
    @property
    def platform_radius(self) -> float:
        """RMS distance of the platform anchors from their centroid [length]; it makes J_A unit-free
        (``conditioning``).
        """
    @property
    def mobility(self) -> int:
        """Degrees of freedom by Grübler's planar count: 3·7 − 2·9 = 3."""
    def inverse_kinematics(self, pose: _ArrayLike) -> _F64:
        """Leg lengths q = f(x) [length]: ``pose`` (3,) → (3,), (N, 3) → (N, 3) (docs/model.md §2).
        ``pose`` is (x, y, φ) [length, length, rad]. Strokes are not applied (see
        ``within_strokes``). Raises ValueError for a bad argument (wrong shape, NaN or inf,
        beyond the accepted domain), naming it.
        """
    def joint_angles(self, pose: _ArrayLike) -> _JointAngles:
        """Joint angles at ``pose`` [rad]: a dict of ``alpha`` (absolute leg angles, the base
        joints), ``gamma`` (platform joints, α − φ wrapped to (−π, π]), ``theta_dh`` (the
        report's DH base angles) and ``directions`` (unit leg vectors, (3, 2)); (3,) each for one
        pose, (N, 3) / (N, 3, 2) for a batch. Raises ValueError for a bad argument (wrong shape,
        NaN or inf, beyond the accepted domain), naming it; DegenerateLegError for a leg of zero
        length (its angle is undefined).
        """
    def jacobian(self, pose: _ArrayLike) -> _F64:
        """The analytic Jacobian J_A = ∂q/∂x (docs/model.md §2): ``pose`` (3,) → (3, 3), (N, 3) →
        (N, 3, 3); columns in [length/length, length/length, length/rad]. Raises ValueError for a
        bad argument (wrong shape, NaN or inf, beyond the accepted domain), naming it;
        DegenerateLegError for a leg of zero length.
        """
    def jacobian_derivative(self, pose: _ArrayLike, velocity: _ArrayLike) -> _F64:
        """The time derivative J̇_A along ``velocity`` ẋ (3,) [length/s, length/s, rad/s] at
        ``pose`` (3,): (3, 3), so that q̈ = J_A ẍ + J̇_A ẋ. Raises ValueError for a bad argument
        (wrong shape, NaN or inf, beyond the accepted domain), naming it; DegenerateLegError for
        a leg of zero length.
        """
    def leg_rates(self, pose: _ArrayLike, velocity: _ArrayLike) -> _F64:
        """Leg rates q̇ = J_A(x) ẋ [length/s], (3,), for ``pose`` (3,) and ``velocity`` (3,)
        [length/s, length/s, rad/s]. Raises ValueError for a bad argument (wrong shape, NaN or
        inf, beyond the accepted domain), naming it; DegenerateLegError for a leg of zero length.
        """
    @overload
    def within_strokes(self, q: tuple[float, float, float] | list[float]) -> bool: ...
    @overload
    def within_strokes(self, q: _ArrayLike) -> bool | npt.NDArray[np.bool_]:
        """Whether leg lengths ``q`` [length] are inside the strokes (bounds included): (3,) → bool,
        (N, 3) → (N,) bool. Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond
        the accepted domain), naming it.
        """
    @overload
    def forward_kinematics(
        self,
        q: _ArrayLike,
        guess: _ArrayLike | None = None,
        tol: float = 1e-12,
        max_iter: int = 50,
        *,
        return_info: Literal[False] = False,
    ) -> _F64: ...
    @overload
    def forward_kinematics(
        self,
        q: _ArrayLike,
        guess: _ArrayLike | None = None,
        tol: float = 1e-12,
        max_iter: int = 50,
        *,
        return_info: Literal[True],
    ) -> tuple[_F64, int | npt.NDArray[np.int64], float | _F64]:
        """Direct kinematics by Newton (docs/model.md §3) from ``guess`` (None: the home pose) for
        leg lengths ``q`` [length]. Single (3,) → pose (3,) [length, length, rad]; batch (N, 3) →
        (N, 3), ``guess`` None, (3,) or (N, 3), run without the GIL on all cores. ``tol`` is
        relative to ``length_scale`` (the residual ‖q − f(x)‖ must fall below
        ``tol·length_scale``); ``max_iter`` caps the iterations (at most 10⁴). With
        ``return_info=True`` also returns the iteration counts (int or (N,) int64) and residuals
        [length] (float or (N,)).

        Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted domain),
        naming it. Raises NoSolutionError when no pose realises q, ConvergenceError when Newton does
        not meet ``tol`` within ``max_iter``, SingularityError when J_A is singular on the way (a
        batch names its first failing row).
        """
    @overload
    def assembly_modes(self, q: _ArrayLike, *, return_info: Literal[False] = False) -> _F64: ...
    @overload
    def assembly_modes(self, q: _ArrayLike, *, return_info: Literal[True]) -> _AssemblyModes:
        """Every real assembly mode for leg lengths ``q`` (3,) [length]: a (k, 3) array of poses
        sorted by φ (k = 0 when no pose realises q, at most 6), each polished by Newton and
        verified by its residual (docs/model.md §3). Solved through the sextic of the direct
        kinematics; a degenerate design falls back to the scan. With ``return_info=True`` a dict:
        ``poses`` (k, 3), ``det`` (k,) det J_A, ``branch`` (k,) int8 its sign (0 when singular),
        ``alpha`` (k, 3) base joint angles [rad], ``gamma`` (k, 3) platform joint angles [rad],
        ``residual`` (k,) [length], ``method`` "polynomial" or "scan". Raises ValueError for a
        bad argument (wrong shape, NaN or inf, beyond the accepted domain), naming it.
        """
    def assembly_modes_scan(self, q: _ArrayLike) -> _F64:
        """The assembly modes for ``q`` (3,) [length] by the four-bar scan, the cross-check of
        ``assembly_modes`` (may miss two modes closer than one scan step): (k, 3) poses. Raises
        ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted domain),
        naming it.
        """
    def direct_kinematics_polynomial(self, q: _ArrayLike) -> _F64:
        """The sextic S(t) of the direct kinematics for ``q`` (3,) [length], t = tan(φ/2): its 7
        coefficients (7,) in ascending powers, scaled so the largest magnitude is 1 (all zero for
        a degenerate elimination). Its real roots are the assembly modes' orientations. Raises
        ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted domain),
        naming it.
        """
    def workspace(self, phi: float, *, max_angle: float = 0.02) -> _Workspace:
        """The constant-orientation workspace at ``phi`` [rad] for the strokes, a dict: ``curves`` a
        list of closed (K, 2) polylines [length] (outer boundaries counter-clockwise, holes
        clockwise) sampled from the exact arcs at most ``max_angle`` [rad] apart; ``arcs`` (M, 8)
        rows [curve, leg, outer (1) / inner (0), centre x, centre y, radius, start angle, signed
        sweep]; ``area`` (exact) [length²]; ``bounds`` [xmin, xmax, ymin, ymax] or None when
        empty. Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted
        domain), naming it.
        """
    def reachable_orientations(self, point: _ArrayLike) -> _F64:
        """The orientations [rad] at which the platform origin can be at ``point`` (2,) [length]
        with every leg in its stroke: (K, 2) intervals [lo, hi], sorted, lo in [−π, π) (an
        interval across ±π is given once with hi > π); [[−π, π]] for every orientation, (0, 2)
        for none. Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the
        accepted domain), naming it.
        """
    def workspace_map(
        self,
        phi: float,
        x_range: tuple[float, float] | None = None,
        y_range: tuple[float, float] | None = None,
        resolution: int | tuple[int, int] | None = None,
        *,
        progress: bool | Callable[[int, int], object] | None = None,
    ) -> _WorkspaceMap:
        """Maps at orientation ``phi`` [rad] over a grid, a dict: ``x`` (nx,), ``y`` (ny,) [length],
        ``det`` (ny, nx) det J_A, ``conditioning`` (ny, nx) σ_min/σ_max of the unit-free J_A,
        ``inside`` (ny, nx) bool (every leg in its stroke), ``phi``. The grid defaults to the
        workspace's bounding box enlarged by 5 %; ``x_range``, ``y_range`` (min, max) [length];
        ``resolution`` nodes per axis (an int or (nx, ny), each ≥ 2, at most 10⁸ nodes; default
        200). Runs without the GIL on all cores; ``progress`` is True (a bar), False/None, or a
        callable (done, total). Raises ValueError for a bad argument (wrong shape, NaN or inf,
        beyond the accepted domain), naming it; an exception raised by ``progress`` propagates.
        """
    def conditioning_map(
        self,
        phi: float,
        x_range: tuple[float, float] | None = None,
        y_range: tuple[float, float] | None = None,
        resolution: int | tuple[int, int] | None = None,
        *,
        progress: bool | Callable[[int, int], object] | None = None,
    ) -> _WorkspaceMap:
        """The conditioning map alone: as ``workspace_map`` at ``phi`` [rad], a dict with ``x``,
        ``y`` [length], ``conditioning`` (ny, nx) and ``inside`` (ny, nx) bool. The grid defaults
        to the workspace's bounding box enlarged by 5 %; ``x_range``, ``y_range`` (min, max)
        [length]; ``resolution`` nodes per axis (an int or (nx, ny), each ≥ 2, at most 10⁸ nodes;
        default 200). Runs without the GIL on all cores; ``progress`` is True (a bar),
        False/None, or a callable (done, total). Raises ValueError for a bad argument (wrong
        shape, NaN or inf, beyond the accepted domain), naming it.
        """
    def singularity_map(
        self,
        phi: float,
        x_range: tuple[float, float] | None = None,
        y_range: tuple[float, float] | None = None,
        resolution: int | tuple[int, int] | None = None,
        *,
        progress: bool | Callable[[int, int], object] | None = None,
    ) -> _SingularityMap:
        """The singularity map at orientation ``phi`` [rad] and the singularity-free regions of the
        workspace, a dict: ``x``, ``y`` [length], ``det`` (ny, nx), ``inside`` (ny, nx) bool,
        ``regions`` (ny, nx) int32 labels (0 outside the workspace or singular, else 1…K:
        connected parts where det J_A keeps its sign), ``region_sign`` (K,) int8, ``region_area``
        (K,) [length²] (node count × cell area), ``region_nodes`` (K,) int64. The grid defaults
        to the workspace's bounding box enlarged by 5 %; ``x_range``, ``y_range`` (min, max)
        [length]; ``resolution`` nodes per axis (an int or (nx, ny), each ≥ 2, at most 10⁸ nodes;
        default 200). Runs without the GIL on all cores; ``progress`` is True (a bar),
        False/None, or a callable (done, total). Raises ValueError for a bad argument (wrong
        shape, NaN or inf, beyond the accepted domain), naming it.
        """
    def mode_changes(
        self,
        q: _ArrayLike,
        *,
        joint_ranges: _ArrayLike | None = None,
        nodes: int = 17,
        progress: bool | Callable[[int, int], object] | None = None,
    ) -> _ModeChanges:
        """Which assembly modes of ``q`` (3,) [length] can be joined without crossing det J_A = 0 (a
        non-singular assembly-mode change: the cuspidal property), by a search of the joint
        space: a lattice of ``nodes`` per axis (≥ 3) through q over ``joint_ranges`` ((3, 2) rows
        (min, max) [length]; default the strokes; min == max holds that leg fixed), every mode of
        every node, linked by Newton continuation that keeps the sign of det J_A. A dict:
        ``modes`` (k, 3), ``branch`` (k,) int8, ``component`` (k,) (equal labels: joined),
        ``paths`` a list of dicts ``{"from", "to", "q" (N, 3), "poses" (N, 3), "det" (N,),
        "min_measure"}``, ``lattice`` (3,), ``vertices``, ``edges``. Raises ValueError for a bad
        argument (wrong shape, NaN or inf, beyond the accepted domain), naming it (also a q
        outside ``joint_ranges``).
        """
    def constraint_matrix(self, pose: _ArrayLike) -> _F64:
        """The report's constraint matrix A = [H J_as, H J_nas, −H Gᵀ], (6, 9), at ``pose`` (3,),
        acting on [q̇1, q̇2, q̇3, θ̇1, θ̇2, θ̇3, ẋ, ẏ, φ̇] (docs/model.md §4). Raises ValueError
        for a bad argument (wrong shape, NaN or inf, beyond the accepted domain), naming it;
        DegenerateLegError for a leg of zero length.
        """
    def loop_closure(self, pose: _ArrayLike) -> _LoopClosure:
        """The report's loop-closure matrices at ``pose`` (3,) as a dict (docs/model.md §4): ``J``
        (9, 6) leg Jacobians over (θ1, q1, θ2, q2, θ3, q3), ``B`` (9, 3), ``G`` = Bᵀ (3, 9),
        ``H`` (6, 9), ``A`` (6, 9). Raises ValueError for a bad argument (wrong shape, NaN or
        inf, beyond the accepted domain), naming it; DegenerateLegError for a leg of zero length.
        """
    def null_space_basis(self, pose: _ArrayLike) -> _F64:
        """The basis [I; N_nas; N_E] (9, 3) of N(A) at ``pose`` (3,), the actuated rates first
        (docs/model.md §4); N_E = inv(J_A). Raises ValueError for a bad argument (wrong shape,
        NaN or inf, beyond the accepted domain), naming it; SingularityError where J_A is
        singular.
        """
    def closed_chain_jacobian(self, pose: _ArrayLike) -> _F64:
        """The closed-chain Jacobian N_E (3, 3) at ``pose`` (3,): ẋ = N_E q̇; equals inv(J_A).
        Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted
        domain), naming it; SingularityError where J_A is singular.
        """
    def passive_rates(self, pose: _ArrayLike, velocity: _ArrayLike) -> tuple[_F64, _F64]:
        """Passive-joint rates [rad/s] for ``velocity`` (3,) at ``pose`` (3,): (θ̇ of the base
        joints (3,), γ̇ of the platform joints (3,)). Raises ValueError for a bad argument (wrong
        shape, NaN or inf, beyond the accepted domain), naming it; DegenerateLegError for a leg
        of zero length.
        """
    def null_space_facts(self, pose: _ArrayLike) -> _NullSpaceFacts:
        """The report's null-space facts at ``pose`` (3,), by SVD: a dict of dim N(H J_as)
        (``actuated``, always 0), dim N(H J_nas) (``passive``, the number of zero-length legs),
        dim N(H Gᵀ) (``platform``, always 0). Raises ValueError for a bad argument (wrong shape,
        NaN or inf, beyond the accepted domain), naming it; ConvergenceError if the SVD does not
        converge.
        """
    def singularity_det(self, pose: _ArrayLike) -> float | _F64:
        """det J_A at ``pose``: (3,) → float, (N, 3) → (N,). Raises ValueError for a bad argument
        (wrong shape, NaN or inf, beyond the accepted domain), naming it.
        """
    def conditioning(self, pose: _ArrayLike) -> float | _F64:
        """Inverse condition number σ_min/σ_max of the unit-free J_A (its angular column divided by
        ``platform_radius``): 0 at a singularity, 1 isotropic; ``pose`` (3,) → float, (N, 3) →
        (N,). Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted
        domain), naming it; ConvergenceError if the SVD does not converge.
        """
    def singularity_curve(self, phi: float) -> _SingularityCurve:
        """The exact singularity locus at orientation ``phi`` [rad] (docs/model.md §5), a dict:
        ``kind`` is "everywhere" (det J_A ≡ 0 at this φ), "circle" (with ``center`` (2,) and
        ``radius`` [length]), "conic" or "empty"; ``coefficients`` [a, b, c, d, e, f] and
        ``origin`` (x0, y0) of F = aX² + bXY + cY² + dX + eY + f (X = x − x0, Y = y − y0), F =
        det J_A·q1·q2·q3. Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond
        the accepted domain), naming it.
        """
    def singularity_locus(
        self,
        phi: float,
        x_range: tuple[float, float] | None = None,
        y_range: tuple[float, float] | None = None,
        resolution: int | tuple[int, int] | None = None,
    ) -> tuple[_F64, npt.NDArray[np.int64]]:
        """The locus det J_A = 0 at orientation ``phi`` [rad] found on a grid (any geometry):
        returns (points (K, 2) [length], segments (S, 2) int64 indices into points); both empty
        when det J_A ≡ 0 at this φ (see ``singularity_curve``). ``x_range``/``y_range`` (min,
        max) [length] default to the base's bounding box enlarged by 10 % of ``length_scale``;
        ``resolution`` nodes per axis (an int or (nx, ny), at most 10⁸ nodes). Raises ValueError
        for a bad argument (wrong shape, NaN or inf, beyond the accepted domain), naming it.
        """
    @overload
    def forward_dynamics(
        self,
        pose: _ArrayLike,
        velocity: _ArrayLike,
        force: _ArrayLike,
        form: Literal["minimal", "kkt", "quasi"] = "minimal",
        *,
        wrench: _ArrayLike | None = None,
        return_reactions: Literal[False] = False,
    ) -> _F64: ...
    @overload
    def forward_dynamics(
        self,
        pose: _ArrayLike,
        velocity: _ArrayLike,
        force: _ArrayLike,
        form: Literal["minimal", "kkt", "quasi"] = "minimal",
        *,
        wrench: _ArrayLike | None = None,
        return_reactions: Literal[True],
    ) -> tuple[_F64, _F64]:
        """Forward dynamics (docs/model.md §7): the platform acceleration ẍ [length/s², length/s²,
        rad/s²] for ``pose``, ``velocity`` and actuator forces ``force`` τ [force] along the
        legs, optionally an external ``wrench`` (Fx, Fy, Mz) [force, force, force·length] on the
        platform. ``form``: "minimal" (M ẍ + h = J_Aᵀ τ, the fast path; works through
        singularities), "kkt" (the report's constrained form) or "quasi" (quasi-velocities); all
        three agree to round-off. (3,) inputs → (3,); (N, 3) inputs → (N, 3), without the GIL on
        all cores. With ``return_reactions=True`` (one state) also the joint reactions (3, 2)
        [force]: row i the force leg i exerts on the platform, base frame.

        Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted domain),
        naming it; SingularityError where J_A is singular in the quasi form; DegenerateLegError for
        a leg of zero length.
        """
    def inverse_dynamics(
        self,
        pose: _ArrayLike,
        velocity: _ArrayLike,
        acceleration: _ArrayLike,
        *,
        wrench: _ArrayLike | None = None,
    ) -> _F64:
        """Inverse dynamics: the actuator forces τ [force] for ``pose``, ``velocity`` and
        ``acceleration`` [length/s², length/s², rad/s²], optionally with an external ``wrench``
        (Fx, Fy, Mz); (3,) → (3,), (N, 3) → (N, 3). Raises ValueError for a bad argument (wrong
        shape, NaN or inf, beyond the accepted domain), naming it; SingularityError where J_A is
        singular (no τ produces an arbitrary acceleration there).
        """
    def reaction_forces(
        self, pose: _ArrayLike, velocity: _ArrayLike, acceleration: _ArrayLike, force: _ArrayLike
    ) -> _F64:
        """The joint reactions [force] for a motion (``pose``, ``velocity``, ``acceleration``) under
        actuator forces ``force``: (3, 2), row i the force leg i exerts on the platform (base
        frame); (N, 3) inputs → (N, 3, 2). Needs no inversion of J_A. Raises ValueError for a bad
        argument (wrong shape, NaN or inf, beyond the accepted domain), naming it.
        """
    def mass_matrix(self, pose: _ArrayLike) -> _F64:
        """The mass matrix M(x) of the minimal form [mass, mass·length, mass·length² blocks],
        symmetric positive definite, also on the singular loci: ``pose`` (3,) → (3, 3), (N, 3) →
        (N, 3, 3). Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the
        accepted domain), naming it.
        """
    def bias_forces(
        self, pose: _ArrayLike, velocity: _ArrayLike, *, wrench: _ArrayLike | None = None
    ) -> _F64:
        """The bias forces h(x, ẋ) (3,) of the minimal form (Coriolis and centrifugal terms minus
        gravity, friction and ``wrench``) at ``pose`` and ``velocity``, so that M ẍ + h = J_Aᵀ τ;
        [force, force, force·length]. Raises ValueError for a bad argument (wrong shape, NaN or
        inf, beyond the accepted domain), naming it.
        """
    def kinetic_energy(self, pose: _ArrayLike, velocity: _ArrayLike) -> float | _F64:
        """Kinetic energy [mass·length²/s²] at ``pose`` and ``velocity``: (3,) → float, (N, 3) →
        (N,). Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted
        domain), naming it.
        """
    def potential_energy(self, pose: _ArrayLike) -> float | _F64:
        """Gravity's potential energy [mass·length²/s²] at ``pose``: (3,) → float, (N, 3) → (N,).
        Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted
        domain), naming it.
        """

    # --- robot files and the MuJoCo export ---------------------------------------------
    @staticmethod
    def from_file(path: str | os.PathLike[str]) -> Robot:
        """Read a robot file (TOML: docs/files.md, "Robot files") at ``path``. Raises ValueError
        naming the file, the key and the line for a bad file; OSError (FileNotFoundError) when it
        cannot be read.
        """
    @staticmethod
    def from_toml(text: str) -> Robot:
        """A robot from the text of a robot file. Raises ValueError naming the key and the line."""
    def to_toml(self) -> str:
        """The robot file's text: every number in its shortest exact form (``from_toml`` gives this
        robot back bit for bit), each key's unit in a comment. Raises nothing.
        """
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the robot file (``to_toml()``) to ``path``. Raises OSError when it cannot be
        written.
        """
    def to_mjcf(
        self,
        *,
        timestep: float = 1e-4,
        impedance: float = 0.9999,
        time_constant: float = 2e-4,
        iterations: int = 100,
        tolerance: float = 1e-10,
    ) -> str:
        """This robot as a MuJoCo model (an MJCF string for ``mujoco.MjModel.from_xml_string``): per
        leg a hinge ``base_i`` at B_i and a slide ``slide_i`` (range the stroke); the platform on
        slides ``platform_x``, ``platform_y`` and hinge ``platform_phi``; three ``connect``
        equalities ``loop_i``; motors ``force_i`` on the slides (``ctrl`` = τ). ``timestep`` [s];
        ``impedance`` d of the loops' ``solimp`` in (0, 1); ``time_constant`` [s] of their
        ``solref``; ``iterations``, ``tolerance`` of the constraint solver. Raises ValueError for
        a setting out of range.
        """
    def mujoco_state(self, pose: _ArrayLike, velocity: _ArrayLike) -> tuple[_F64, _F64]:
        """MuJoCo's ``(qpos, qvel)``, each (9,), of the model of ``to_mjcf`` for ``pose`` (3,) and
        ``velocity`` (3,) in the base frame: ``[α_0, q_0, α_1, q_1, α_2, q_2, x, y, φ]`` [rad,
        length, …] and their rates. Raises ValueError for non-finite input, SingularityError for
        a leg of zero length.
        """
    def reference_stroke_exit(
        self, reference: Reference, duration: float, start: _ArrayLike | None = None
    ) -> _StrokeExit | None:
        """The first sample of ``reference`` over [0, ``duration``] s, every 10 ms (both ends
        included), that puts a leg outside its stroke, after ``start`` (3,) when given (a
        controller's initial pose): ``{"t": float | None (None: the start), "pose": (3,),
        "leg": int (0-based), "length": float, "stroke": (min, max), "message": str}``, or None
        when every sample is inside. The check ``RunFile.check`` makes and ``rpr3 demo`` uses
        to skip scenarios. Raises ValueError for a non-finite ``start``.
        """

class _MechanismLeg(TypedDict, total=False):
    kind: Literal["RPR", "RRR", "PRR"]
    base: tuple[float, float]
    platform: tuple[float, float]
    proximal_length: float
    distal_length: float
    rail_direction: tuple[float, float]
    working_mode: int
    range: tuple[float, float]

class _FamilyMode(TypedDict):
    pose: _F64
    residual: float
    working_modes: npt.NDArray[np.int8]
    branch: int
    type2_measure: float
    type1_measures: _F64

class _FamilyMap(TypedDict):
    x: _F64
    y: _F64
    phi: float
    reachable: npt.NDArray[np.bool_]
    inside: npt.NDArray[np.bool_]
    type2: _F64
    type1: _F64
    conditioning: _F64

@final
class Mechanism:
    """A member of the planar 3-DOF parallel family (docs/model.md §11), immutable: three legs
    of any kinds holding one platform — RPR (a telescopic leg, its length actuated), RRR (the
    base revolute actuated, a proximal link to the elbow, a distal link to the platform joint),
    PRR (a slider on a fixed rail actuated, a distal link to the platform joint). 3-RPR, 3-RRR,
    3-PRR and robots that mix their legs share one kernel: inverse kinematics per working mode,
    the Jacobians A ẋ + B q̇ = 0 and J = −B⁻¹A, every assembly mode, type-1 and type-2
    singularity measures, workspace maps.

    Poses are ``x`` = (x, y, φ) [length, length, rad]; the actuated coordinates ``q`` are per
    leg an RPR leg's length [length], an RRR leg's base angle [rad], a PRR leg's slider
    position along its rail [length]. Raises ValueError for an invalid description.
    """

    def __new__(cls, legs: Sequence[_MechanismLeg]) -> Mechanism:
        """Build and check a member from ``legs``, a list of 3 dicts: ``kind`` ("RPR", "RRR" or
        "PRR"), ``base`` (x, y) [length] the base joint B_i (an RRR leg's actuated revolute, a
        PRR leg's rail origin), ``platform`` (x, y) [length] the platform joint P_i in the
        platform frame, ``working_mode`` +1 or −1 (default +1; an RPR leg has only +1),
        ``range`` (min, max) of the actuated coordinate [length; rad for an RRR leg, read on the
        circle] (default unlimited: RPR (0, 1e6), RRR (−π, π), PRR (−1e6, 1e6)); an RRR leg also
        ``proximal_length`` and ``distal_length`` [length], a PRR leg ``rail_direction`` (x, y)
        (normalised) and ``distal_length`` [length].

        Raises ValueError naming the leg's key (``legs[1].distal_length``) for a missing,
        unknown or invalid value, or coincident joints; TypeError for a leg that is not a dict.
        """
    @staticmethod
    def from_robot(robot: Robot) -> Mechanism:
        """The 3-RPR ``robot`` as a member of the family: its anchors, its strokes as the legs'
        ranges. Raises TypeError when ``robot`` is not an rpr3.Robot.
        """
    @staticmethod
    def reference_rrr() -> Mechanism:
        """A 3-RRR on the reference design's footprint (docs/model.md §11): the reference base
        (side 100) and platform (side 10), proximal links 40, distal links 35, working modes +1,
        angles unlimited. Raises nothing.
        """
    @staticmethod
    def reference_prr() -> Mechanism:
        """A 3-PRR on the reference design's footprint (docs/model.md §11): rails through the
        reference base joints along the base triangle's sides (leg i's towards joint i+1),
        sliders in [0, 100], distal links 40, working modes +1. Raises nothing.
        """
    @staticmethod
    def from_file(path: str | os.PathLike[str]) -> Mechanism:
        """Read a robot file of any member (TOML: docs/files.md; a ``kind`` per ``[[leg]]``,
        "RPR" by default, so every 3-RPR robot file reads too) at ``path``. Raises ValueError
        naming the file, the key (``leg[2].distal_length``) and the line for a bad file;
        OSError (FileNotFoundError) when it cannot be read.
        """
    @staticmethod
    def from_toml(text: str) -> Mechanism:
        """A member from the text of a robot file. Raises ValueError naming the key and the
        line.
        """
    def to_toml(self) -> str:
        """The robot file's text: every key of each leg's kind, every number in its shortest
        exact form (``from_toml`` gives this member back bit for bit). Raises nothing.
        """
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the robot file (``to_toml()``) to ``path``. Raises OSError when it cannot be
        written.
        """
    @property
    def legs(self) -> list[_MechanismLeg]:
        """The legs, as the list of 3 dicts the constructor takes (``Mechanism(m.legs)`` is
        ``m``, bit for bit); pairs are tuples, the rail direction normalised.
        """
    @property
    def kinds(self) -> list[str]:
        """The legs' kinds, e.g. ``["RRR", "RRR", "RRR"]``."""
    @property
    def architecture(self) -> str:
        """The architecture's name: "3-RPR", "3-RRR", "3-PRR" when the legs agree, else the legs
        in order, e.g. "RPR-RRR-PRR".
        """
    @property
    def length_scale(self) -> float:
        """The largest anchor-to-anchor distance of the base or the platform joints [length];
        Newton's tolerance is relative to it.
        """
    @property
    def platform_radius(self) -> float:
        """The RMS distance of the platform joints from their centroid [length] (the unit-free
        measures divide A's angular column by it).
        """
    @property
    def home_pose(self) -> _F64:
        """The home pose (3,) [length, length, rad]: φ = 0, the platform joints' centroid over
        the centroid of the legs' mid-range platform-joint positions (a PRR leg's mid-range
        slider point, else its base joint).
        """
    def inverse_kinematics(self, x: _ArrayLike) -> _F64:
        """The actuated coordinates q at pose ``x`` in the legs' working modes: (3,) → (3,),
        (N, 3) → (N, 3) (an RPR leg's length [length], an RRR leg's base angle in (−π, π] [rad],
        a PRR leg's slider position [length]). Ranges are not applied (``within_limits``).
        Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted
        domain), naming ``x`` (and the row in a batch); NoSolutionError where a leg cannot reach
        its platform joint; DegenerateLegError where a platform joint sits on its base joint.
        """
    def inverse_kinematics_in(self, x: _ArrayLike, modes: _ArrayLike) -> _F64:
        """``inverse_kinematics`` in the working modes ``modes`` (3,) (each +1 or −1; an RPR
        leg ignores its) instead of the legs' own: (3,) → (3,), (N, 3) → (N, 3). Raises
        ValueError for a bad ``x`` (naming it) or ``modes``; NoSolutionError and
        DegenerateLegError as ``inverse_kinematics``.
        """
    def jacobian(self, x: _ArrayLike) -> _F64:
        """J = ∂q/∂x = −B⁻¹A at pose ``x`` (the legs' working modes), so that q̇ = J ẋ: (3,) →
        (3, 3), (N, 3) → (N, 3, 3). Raises ValueError for a bad ``x``, naming it;
        NoSolutionError where a leg cannot reach its joint; SingularityError where a leg is at
        its type-1 singularity (B_ii = 0: an RRR leg stretched or folded, a PRR link square to
        its rail); DegenerateLegError.
        """
    def jacobians(self, x: _ArrayLike) -> tuple[_F64, _F64]:
        """The Gosselin–Angeles Jacobians at pose ``x`` (3,), so that A ẋ + B q̇ = 0: A (3, 3)
        (rows (e_i, e_i·perp(r_i)), e_i = C_i − D_i the link) and the diagonal of B (3,).
        Defined at type-1 singularities too (B_ii = 0 there). Raises ValueError for a bad
        ``x``, naming it; NoSolutionError and DegenerateLegError as ``inverse_kinematics``.
        """
    def actuated_rates(self, x: _ArrayLike, xd: _ArrayLike) -> _F64:
        """The actuated rates q̇ = J ẋ [length/s or rad/s per leg] at pose ``x`` for the
        platform velocity ``xd`` (ẋ, ẏ, φ̇) [length/s, length/s, rad/s]: (3,) → (3,), (N, 3) →
        (N, 3). Raises ValueError for a bad argument, naming it; NoSolutionError,
        SingularityError (a leg at its type-1 singularity), DegenerateLegError.
        """
    def actuated_accelerations(self, x: _ArrayLike, xd: _ArrayLike, xdd: _ArrayLike) -> _F64:
        """The actuated accelerations q̈ = J ẍ − B⁻¹c at pose ``x``, velocity ``xd`` and
        platform acceleration ``xdd`` [per s²] (c the legs' velocity products): (3,) → (3,),
        (N, 3) → (N, 3). Raises ValueError for a bad argument, naming it; NoSolutionError,
        SingularityError, DegenerateLegError as ``actuated_rates``.
        """
    def type1_measures(self, x: _ArrayLike) -> _F64:
        """The legs' type-1 (serial) singularity measures at pose ``x``, each in [−1, 1] (no
        unit): 0 at the leg's type-1 singularity, its sign the working mode (an RRR leg's elbow
        sine, a PRR link's cosine to its rail, 1 for an RPR leg); (3,) → (3,), (N, 3) → (N, 3).
        Raises ValueError for a bad ``x``, naming it; NoSolutionError and DegenerateLegError as
        ``inverse_kinematics``.
        """
    def type2_measure(self, x: _ArrayLike) -> float | _F64:
        """The type-2 (parallel) singularity measure at pose ``x``: Hadamard's ratio
        |det Â| / Π‖row_i(Â)‖ of the unit-free A, in [0, 1] (no unit), 0 where det A = 0 (on an
        all-RPR member, that of the unit-free J_A); (3,) → float, (N, 3) → (N,). Raises ValueError
        for a bad ``x``, naming it; NoSolutionError and DegenerateLegError as
        ``inverse_kinematics``.
        """
    def conditioning(self, x: _ArrayLike) -> float | _F64:
        """σ_min/σ_max of the unit-free A at pose ``x`` (0 at a type-2 singularity, 1
        isotropic; a 3-RPR's ``Robot.conditioning``): (3,) → float, (N, 3) → (N,). Raises
        ValueError for a bad ``x``, naming it; NoSolutionError and DegenerateLegError as
        ``inverse_kinematics``.
        """
    def working_modes(self, x: _ArrayLike, q: _ArrayLike) -> npt.NDArray[np.int8]:
        """Each leg's working mode at pose ``x`` (3,) with actuated coordinates ``q`` (3,):
        (3,) int8, the sign of −B_ii, 0 where the leg is type-1 singular (measure below 1e-10);
        the loops need not close. Raises ValueError for a bad argument, naming it.
        """
    @overload
    def within_limits(self, q: tuple[float, float, float] | list[float]) -> bool: ...
    @overload
    def within_limits(self, q: _ArrayLike) -> bool | npt.NDArray[np.bool_]:
        """Whether every actuated coordinate ``q`` is within its leg's range (bounds included;
        an RRR angle read on the circle): (3,) → bool, (N, 3) → (N,) bool. Raises ValueError for
        a bad argument (wrong shape, NaN or inf, beyond the accepted domain), naming ``q``.
        """
    def check_limits(self, q: _ArrayLike) -> None:
        """Check the actuated coordinates ``q`` (3,) against the legs' ranges: returns None when
        every one is inside. Raises ValueError naming the first leg outside its range
        (``q[1]: leg 2 (RRR) angle 3.5 is outside its range [-1, 1]``) or a bad ``q``.
        """
    def assembly_modes(self, q: _ArrayLike) -> list[_FamilyMode]:
        """Every assembly mode for actuated coordinates ``q`` (3,), sorted by φ: a list of dicts
        ``pose`` (3,) [length, length, rad], ``residual`` [length] (the largest loop residual,
        after Newton's polish), ``working_modes`` (3,) int8 (each leg's, 0 where type-1
        singular), ``branch`` (the sign of det A, 0 where type-2 singular), ``type2_measure``,
        ``type1_measures`` (3,). Empty when no pose realises q; ranges are not checked; the GIL
        is released. Raises ValueError for a bad ``q``, naming it (an RPR leg's length must be
        >= 0); NoSolutionError where two distal points (base joints, elbows, sliders) coincide,
        so that the elimination does not apply.
        """
    @overload
    def forward_kinematics(
        self,
        q: _ArrayLike,
        guess: _ArrayLike | None = None,
        tol: float = 1e-12,
        max_iter: int = 50,
        *,
        return_info: Literal[False] = False,
    ) -> _F64: ...
    @overload
    def forward_kinematics(
        self,
        q: _ArrayLike,
        guess: _ArrayLike | None = None,
        tol: float = 1e-12,
        max_iter: int = 50,
        *,
        return_info: Literal[True],
    ) -> _FamilyMode | list[_FamilyMode]:
        """Direct kinematics by Newton from ``guess`` (None: the home pose): the assembly mode
        nearest it for actuated coordinates ``q``. Single (3,) → pose (3,) [length, length,
        rad]; batch (N, 3) → (N, 3), ``guess`` None, (3,) or (N, 3). ``tol`` is relative to
        ``length_scale``; ``max_iter`` caps the iterations (at most 10⁴). With
        ``return_info=True`` returns the mode's description instead (a dict of
        ``assembly_modes``; a list of them for a batch).

        Raises ValueError for a bad argument (wrong shape, NaN or inf, beyond the accepted
        domain, a negative ``max_iter``, ``tol`` <= 0), naming it; NoSolutionError when no pose
        realises q (or two distal points coincide), ConvergenceError when Newton does not meet
        ``tol`` within ``max_iter``, SingularityError (a batch names its first failing row).
        """
    def distal_points(self, x: _ArrayLike) -> _F64:
        """The distal points D_i [length] at the inverse kinematics of pose ``x`` (the legs'
        working modes): an RPR leg's base joint, an RRR leg's elbow, a PRR leg's slider; (3,) →
        (3, 2), (N, 3) → (N, 3, 2). Raises ValueError for a bad ``x``, naming it;
        NoSolutionError and DegenerateLegError as ``inverse_kinematics``.
        """
    def distal_points_at(self, q: _ArrayLike) -> _F64:
        """The distal points D_i(q_i) [length] for actuated coordinates ``q`` (any values: no
        loop is closed): an RPR leg's base joint, an RRR leg's elbow at angle q_i, a PRR leg's
        slider at position q_i on its rail (a rail's ends are the points at its range's
        bounds); (3,) → (3, 2), (N, 3) → (N, 3, 2). Raises ValueError for a bad argument
        (wrong shape, NaN or inf, beyond the accepted domain), naming ``q``.
        """
    def platform_joints(self, x: _ArrayLike) -> _F64:
        """The platform joints C_i = p + R(φ)·P_i [length] at pose ``x``, base frame: (3,) → (3,
        2), (N, 3) → (N, 3, 2); any pose (no inverse kinematics). Raises ValueError for a bad
        ``x``, naming it.
        """
    def workspace_map(self, phi: float, n: int = 201) -> _FamilyMap:
        """Maps at orientation ``phi`` [rad] on an ``n`` × ``n`` grid covering every leg's reach
        (the bounding box enlarged by 5 %), computed without the GIL on all cores: a dict of
        ``x`` (n,), ``y`` (n,) [length], ``phi``, and (n, n) arrays indexed [j, i] (row y_j,
        column x_i): ``reachable`` bool (every leg reaches its joint in its working mode),
        ``inside`` bool (reachable and within every range), ``type2`` (the type-2 measure),
        ``type1`` (the smallest |type-1 measure| of the legs), ``conditioning`` (each 0 where
        not reachable). Raises ValueError for a non-finite ``phi`` or ``n`` outside 2..10000.
        """
    def workspace_area(self, phi: float, n: int = 201) -> float:
        """The area [length²] of the constant-orientation workspace at ``phi`` [rad]: the nodes
        ``inside`` of ``workspace_map(phi, n)``, each its grid cell (any member; converges with
        ``n``). Raises ValueError for a non-finite ``phi`` or ``n`` outside 2..10000.
        """
    def constant_orientation_workspace_area(self, phi: float) -> float | None:
        """The exact area [length²] of the constant-orientation workspace at ``phi`` [rad] where
        every leg's reach is an annulus (RPR legs, RRR legs with unlimited angles; the working
        modes do not restrict it), from its boundary arcs; None for a member with a PRR leg or
        an RRR leg of limited angles (use ``workspace_area``). Raises ValueError for a
        non-finite ``phi``.
        """
    def to_mjcf(
        self,
        *,
        timestep: float = 0.0001,
        impedance: float = 0.9999,
        time_constant: float = 0.0002,
        iterations: int = 100,
        tolerance: float = 1e-10,
    ) -> str:
        """This member as a MuJoCo model (an MJCF string for ``mujoco.MjModel.from_xml_string``):
        the 3-RPR's open tree closed by three ``connect`` equalities ``loop_i``, per leg kind its
        bodies and joints (RPR: hinge ``base_i`` and slide ``slide_i``; RRR: hinges ``base_i``
        (actuated, θ_i) and ``elbow_i``; PRR: slide ``rail_i`` (actuated, s_i) and hinge
        ``slider_joint_i``), the platform on slides and a hinge, motors ``act_i`` on the
        actuated joints. The links carry placeholder inertia (mass 1, slender bars) until the
        family's dynamics: the model is for kinematics (loop residuals, Jacobians). ``qpos`` and
        ``qvel`` per leg, then (x, y, φ): see ``mujoco_state``.

        ``timestep`` [s]; ``impedance`` d of the loops' ``solimp`` in (0, 1); ``time_constant``
        [s] of their ``solref``; ``iterations``, ``tolerance`` of the constraint solver. Raises
        ``ValueError`` for a setting out of range.
        """
    def mujoco_state(self, x: _ArrayLike, xd: _ArrayLike) -> tuple[_F64, _F64]:
        """MuJoCo's ``(qpos, qvel)``, each (9,), of the model of ``to_mjcf`` for the platform
        state ``x`` (3,), ``xd`` (3,) (base frame), through the inverse kinematics in the legs'
        working modes: per leg ``(α_i, q_i)`` (RPR), ``(θ_i, ψ_i)`` (RRR: ψ the elbow's angle,
        the distal link's relative to the proximal), ``(s_i, γ_i)`` (PRR: γ the distal link's
        absolute angle), then ``(x, y, φ)``, and their rates. Raises ValueError for a bad
        argument, naming it; NoSolutionError where a leg cannot reach its joint;
        SingularityError where a leg is type-1 singular; DegenerateLegError for a zero-length
        leg.
        """
    def reachable_orientations(self, point: _ArrayLike) -> _F64:
        """The orientations at which the platform origin can be at ``point`` (2,) with every leg
        reaching its joint in its working mode within its range: (K, 2) intervals [lo, hi]
        (radians) sorted, lo in [−π, π), an interval across ±π given once with hi > π; [[−π, π]]
        for every orientation; (0, 2) for none. Exact where every leg's reach is an annulus
        (RPR legs, RRR legs with unlimited angles), else ``reachable_orientations_sampled``
        with 3600 samples. Raises ValueError for a bad ``point``, naming it.
        """
    def reachable_orientations_sampled(self, point: _ArrayLike, samples: int = 3600) -> _F64:
        """``reachable_orientations`` by sampling ``samples`` orientations evenly over the circle
        (8 ≤ samples ≤ 10⁶), each change refined by bisection to 1e-12 rad: an interval
        narrower than 2π/samples may be missed. Raises ValueError for a bad argument, naming
        it.
        """
    def mode_changes(
        self,
        q: _ArrayLike,
        *,
        joint_ranges: _ArrayLike | None = None,
        nodes: int = 17,
        progress: bool | Callable[[int, int], object] | None = None,
    ) -> _FamilyModeChanges:
        """Which assembly modes of ``q`` (3,) can be joined without a singularity — neither
        det A = 0 (type 2) nor a leg's type-1 singularity, so every leg keeps its working mode
        (an RRR elbow never flips) — by a search of the joint space: a lattice of ``nodes`` per
        axis (3 to 201) through q over ``joint_ranges`` ((3, 2) rows (min, max) [length, or rad
        for an RRR leg]; default each leg's range, an RRR leg's whole circle searched as
        [q_i − π, q_i + π]; min == max holds that leg fixed; an RPR row needs min >= 0), every
        mode of every node, linked by Newton continuation that keeps the sign of det J and the
        working modes. A dict: ``modes`` (k, 3) poses, ``branch`` (k,) int8 (sign of det A),
        ``working_modes`` (k, 3) int8, ``component`` (k,) (equal labels: joined), ``paths`` a
        list of dicts ``{"from", "to", "q" (N, 3), "poses" (N, 3), "det" (N,),
        "min_measure"}`` (closed joint-space paths from q back to q carrying mode ``from`` into
        mode ``to``), ``lattice`` (3,), ``vertices``, ``edges``. ``progress``: True for a
        bar, or a callable (done, total). The GIL is released. Raises ValueError for a bad
        argument, naming it (also a q outside ``joint_ranges``); NoSolutionError where two
        distal points coincide.
        """

    @property
    def inertia(self) -> _MechanismInertia:
        """The mass properties, friction and gravity (docs/model.md §12), a dict:
        ``{"platform": {"mass", "inertia"}, "gravity": (gx, gy), "legs": [3 × {"proximal":
        {"mass", "com", "inertia"}, "distal": {…}, "actuator_damping", "passive_damping",
        "platform_damping"}]}``. The proximal body is an RPR leg's cylinder, an RRR leg's
        proximal link, a PRR leg's slider (its com and inertia unused); the distal body an
        RPR leg's piston (its com measured from the platform joint), an RRR or PRR leg's distal
        link (com from the elbow or slider joint). The passive damping is an RPR leg's base
        revolute's, an RRR leg's elbow's, a PRR leg's slider revolute's.
        """
    def with_inertia(self, inertia: Mapping[str, object]) -> Mechanism:
        """This mechanism with other mass properties: ``inertia`` a dict of the shape of
        ``Mechanism.inertia``, any key left out keeping its current value (``legs`` a list of
        3 dicts, each partial too). Raises ValueError for an unknown key, a value that is not
        a number, a negative mass, inertia or friction, a platform mass or inertia that is not
        positive (the message names the entry).
        """
    def forward_dynamics(
        self,
        x: _ArrayLike,
        xd: _ArrayLike,
        tau: _ArrayLike,
        form: Literal["minimal", "kkt"] = "minimal",
        *,
        wrench: _ArrayLike | None = None,
    ) -> _F64:
        """Forward dynamics: the platform acceleration ẍ for the actuated efforts ``tau`` (a
        force for an RPR or PRR leg, a torque for an RRR leg) at pose ``x`` and velocity
        ``xd``, with an optional platform ``wrench`` (Fx, Fy, Mz about the platform frame's
        origin): (3,) → (3,), (N, 3) → (N, 3). ``form`` "minimal" (M ẍ + h = Jᵀ τ, the fast
        path) or "kkt" (every body in absolute coordinates with the joints as constraints: the
        independent route, dense). Raises ValueError for a bad argument, naming it, or an
        unknown form; NoSolutionError where a leg cannot reach its joint, SingularityError
        where a leg is type-1 singular, DegenerateLegError (the row named in a batch).
        """
    def inverse_dynamics(
        self, x: _ArrayLike, xd: _ArrayLike, xdd: _ArrayLike, *, wrench: _ArrayLike | None = None
    ) -> _F64:
        """Inverse dynamics: the actuated efforts τ = J⁻ᵀ(M ẍ + h) for pose ``x``, velocity
        ``xd`` and acceleration ``xdd``, with an optional platform ``wrench``: (3,) → (3,),
        (N, 3) → (N, 3). Raises ValueError for a bad argument, naming it; SingularityError at
        a type-1 or type-2 singularity (no τ gives every acceleration there), NoSolutionError,
        DegenerateLegError (the row named in a batch).
        """
    def simulate(
        self,
        x0: _ArrayLike,
        xd0: _ArrayLike,
        tau: JointComputedTorque
        | OperationalComputedTorque
        | PdGravity
        | _ArrayLike
        | Callable[[float, _F64, _F64], _ArrayLike]
        | None = None,
        duration: float = 1.0,
        dt: float = 0.001,
        method: Literal["rk4", "dopri5"] = "rk4",
        *,
        rtol: float = 1e-09,
        atol: float = 1e-12,
        enforce_limits: bool = True,
        hold: bool = False,
        wrench: _ArrayLike | None = None,
    ) -> _FamilyTrajectory:
        """Simulate from ``x0``, ``xd0`` for ``duration`` under the actuated efforts ``tau``,
        recording every ``dt`` (docs/model.md §12). ``tau``: a built-in controller
        (``JointComputedTorque``, ``OperationalComputedTorque``, ``PdGravity`` whose ``model`` is a
        Mechanism with this one's leg kinds: the loop runs in Rust), a callable
        ``(t, x, xd) -> (3,)`` (called at every integrator stage, or once per step with
        ``hold=True``), a constant (3,) array, or an (N, 3) array of samples held over each
        step; None: no effort.
        ``method``: "rk4" (fixed step dt) or "dopri5" (``rtol``/``atol``, adaptive between
        output times). ``enforce_limits``: stop when a leg leaves its range. ``wrench``: a
        constant platform wrench.

        Returns a dict of arrays, one row per sample: ``t`` (N,), ``pose``, ``velocity``,
        ``acceleration``, ``actuated``, ``actuated_rates``, ``effort`` (N, 3),
        ``kinetic_energy``, ``potential_energy``, ``dissipation`` (N,). A run that cannot go on
        raises WorkspaceError (a leg left its range) or SimulationError (a leg at its type-1
        singularity or the edge of its reach — an RRR elbow never flips silently —, a
        non-finite state, an integrator failure), with the samples so far (that dict) in the
        exception's ``trajectory`` and the time in ``time``; ValueError for a bad argument,
        naming it. An exception raised by the ``tau`` callable propagates unchanged.
        """
    def mass_matrix(self, x: _ArrayLike) -> _F64:
        """The mass matrix M(x) of the minimal form, symmetric positive definite: (3,) → (3, 3),
        (N, 3) → (N, 3, 3). Raises ValueError for a bad ``x``; NoSolutionError,
        SingularityError (a type-1 singular leg), DegenerateLegError.
        """
    def bias_forces(
        self, x: _ArrayLike, xd: _ArrayLike, *, wrench: _ArrayLike | None = None
    ) -> _F64:
        """The bias forces h(x, ẋ) (3,) of M ẍ + h = Jᵀ τ: the velocity terms minus gravity,
        friction and the ``wrench``; one state. Raises ValueError for a bad argument, naming
        it; NoSolutionError, SingularityError, DegenerateLegError.
        """
    def kinetic_energy(self, x: _ArrayLike, xd: _ArrayLike) -> float | _F64:
        """The kinetic energy of the platform and the legs' bodies: (3,) → float, (N, 3) → (N,).
        Raises as ``mass_matrix``, and ValueError for a bad ``xd``.
        """
    def potential_energy(self, x: _ArrayLike) -> float | _F64:
        """Gravity's potential energy of the platform and the legs' bodies (0 without gravity):
        (3,) → float, (N, 3) → (N,). Raises as ``mass_matrix``.
        """
    def dissipation(self, x: _ArrayLike, xd: _ArrayLike) -> float | _F64:
        """The power the joints' viscous friction dissipates (≥ 0): (3,) → float, (N, 3) →
        (N,). Raises as ``kinetic_energy``.
        """

class _FamilyTrajectory(TypedDict):
    t: _F64
    pose: _F64
    velocity: _F64
    acceleration: _F64
    actuated: _F64
    actuated_rates: _F64
    effort: _F64
    kinetic_energy: _F64
    potential_energy: _F64
    dissipation: _F64

class _LinkInertia(TypedDict):
    mass: float
    com: float
    inertia: float

class _LegInertia(TypedDict):
    proximal: _LinkInertia
    distal: _LinkInertia
    actuator_damping: float
    passive_damping: float
    platform_damping: float

class _PlatformInertia(TypedDict):
    mass: float
    inertia: float

class _MechanismInertia(TypedDict):
    platform: _PlatformInertia
    gravity: tuple[float, float]
    legs: list[_LegInertia]

class _StrokeExit(TypedDict):
    t: float | None
    pose: _F64
    leg: int
    length: float
    stroke: tuple[float, float]
    message: str

@final
class Trajectory:
    """A simulated run (``rpr3.simulate``): one sample per output time t_k = k·dt, as numpy arrays."""

    @property
    def t(self) -> _F64:
        """Time (N,) [s]."""
    @property
    def pose(self) -> _F64:
        """Platform pose (N, 3) [length, length, rad]."""
    @property
    def velocity(self) -> _F64:
        """Platform velocity (N, 3) [length/s, length/s, rad/s]."""
    @property
    def acceleration(self) -> _F64:
        """Platform acceleration (N, 3) [length/s², length/s², rad/s²]."""
    @property
    def leg_lengths(self) -> _F64:
        """Leg lengths q (N, 3) [length]."""
    @property
    def leg_rates(self) -> _F64:
        """Leg rates q̇ (N, 3) [length/s]."""
    @property
    def base_angles(self) -> _F64:
        """Base joint angles θ_i (absolute leg angles) (N, 3) [rad]."""
    @property
    def platform_angles(self) -> _F64:
        """Platform joint angles γ_i = θ_i − φ (N, 3) [rad]."""
    @property
    def force(self) -> _F64:
        """Actuator forces τ (N, 3) [force]."""
    @property
    def reactions(self) -> _F64:
        """Joint reactions (N, 3, 2) [force]: the force leg i exerts on the platform, base frame."""
    @property
    def kinetic_energy(self) -> _F64:
        """Kinetic energy (N,) [mass·length²/s²]."""
    @property
    def potential_energy(self) -> _F64:
        """Gravity's potential energy (N,) [mass·length²/s²]."""
    @property
    def det_jacobian(self) -> _F64:
        """det J_A (N,)."""
    @property
    def closure_residual(self) -> _F64:
        """Loop-closure residual ‖Φ‖ (N,) [length]; 0 for the minimal form."""
    @property
    def steps(self) -> tuple[int, int]:
        """Accepted and rejected steps of the adaptive integrator, (accepted, rejected); (0, 0) for
        RK4.
        """
    def __len__(self) -> int:
        """The number of samples N."""
    def to_mcap(
        self,
        path: str | os.PathLike[str],
        robot: Robot | None = None,
        *,
        metres_per_unit: float = 0.01,
        compression: Literal["zstd", "lz4", "none"] = "zstd",
        chunk_size: int = 1048576,
        singularity_threshold: float = 0.05,
        scene: bool = True,
        scene_rate: float | None = 60.0,
    ) -> _LogStats:
        """Write the run to an MCAP log at ``path`` that opens in Foxglove (docs/logs.md): the
        mechanism in 3D (``robot``, default the reference design; lengths × ``metres_per_unit``
        metres), every signal as JSON, events. ``compression``: "zstd" (default) | "lz4" |
        "none"; ``chunk_size``: bytes per chunk before compression; ``singularity_threshold``:
        the conditioning below which the run is reported near a singularity; ``scene``: draw the
        mechanism; ``scene_rate``: how often, Hz of run time (default 60, Foxglove's frame rate;
        None: every step; the signals are at every step whatever the rate).
        ``compression="none", scene_rate=None``: the largest log, every step drawn. Returns
        ``{"steps", "messages", "bytes"}``. Raises ValueError when the run's
        leg lengths do not match ``robot`` or a setting is out of range, OSError when the file
        cannot be written.
        """

def simulate(
    robot: Robot,
    pose0: _ArrayLike,
    velocity0: _ArrayLike,
    force: Callable[[float, _F64, _F64], _ArrayLike] | _ArrayLike | None = None,
    duration: float = 1.0,
    dt: float = 1e-3,
    method: Literal["rk4", "dopri5"] = "rk4",
    form: Literal["minimal", "kkt", "quasi"] = "minimal",
    *,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    baumgarte: tuple[float, float] = (10.0, 10.0),
    projection: bool = True,
    enforce_strokes: bool = True,
    hold: bool = False,
    wrench: _ArrayLike | None = None,
    log: str | os.PathLike[str] | Logger | None = None,
    live: bool | int | LiveServer | None = None,
) -> Trajectory:
    """Simulate ``robot`` from ``pose0`` (3,) [length, length, rad] and ``velocity0`` (3,)
    [length/s, length/s, rad/s] for ``duration`` [s] under ``force``, recording every ``dt`` [s]
    (docs/dynamics.md).

    ``force``: a callable ``(t, pose, velocity) -> (3,)`` [force] (called at every integrator stage,
    or once per step with ``hold=True``), a controller object, a constant (3,) array, an (N, 3)
    array of samples held over each step (sample k acts on [k·dt, (k+1)·dt)), or None (no force).
    ``method``: "rk4" (fixed step dt) or "dopri5" (Dormand–Prince 5(4), ``rtol``/ ``atol``, adaptive
    between output times). ``form``: "minimal", "kkt" or "quasi" (the 9-coordinate forms are
    stabilised by ``baumgarte`` = (α, β) [1/s] and, if ``projection``, projected onto the
    constraints after every step). ``enforce_strokes``: stop when a leg leaves its stroke.
    ``wrench``: (3,) external wrench on the platform. ``log``: a path or an ``rpr3.Logger`` to
    stream the run into; ``live``: True (port 8765), a port or an ``rpr3.LiveServer`` to serve it to
    Foxglove as it goes. Returns a Trajectory.

    Raises ValueError for bad settings or arguments (``duration / dt`` at most 10⁷ samples);
    WorkspaceError (a stroke left, a leg of zero length) or SimulationError (a non-finite state, an
    integrator failure, a singularity in the quasi form) with the samples so far in ``trajectory``
    and the time in ``time``; an exception raised by the force callable propagates unchanged;
    LogError/OSError when the log cannot be written.
    """

# --- references, CLIK, controllers, scenarios -------------------------------------------

_GainLike = float | _ArrayLike

@final
class Reference:
    """A reference motion x_d(t) with its velocity and acceleration [length, length, rad and their
    rates]. Build one with the static constructors (``constant``, ``sinusoids``, ``quintic``,
    ``sampled``, ``callable``, ``report``), evaluate it with ``sample(t)``.
    """

    @staticmethod
    def constant(pose: _ArrayLike) -> Reference:
        """A constant pose ``pose`` (3,) [length, length, rad]. Raises ValueError for a bad pose."""
    @staticmethod
    def sinusoids(offset: _ArrayLike, terms: list[tuple[int, float, float, float]]) -> Reference:
        """``offset + Σ A sin(ω t + ψ)`` per coordinate: ``offset`` (3,); ``terms`` a list of
        ``(coordinate, amplitude, omega, phase)`` with coordinate 0 (x), 1 (y) or 2 (φ),
        amplitude [length or rad], omega [rad/s], phase [rad]. Raises ValueError for a bad
        coordinate or a non-finite number.
        """
    @staticmethod
    def quintic(start: _ArrayLike, end: _ArrayLike, duration: float, t0: float = 0.0) -> Reference:
        """A quintic rest-to-rest motion from ``start`` (3,) (at ``t0`` [s]) to ``end`` (3,) over
        ``duration`` [s] (> 0); constant outside. Raises ValueError for a bad argument.
        """
    @staticmethod
    def sampled(t: list[float] | _ArrayLike, poses: _ArrayLike) -> Reference:
        """Sampled poses ``poses`` (N, 3) at strictly increasing times ``t`` (N,) [s], N ≥ 2,
        interpolated by natural cubic splines (continuous velocity and acceleration); constant
        outside. Raises ValueError for mismatched shapes or times that do not increase.
        """
    @staticmethod
    def callable(f: Callable[[float], object]) -> Reference:
        """A Python callable ``t -> pose`` (3,) (derivatives by central differences, h = 1e-4 s) or
        ``t -> (pose, velocity, acceleration)``. Raises ValueError when ``f`` is not callable; an
        exception raised by ``f`` during a run propagates to the caller of that run.
        """
    @staticmethod
    def report(
        name: str,
        robot: Robot | Mechanism | None = None,
        at: tuple[float, float] | None = None,
    ) -> Reference:
        """The report's references around the home pose of ``robot`` (an rpr3.Robot or an
        rpr3.Mechanism; default: the reference design): "test1" (constant (70, 40, −π/6)),
        "clik-test2", "clik-test3" (at ``at`` (x, y) [length], default home), "control-test2"
        (docs/model.md §6, §8). Raises ValueError for an unknown name.
        """
    def sample(self, t: float) -> tuple[_F64, _F64, _F64]:
        """``(pose, velocity, acceleration)`` at time ``t`` [s], each (3,). Raises ValueError for a
        non-finite ``t``; an exception raised by a callable reference propagates.
        """

_ReferenceLike = Reference | Callable[[float], object] | _ArrayLike

@final
class ClikResult:
    """A CLIK run (``rpr3.clik``): numpy arrays, one row per step."""

    @property
    def t(self) -> _F64:
        """Time (N,) [s]."""
    @property
    def reference(self) -> _F64:
        """x_d(t) (N, 3) [length, length, rad]."""
    @property
    def estimate(self) -> _F64:
        """The estimate x̂(t) (N, 3) [length, length, rad] (also ``pose``)."""
    @property
    def pose(self) -> _F64:
        """The estimate x̂(t) (N, 3) [length, length, rad]."""
    @property
    def joint_reference(self) -> _F64:
        """q_d(t) = f(x_d(t)) (N, 3) [length]."""
    @property
    def joint_error(self) -> _F64:
        """e = q_d − f(x̂) (N, 3) [length]."""
    @property
    def pose_error(self) -> _F64:
        """x_d − x̂ (N, 3) [length, length, rad]."""
    @property
    def det_jacobian(self) -> _F64:
        """det J_A(x̂) (N,)."""
    @property
    def outcome(self) -> Literal["completed", "singular", "diverged"]:
        """ "completed", "singular" (the inverse law met a singular J_A) or "diverged"."""
    @property
    def verdict(self) -> Literal["reached", "not-reached", "stopped", "mode-changed"]:
        """How the run ended as a success or not: "reached" (its final pose within the tolerance of
        the reference's), "not-reached", "stopped" (``outcome`` says why) or "mode-changed" (it
        ended in another assembly mode than the reference's). The command's exit status follows
        it (docs/errors.md).
        """
    @property
    def ok(self) -> bool:
        """True when ``verdict == "reached"``."""
    @property
    def stopped_at(self) -> float | None:
        """The time [s] the run stopped early, or None."""
    def __len__(self) -> int:
        """The number of steps N."""
    def to_mcap(
        self,
        path: str | os.PathLike[str],
        robot: Robot | None = None,
        *,
        metres_per_unit: float = 0.01,
        compression: Literal["zstd", "lz4", "none"] = "zstd",
        chunk_size: int = 1048576,
        singularity_threshold: float = 0.05,
        scene: bool = True,
        scene_rate: float | None = 60.0,
    ) -> _LogStats:
        """Write the run to an MCAP log at ``path`` that opens in Foxglove (docs/logs.md): the
        mechanism in 3D (``robot``, default the reference design; lengths × ``metres_per_unit``
        metres), every signal as JSON, events. ``compression``: "zstd" (default) | "lz4" |
        "none"; ``chunk_size``: bytes per chunk before compression; ``singularity_threshold``:
        the conditioning below which the run is reported near a singularity; ``scene``: draw the
        mechanism; ``scene_rate``: how often, Hz of run time (default 60, Foxglove's frame rate;
        None: every step; the signals are at every step whatever the rate).
        ``compression="none", scene_rate=None``: the largest log, every step drawn. Returns
        ``{"steps", "messages", "bytes"}``. Raises ValueError when the run's
        leg lengths do not match ``robot`` or a setting is out of range, OSError when the file
        cannot be written.
        """

def clik(
    robot: Robot,
    reference: _ReferenceLike,
    law: Literal["inverse", "transpose", "damped"] = "inverse",
    gain: _GainLike | None = None,
    damping: float = 1.0,
    dt: float = 1e-3,
    duration: float = 10.0,
    method: Literal["euler", "rk4"] = "euler",
    start: _ArrayLike | None = None,
    singularity_threshold: float = 1e-3,
    tolerance: float | None = None,
) -> ClikResult:
    """Closed-loop inverse kinematics (docs/model.md §6): integrate x̂ so that f(x̂) tracks q_d(t) =
    f(x_d(t)). ``reference``: an rpr3.Reference, a callable t -> pose, or a (3,) pose. ``law``:
    "inverse" | "transpose" | "damped"; ``gain``: K [1/s] (a number, (3,) diagonal or (3, 3);
    default 1); ``damping``: k of the damped law; ``dt``, ``duration`` [s]; ``method``: "euler" |
    "rk4"; ``start``: x̂(0) (default the home pose). The inverse law stops with ``outcome ==
    "singular"`` where J_A(x̂) is singular (``singularity_threshold`` on the conditioning, or a
    sign change of det J_A); a run that blows up stops with "diverged". ``tolerance``: the final
    pose error [length] within which the run has reached its reference (``verdict``; default
    1e-4 × ``robot.length_scale``). Returns a ClikResult.
    Raises ValueError for bad settings (at most 10⁷ steps); an exception raised by a callable
    reference propagates.
    """

@final
class JointComputedTorque:
    """Computed torque in joint space (docs/model.md §8, through the quasi-velocities): with an
    exact model the joint errors obey q̃̈ + Kv q̃̇ + Kp q̃ = 0. Callable as (t, pose, velocity)
    -> forces.
    """

    def __new__(
        cls,
        model: Robot | Mechanism,
        reference: _ReferenceLike,
        kp: _GainLike | None = None,
        kv: _GainLike | None = None,
    ) -> JointComputedTorque:
        """``model``: the controller's robot, a Robot or a Mechanism with the plant's leg kinds (may differ from the simulated plant otherwise); ``reference``:
        an rpr3.Reference, a callable t -> pose or a (3,) pose; ``kp`` [1/s²], ``kv`` [1/s]: a
        number, (3,) or (3, 3) (defaults 20 and 10). Raises ValueError for a bad gain or
        reference.
        """
    def __call__(self, t: float, pose: _ArrayLike, velocity: _ArrayLike) -> _F64:
        """The forces τ (3,) [force] at time ``t`` [s] for the measured ``pose`` and ``velocity``
        (3,) each: the controller is the ``force`` of ``rpr3.simulate``. Raises ValueError for a
        bad argument, SingularityError where the model's J_A is singular, MassMatrixError /
        QpInfeasibleError for the limited controller's failures.
        """

@final
class OperationalComputedTorque:
    """Computed torque in operational space (docs/model.md §8): F = M (ẍ_d + Kv x̃̇ + Kp x̃) + h, τ
    = J_A⁻ᵀ F, so that x̃̈ + Kv x̃̇ + Kp x̃ = 0 with an exact model. Callable as (t, pose,
    velocity) -> forces.
    """

    def __new__(
        cls,
        model: Robot | Mechanism,
        reference: _ReferenceLike,
        kp: _GainLike | None = None,
        kv: _GainLike | None = None,
    ) -> OperationalComputedTorque:
        """``model``: the controller's robot, a Robot or a Mechanism with the plant's leg kinds (may differ from the simulated plant otherwise); ``reference``:
        an rpr3.Reference, a callable t -> pose or a (3,) pose; ``kp`` [1/s²], ``kv`` [1/s]: a
        number, (3,) or (3, 3) (defaults 20 and 10). Raises ValueError for a bad gain or
        reference.
        """
    def __call__(self, t: float, pose: _ArrayLike, velocity: _ArrayLike) -> _F64:
        """The forces τ (3,) [force] at time ``t`` [s] for the measured ``pose`` and ``velocity``
        (3,) each: the controller is the ``force`` of ``rpr3.simulate``. Raises ValueError for a
        bad argument, SingularityError where the model's J_A is singular, MassMatrixError /
        QpInfeasibleError for the limited controller's failures.
        """

@final
class PdGravity:
    """The baseline: PD on the joint errors plus gravity compensation, or with ``feedforward=True``
    plus the reference's inverse dynamics. Callable as (t, pose, velocity) -> forces.
    """

    def __new__(
        cls,
        model: Robot | Mechanism,
        reference: _ReferenceLike,
        kp: _GainLike | None = None,
        kv: _GainLike | None = None,
        feedforward: bool = False,
    ) -> PdGravity:
        """``model``: the controller's robot, a Robot or a Mechanism with the plant's leg kinds (may differ from the simulated plant otherwise); ``reference``:
        an rpr3.Reference, a callable t -> pose or a (3,) pose; ``kp`` [1/s²], ``kv`` [1/s]: a
        number, (3,) or (3, 3) (defaults 20 and 10). ``feedforward``: add the reference's inverse
        dynamics. Raises ValueError for a bad gain or reference.
        """
    def __call__(self, t: float, pose: _ArrayLike, velocity: _ArrayLike) -> _F64:
        """The forces τ (3,) [force] at time ``t`` [s] for the measured ``pose`` and ``velocity``
        (3,) each: the controller is the ``force`` of ``rpr3.simulate``. Raises ValueError for a
        bad argument, SingularityError where the model's J_A is singular, MassMatrixError /
        QpInfeasibleError for the limited controller's failures.
        """

class _LimitReports(TypedDict):
    t: _F64
    unconstrained: _F64
    applied: _F64
    force_active: npt.NDArray[np.bool_]
    stroke_active: npt.NDArray[np.bool_]
    stroke_infeasible: npt.NDArray[np.bool_]

@final
class LimitedOperational:
    """Operational-space computed torque under actuator limits: at each call a small QP on clarabel
    finds the forces closest to the computed-torque ones (in the task-space inertia's metric)
    inside the force bounds and keeping the legs' predicted lengths inside the strokes.
    """

    def __new__(
        cls,
        model: Robot,
        reference: _ReferenceLike,
        force_limit: float | None = None,
        kp: _GainLike | None = None,
        kv: _GainLike | None = None,
        *,
        force_min: _ArrayLike | None = None,
        force_max: _ArrayLike | None = None,
        horizon: float = 0.05,
    ) -> LimitedOperational:
        """``model``: the controller's robot (may differ from the simulated plant); ``reference``:
        an rpr3.Reference, a callable t -> pose or a (3,) pose; ``kp`` [1/s²], ``kv`` [1/s]: a
        number, (3,) or (3, 3) (defaults 20 and 10). ``force_limit`` [force]: |τ_i| ≤ limit, or
        ``force_min``/``force_max`` (3,); ``horizon`` [s]: how far ahead the stroke constraints
        look. Raises ValueError for bad limits (min > max, a non-positive limit), gains or
        reference.
        """
    def __call__(self, t: float, pose: _ArrayLike, velocity: _ArrayLike) -> _F64:
        """The forces τ (3,) [force] at time ``t`` [s] for the measured ``pose`` and ``velocity``
        (3,) each: the controller is the ``force`` of ``rpr3.simulate``. Raises ValueError for a
        bad argument, SingularityError where the model's J_A is singular, MassMatrixError /
        QpInfeasibleError for the limited controller's failures.
        """
    @property
    def reports(self) -> _LimitReports:
        """The per-call reports as a dict of arrays: ``t`` (N,) [s], ``unconstrained`` and
        ``applied`` (N, 3) [force], ``force_active`` and ``stroke_active`` (N, 3) bool,
        ``stroke_infeasible`` (N,) bool.
        """

class _Summary(TypedDict):
    final_error: float
    peak_error: float
    settling_time: float | None
    min_abs_det: float
    peak_force: float
    limits_active_fraction: float

@final
class ScenarioResult:
    """The result of ``rpr3.run_scenario`` or ``RunFile.run``: numpy arrays, one row per step, and
    ``summary``.
    """

    @property
    def name(self) -> str:
        """The scenario's name."""
    @property
    def t(self) -> _F64:
        """Time (N,) [s]."""
    @property
    def reference(self) -> _F64:
        """x_d(t) (N, 3) [length, length, rad]."""
    @property
    def pose(self) -> _F64:
        """The CLIK estimate or the simulated pose (N, 3) [length, length, rad]."""
    @property
    def pose_error(self) -> _F64:
        """x_d − x (N, 3) [length, length, rad]."""
    @property
    def joint_error(self) -> _F64:
        """q_d − q (N, 3) [length]."""
    @property
    def leg_lengths(self) -> _F64:
        """Leg lengths (N, 3) [length]."""
    @property
    def det_jacobian(self) -> _F64:
        """det J_A (N,)."""
    @property
    def force(self) -> _F64:
        """Actuator forces (N, 3) [force]; (0, 3) for CLIK."""
    @property
    def limits(self) -> _LimitReports:
        """The force-limited controller's per-step reports (as ``LimitedOperational.reports``; empty
        arrays otherwise).
        """
    @property
    def outcome(self) -> str:
        """ "completed", or why the run stopped early."""
    @property
    def verdict(self) -> Literal["reached", "not-reached", "stopped", "mode-changed"]:
        """How the run ended as a success or not: "reached" (its final pose within the tolerance of
        the reference's), "not-reached", "stopped" (``outcome`` says why) or "mode-changed" (it
        ended in another assembly mode than the reference's). The command's exit status follows
        it (docs/errors.md).
        """
    @property
    def ok(self) -> bool:
        """True when ``verdict == "reached"``."""
    @property
    def tolerance(self) -> float:
        """The verdict's tolerance on the final pose error ‖(x̃, ỹ, ℓ φ̃)‖ [length]."""
    @property
    def exit_code(self) -> int:
        """The ``rpr3`` command's exit status for this verdict: 0 reached, 3 not reached, 4 another
        assembly mode, 5 stopped."""
    @property
    def summary(self) -> _Summary:
        """``final_error``, ``peak_error`` (‖(x̃, ỹ, ℓ φ̃)‖ [length], ℓ = platform_radius),
        ``settling_time`` [s] (to 1 % of the initial error; None if it never settles or starts at
        zero), ``min_abs_det``, ``peak_force`` [force], ``limits_active_fraction`` (0…1).
        """
    def __len__(self) -> int:
        """The number of steps N."""
    def to_mcap(
        self,
        path: str | os.PathLike[str],
        robot: Robot | None = None,
        *,
        metres_per_unit: float = 0.01,
        compression: Literal["zstd", "lz4", "none"] = "zstd",
        chunk_size: int = 1048576,
        singularity_threshold: float = 0.05,
        scene: bool = True,
        scene_rate: float | None = 60.0,
    ) -> _LogStats:
        """Write the run to an MCAP log at ``path`` that opens in Foxglove (docs/logs.md): the
        mechanism in 3D (``robot``, default the reference design; lengths × ``metres_per_unit``
        metres), every signal as JSON, events. ``compression``: "zstd" (default) | "lz4" |
        "none"; ``chunk_size``: bytes per chunk before compression; ``singularity_threshold``:
        the conditioning below which the run is reported near a singularity; ``scene``: draw the
        mechanism; ``scene_rate``: how often, Hz of run time (default 60, Foxglove's frame rate;
        None: every step; the signals are at every step whatever the rate).
        ``compression="none", scene_rate=None``: the largest log, every step drawn. Returns
        ``{"steps", "messages", "bytes"}``. Raises ValueError when the run's
        leg lengths do not match ``robot`` or a setting is out of range, OSError when the file
        cannot be written.
        """

class _RunOutputs(TypedDict):
    log: str | None
    picture: str | None
    summary: str | None

@final
class RunFile:
    """A run file, read and checked (docs/files.md, "Run files"); ``run()`` runs it. Made by
    ``rpr3.load_run``.
    """

    @property
    def name(self) -> str:
        """The run's name (the file's ``name``, else the file name without ``.toml``)."""
    @property
    def robot(self) -> Robot:
        """The plant (a Robot)."""
    @property
    def robot_source(self) -> str:
        """Where the robot came from: a robot file's path, "reference", "inline" or "override"."""
    @property
    def law(self) -> str:
        """The law's kind: "clik-inverse", "clik-transpose", "clik-damped", "joint-computed-torque",
        "operational-computed-torque" (with force limits "operational-computed-torque-limited")
        or "pd-gravity".
        """
    @property
    def duration(self) -> float:
        """Duration [s]."""
    @property
    def outputs(self) -> _RunOutputs:
        """The outputs to write: ``{"log", "picture", "summary"}``, each a file name relative to the
        output folder, or None.
        """
    def check(self) -> None:
        """Check the run without running it: its reference, sampled every 10 ms, and a
        controller's start keep every leg inside its stroke (``Robot.reference_stroke_exit``;
        not checked for a controller with ``enforce_strokes = false``). Raises ValueError naming
        the file, the key (``reference.poses[2]``, ``reference.pose``, ``start``) and the line.
        """
    def check_outputs(self, out: str | os.PathLike[str]) -> None:
        """Check that the outputs the run names can be written under the folder ``out``: each
        file's folder exists or can be created, and is writable. Raises ValueError naming the
        file, the key (``output.log``, ...) and the line.
        """
    def run(self) -> ScenarioResult:
        """Run it (the GIL is released) after ``check()``: a ScenarioResult. A run that stops
        early (a singularity, a stroke left) is a result whose ``outcome`` says why. Raises
        ValueError (``check``'s) for a reference that leaves the strokes.
        """

def load_run(path: str | os.PathLike[str], robot: Robot | None = None) -> RunFile:
    """Read and check a run file at ``path`` (TOML: docs/files.md, "Run files"); ``robot`` replaces
    the robot it names (references relative to the home pose follow it). Raises ValueError naming
    the file, the key and the line for a bad file, OSError when it cannot be read.
    """

def scenarios() -> list[str]:
    """The names of the report's scenarios (a list of str). Raises nothing."""

class _Scenario(TypedDict):
    name: str
    description: str
    kind: Literal["clik", "joint", "operational"]
    reference: Literal["test1", "clik-test2", "clik-test3", "control-test2"]
    duration: float
    gain: float | None
    kp: float | None
    kv: float | None
    force_limit: float | None

def scenario_table() -> list[_Scenario]:
    """The core's table of the report's scenarios, in ``scenarios()``' order: a list of dicts
    ``{"name", "description", "kind" ("clik" | "joint" | "operational"), "reference" (a name of
    ``Reference.report``), "duration" [s], "gain" (CLIK's K = gain·I, or None), "kp", "kv" (the
    controllers' gains, or None), "force_limit" (or None)}``. Raises nothing.
    """

def run_scenario(
    name: str,
    robot: Robot | None = None,
    *,
    law: Literal["inverse", "transpose", "damped"] | None = None,
    gain: float | None = None,
    damping: float | None = None,
    dt: float | None = None,
    duration: float | None = None,
    method: Literal["euler", "rk4"] | None = None,
    at: tuple[float, float] | None = None,
    kp: float | None = None,
    kv: float | None = None,
    force_limit: float | None = None,
    model: Robot | None = None,
    tolerance: float | None = None,
) -> ScenarioResult:
    """Run a named scenario of the report (see ``scenarios()``) on ``robot`` (default: the reference
    design), with optional overrides: ``law``, ``gain`` [1/s], ``damping``, ``dt``, ``duration``
    [s], ``method`` ("euler" | "rk4"), ``at`` ((x, y) [length] of clik-test3), ``kp`` [1/s²],
    ``kv`` [1/s], ``force_limit`` [force], ``model`` (the controller's robot, for a mismatch
    study), ``tolerance`` [length] (the verdict's, default 1e-4 × ``robot.length_scale``).
    Returns a ScenarioResult. Raises ValueError for an unknown name or an override that
    does not apply or is out of range.
    """

# ---- Identification: the submodule rpr3.ident (its stubs: ident.pyi) --------------------

__all__ += ["IdentificationError", "ident"]

class IdentificationError(Error):
    """Identification failed: data that do not excite the parameters, or the conic solver failed."""

# ---- MCAP logs (issue 5) ----------------------------------------------------------------

class _LogStats(TypedDict):
    steps: int
    messages: int
    bytes: int

class LogError(Error):
    """A log that cannot be written, read or repaired: not an MCAP file, not a log of rpr3, damaged where it should be whole; or a live view whose server cannot start."""

@final
class Logger:
    """A log written step by step (an MCAP file that opens in Foxglove): ``log(t, pose, ...)`` per
    step, ``event`` for notes, ``close()`` (or a ``with`` block) to write the summary. Also the
    ``log=`` of ``rpr3.simulate``.
    """

    def __new__(
        cls,
        path: str | os.PathLike[str],
        robot: Robot | None = None,
        *,
        metres_per_unit: float = 0.01,
        compression: Literal["zstd", "lz4", "none"] = "zstd",
        chunk_size: int = 1048576,
        singularity_threshold: float = 0.05,
        scene: bool = True,
        scene_rate: float | None = 60.0,
    ) -> Logger:
        """Open ``path`` for writing. ``robot``: the mechanism drawn (default the reference design);
        ``metres_per_unit``: metres per model unit in the 3D scene (default 0.01: the report's
        centimetres); ``compression``: "zstd" (default), "lz4" or "none"; ``chunk_size``: bytes
        per chunk before compression (a run killed half-way loses at most the chunk being
        filled); ``singularity_threshold``: the conditioning below which an event reports a near
        singularity; ``scene``: draw the mechanism; ``scene_rate``: how often, Hz of run time
        (default 60, Foxglove's frame rate; None: every step; the signals are at every step
        whatever the rate). Raises ValueError for a bad setting, OSError
        when the file cannot be created.
        """
    def log(
        self,
        t: float,
        pose: _ArrayLike,
        *,
        velocity: _ArrayLike | None = None,
        acceleration: _ArrayLike | None = None,
        reference: _ArrayLike | None = None,
        joint_reference: _ArrayLike | None = None,
        leg_lengths: _ArrayLike | None = None,
        leg_rates: _ArrayLike | None = None,
        base_angles: _ArrayLike | None = None,
        platform_angles: _ArrayLike | None = None,
        pose_error: _ArrayLike | None = None,
        joint_error: _ArrayLike | None = None,
        force: _ArrayLike | None = None,
        reactions: _ArrayLike | None = None,
        det_jacobian: float | None = None,
        kinetic_energy: float | None = None,
        potential_energy: float | None = None,
        closure_residual: float | None = None,
    ) -> None:
        """Log one step at time ``t`` [s] (≥ 0, non-decreasing) with the platform ``pose`` (3,) and
        whatever else the run has, each (3,) unless noted: ``velocity``, ``acceleration``,
        ``reference`` (x_d), ``joint_reference`` (q_d), ``leg_lengths``, ``leg_rates``,
        ``base_angles``, ``platform_angles``, ``pose_error``, ``joint_error``, ``force``,
        ``reactions`` (3, 2), and the scalars ``det_jacobian``, ``kinetic_energy``,
        ``potential_energy``, ``closure_residual``. What is left out and the geometry gives is
        derived from the pose; non-finite values are flagged in the log, not written. Raises
        ValueError for a bad shape, a time that goes back or a closed log, OSError when writing
        fails.
        """
    def event(
        self, t: float, message: str, level: Literal["debug", "info", "warning", "error"] = "info"
    ) -> None:
        """Log an event (a ``foxglove.Log`` on ``/rpr/events``) at time ``t`` [s]: ``message`` with
        ``level`` "debug", "info", "warning" or "error". Raises ValueError for a bad level or
        time, or a closed log.
        """
    def outcome(self, message: str, normal: bool = True) -> None:
        """Record how the run ended: ``message``, ``normal`` False for an abnormal end (an event at
        the last step; the ``rpr3.run`` metadata). Raises ValueError for a closed log.
        """
    def flush(self) -> None:
        """Finish the current chunk and write it out now. Raises ValueError for a closed log,
        OSError when writing fails.
        """
    def close(self) -> _LogStats:
        """Write the summary and close the file; returns ``{"steps", "messages", "bytes"}``. Raises
        ValueError when closed twice, OSError when writing fails.
        """
    @property
    def steps(self) -> int:
        """Steps logged so far."""
    @property
    def closed(self) -> bool:
        """Whether the log is closed."""
    @property
    def path(self) -> str:
        """The file's path."""
    def __enter__(self) -> Logger:
        """The logger itself, for a ``with`` block."""
    def __exit__(self, *_args: object) -> bool:
        """Close the log (also when the block raised: a log of what ran is still whole); returns
        False (the exception, if any, propagates). Raises what ``close`` raises.
        """

@final
class LogData:
    """A log read back by ``rpr3.read_log``: signals by name as numpy arrays, events, metadata, and
    whether the file was whole.
    """

    def __getitem__(self, key: str, /) -> npt.NDArray[np.float64] | npt.NDArray[np.bool_]:
        """A signal by name ``key``: (N,) for scalars, (N, 3) for poses and per-leg values, (N, 3,
        2) for ``reactions``, booleans for ``force_active``, ``stroke_active``,
        ``stroke_infeasible``; NaN where a step did not have the value. Raises KeyError for an
        unknown name.
        """
    def __contains__(self, key: str, /) -> bool:
        """Whether the log has the signal ``key``. Raises nothing."""
    def keys(self) -> list[str]:
        """The signal names (a list of str)."""
    @property
    def signals(self) -> dict[str, npt.NDArray[np.float64] | npt.NDArray[np.bool_]]:
        """Every signal, name → array."""
    @property
    def t(self) -> _F64:
        """Time (N,) [s]."""
    @property
    def events(self) -> list[tuple[float, str, str]]:
        """The events: a list of ``(t, level, message)``, level "debug" | "info" | "warning" |
        "error".
        """
    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """The metadata records, name → {key: value} (``rpr3``: robot and scale; ``rpr3.run``:
        steps, outcome).
        """
    @property
    def topics(self) -> dict[str, int]:
        """Messages per topic, name → count."""
    @property
    def complete(self) -> bool:
        """Whether the file is whole (summary, indexes, footer); False for a run cut short, whose
        finished chunks were read.
        """
    @property
    def stopped(self) -> str | None:
        """Why reading stopped before the end of a file cut short, or None."""
    def __len__(self) -> int:
        """The number of steps N."""

def read_log(path: str | os.PathLike[str]) -> LogData:
    """Read an MCAP log written by rpr3 (``to_mcap``, ``rpr3.Logger``, ``simulate(log=...)``) at
    ``path``: a LogData with the signals as numpy arrays. A file cut short is read up to its last
    whole chunk, with ``complete`` False. Raises OSError if the file cannot be read, LogError if
    it is not an rpr3 log or is damaged.
    """

# --- design studies (rpr3.design) ---

class _Metric(TypedDict):
    name: str
    unit: str
    kind: Literal["real", "count", "flag"]
    definition: str

def design_metrics() -> list[_Metric]:
    """The core's design metrics, in the columns' order: a list of dicts ``{"name", "unit",
    "kind" ("real" | "count" | "flag"), "definition"}``. Raises nothing.
    """

def reference_family(params: Mapping[str, float]) -> Robot:
    """The member of the core's reference family with ``params`` (a mapping of parameter name to
    number; the missing ones at the reference design's values). Raises ValueError for an unknown
    parameter, a value that is not a number, ``stroke_min >= stroke_max`` or an invalid design.
    """

class _Defaults(TypedDict):
    design_orientations: tuple[float, ...]
    design_grid_nodes: int
    design_quantile: float
    live_host: str
    live_port: int
    live_speed: float
    live_wait: float

def defaults() -> _Defaults:
    """The core's defaults that the Python package shows in its own signatures and options, a
    dict: ``design_orientations`` (tuple of float, rad), ``design_grid_nodes`` (int),
    ``design_quantile`` (float) of ``rpr3.design.evaluate``; ``live_host`` (str), ``live_port``
    (int), ``live_speed`` (float) of ``rpr3.LiveServer``; ``live_wait`` (float, s) of
    ``LiveServer.wait_for_client``. Raises nothing.
    """

def evaluate_designs(
    robots: Sequence[Robot],
    *,
    models: Sequence[Robot] | None = None,
    orientations: Sequence[float] = [0.0],
    grid_nodes: int = 41,
    quantile: float = 0.05,
    region: tuple[float, float, float, float, int] | None = None,
    mode_pose: _ArrayLike | None = None,
    cuspidal: int | None = None,
    cuspidal_ranges: Sequence[tuple[float, float]] | None = None,
    task: dict[str, Any] | None = None,
    threads: int | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> dict[str, npt.NDArray[np.float64] | npt.NDArray[np.int64]]:
    """Every design metric of many designs ``robots`` on all cores (the GIL released): a dict of
    (N,) arrays, one per metric (units and definitions in ``rpr3.design.METRICS``); NaN where not
    asked. ``models``: the controllers' robots (default the designs); ``orientations`` [rad];
    ``grid_nodes`` per axis (2…1001); ``quantile`` (0…1); ``region`` (x_min, x_max, y_min, y_max,
    nodes); ``task`` ``{"scenario": name}`` or ``{"reference": (t, poses), "controller": "joint"
    | "operational"}`` with optional dt, duration, kp, kv, force_limit; ``threads``: a pool of
    that many threads; ``progress`` a callable (done, total). Raises ValueError for bad settings;
    a design's kinematic failure is raised as its rpr3.Error with the design's index.
    """

class _RepairReport(TypedDict):
    already_complete: bool
    messages: int
    steps: int
    chunks: int
    bytes_in: int
    bytes_out: int
    stopped: str | None
    path: str

def repair_log(
    path: str | os.PathLike[str], output: str | os.PathLike[str] | None = None
) -> _RepairReport:
    """Rewrite a log cut short by a crash (``path``) into a complete, indexed MCAP file holding
    every finished chunk, written to ``output`` (default: over ``path``, through a temporary
    file); a complete file is left as it is. Returns ``{"already_complete", "messages", "steps",
    "chunks", "bytes_in", "bytes_out", "stopped", "path"}``. Raises OSError if the file cannot be
    read or written, LogError if it is not an MCAP file.
    """

@final
class LiveServer:
    """A live view of runs for Foxglove: a WebSocket server ("Open connection → Foxglove WebSocket →
    ``url``") serving each run given to it, paced to wall time. No client can stall it: one that
    stops reading (a backgrounded browser tab) has at most 16384 messages queued (about 5 MB; the
    oldest dropped to make room), the run keeps its pace, and ``close()`` takes at most 0.5 s,
    cutting off the clients that do not read (``cut_off``).
    """

    def __new__(
        cls, port: int = 8765, *, host: str = "127.0.0.1", speed: float = 1.0
    ) -> LiveServer:
        """Start serving on ``host`` (default "127.0.0.1") and ``port`` (default 8765; 0 picks a
        free one); ``speed``: simulated seconds per second (default 1; ``inf``: no wait). Raises
        ValueError for a speed that is not > 0, LogError when the server cannot start (the port
        is taken).
        """
    @property
    def url(self) -> str:
        """The address to open in Foxglove, ``ws://host:port``."""
    @property
    def port(self) -> int:
        """The port served on."""
    @property
    def closed(self) -> bool:
        """Whether the server is stopped."""
    def wait_for_client(self, timeout: float = 60.0, settle: float = 0.5) -> bool:
        """Wait until a client has subscribed to its topics (no new subscription for ``settle`` [s]
        after the first) or ``timeout`` [s] has passed. Returns whether a client subscribed.
        Raises ValueError for a negative time.
        """
    @property
    def cut_off(self) -> int:
        """Clients cut off when the server closed: they had stopped reading, and what was queued
        for them was dropped (0 while it is open)."""
    def close(self) -> None:
        """Stop serving, in at most 0.5 s: the reading clients get what is queued for them
        (0.3 s), then the clients are disconnected; those that have not closed 0.2 s later are
        cut off (``cut_off``). Closing twice does nothing; raises nothing.
        """
    def __enter__(self) -> LiveServer:
        """The server itself, for a ``with`` block."""
    def __exit__(self, *_args: object) -> bool:
        """Stop serving; returns False (the exception, if any, propagates). Raises nothing of its
        own.
        """

def serve_live(
    run: Trajectory | ClikResult | ScenarioResult, server: LiveServer, robot: Robot | None = None
) -> _LogStats:
    """Serve a finished ``run`` (a Trajectory, ClikResult or ScenarioResult) live through
    ``server``, paced to wall time at its speed: the same messages its log holds, ``robot`` drawn
    (default the reference design). Returns ``{"steps", "messages", "bytes"}`` (``bytes`` 0).
    Raises ValueError for a run that does not match ``robot`` or a closed server.
    """
