# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Configuration-space artificial potential fields: liu_apf and hybrid_apf.

docs/physics.md section 6. On the joint grid, with q_goal the goal:

    U(q) = 1/2 k_a |q - q_goal|^2                                  attractive
         + 1/2 eta (1/rho(q) - 1/rho0)^2   where rho(q) <= rho0     repulsive (Khatib)
         + k_c C(q)                                                 coupling (hybrid_apf)

rho is the clearance (rad to the nearest obstructed cell) in the attitude layer
(problem.attitude) the base is really in at q: the descent integrates the base
attitude as it goes (J_bw . dq per step), so it is repelled by the obstacles the turning
robot would meet, not those of the maps' one attitude. C is the normalised coupling
layer; both and their gradients (central differences, wrapping on periodic axes) are
interpolated multilinearly between cell centres. On a periodic joint
q - q_goal is the shorter way round, so a path may cross the seam.

Descent with a normalised gradient: q_{k+1} = q_k - step * grad U / |grad U| (joints
without wrap are held in their range). The goal is reached when it is within one step.
Within ``approach_distance`` of the goal the repulsive and coupling forces fade to 0
with the square of the distance: the attraction, 1/2 k_a |q - q_goal|^2, pulls with a
force that vanishes linearly at the goal while they do not, so a goal near an obstacle
or on a coupling slope would otherwise never be reached (the "goal non-reachable with
obstacles nearby" problem; Ge and Cui, 2000, fix it by multiplying the repulsive
potential by the distance to the goal). A quadratic fade vanishes faster than the
attraction, so close enough to the goal the attraction always wins (a linear fade
ties with it and can stall a few hundredths of a rad short).
Failures, never a partial path: LOCAL_MINIMUM when the force vanishes or the distance to
the goal has not improved by ``progress`` rad for ``stall_iterations`` steps (a local
minimum or an oscillation around one), ITERATION_LIMIT when ``max_iterations`` run out,
NO_VALID_PATH if a step crossed a cell obstructed at the attitude the base had there
(the field was too weak for its step size).

``liu_apf`` is Liu's obstacle-and-goal field, the source paper's baseline; ``hybrid_apf``
adds the coupling potential, the paper's method.
"""

from __future__ import annotations

from dataclasses import dataclass

from ffsr_core.planning.status import PlanningError, PlanStatus
from ffsr_core.problem import attitude_stack, AttitudeStack, cached, interpolate, PlanningProblem
from ffsr_core.text import plain_repr
import numpy as np

# Clearance used where no cell is obstructed (the clearance layer is inf): far beyond
# any influence distance, so the repulsive term is 0.
NO_OBSTACLE_CLEARANCE = 1e6
# Descent steps between two checks of the plan's termination (deadline, cancel): a few ms.
TERMINATION_STEPS = 64


@dataclass(frozen=True)
class FieldOptions:
    """
    Gains and descent settings of ``liu_apf`` (the obstacle-and-goal field).

    attractive_gain k_a (1/rad^2 scale of U), repulsive_gain eta (rad^2 scale),
    influence_distance rho0 (rad), approach_distance (rad), step (rad; None: the smallest
    cell size), max_iterations, stall_iterations, progress (rad).
    """

    attractive_gain: float = 1.0
    repulsive_gain: float = 0.005
    influence_distance: float = 0.2
    approach_distance: float = 0.5
    step: float | None = None
    max_iterations: int = 5000
    stall_iterations: int = 300
    progress: float = 0.02

    def __post_init__(self):
        for name in ('attractive_gain', 'influence_distance', 'approach_distance', 'progress'):
            _check(self, name, positive=True)
        _check(self, 'repulsive_gain')
        if self.step is not None:
            _check(self, 'step', positive=True)
        for name in ('max_iterations', 'stall_iterations'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f'{name} must be a whole number >= 1, got {value!r}')

    @property
    def coupling_gain(self) -> float:
        """k_c: none in the obstacle-only field."""
        return 0.0


@dataclass(frozen=True)
class HybridFieldOptions(FieldOptions):
    """
    ``hybrid_apf``: FieldOptions and coupling_weight, the coupling potential's gain k_c.

    (U units per unit of normalised coupling).
    """

    coupling_weight: float = 0.5

    def __post_init__(self):
        super().__post_init__()
        _check(self, 'coupling_weight')

    @property
    def coupling_gain(self) -> float:
        return float(self.coupling_weight)


def _check(options, name: str, positive: bool = False) -> None:
    """Raise ValueError unless options.name is a finite number >= 0 (> 0 when positive)."""
    value = getattr(options, name)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not np.isfinite(value) or value < 0 or (positive and value == 0):
        raise ValueError(f"{name} must be a finite number {'> 0' if positive else '>= 0'}, "
                         f'got {plain_repr(value)}')


def clearance_field(problem: PlanningProblem, stack: AttitudeStack, k: int) -> np.ndarray:
    """
    (1 + n, *grid.shape) for attitude layer k of ``stack``: clearance and its gradient.

    The clearance in rad, its gradient per joint (rad/rad); cached per maps and layer, as
    float32: a descent meets one layer per 0.01 rad of base turn (20 of them, 610 MB in
    float64, for three_link's 1.0 M cells and every branch pairing), and interpolate sums
    them in float64, so the stored rounding (6e-8 relative) is all that changes.
    """
    def compute():
        clearance = np.asarray(stack.clearance(k), dtype=float)
        clearance = np.where(np.isfinite(clearance), clearance, NO_OBSTACLE_CLEARANCE)
        return np.stack([clearance, *_gradient(problem.grid, clearance)]).astype(np.float32)
    return cached(problem.maps, ('clearance_field', stack.turns, int(k) if stack.turns else 0),
                  compute)


def coupling_field(problem: PlanningProblem) -> np.ndarray:
    """
    (1 + 2n, *grid.shape), the same at every attitude: coupling, its gradient, J_bw.

    The coupling layer, its gradient (1/rad), then J_bw (rad/rad, joint by joint: the
    descent follows the base attitude with it); cached per maps.
    """
    def compute():
        layer = np.asarray(problem.maps.coupling, dtype=float)
        jac = problem.attitude_fields
        return np.concatenate((np.stack([layer, *_gradient(problem.grid, layer)]), jac))
    return cached(problem.maps, 'coupling_field', compute)


def _gradient(grid, layer: np.ndarray) -> list[np.ndarray]:
    """
    Central differences per axis (rad^-1 scale).

    periodic axes wrap, the others use one-sided differences at their ends.
    """
    out = []
    for axis, (periodic, res) in enumerate(zip(grid.periodic, grid.resolution)):
        if periodic:
            out.append((np.roll(layer, -1, axis) - np.roll(layer, 1, axis)) / (2.0 * res))
        else:
            out.append(np.gradient(layer, res, axis=axis))
    return out


def goal_offset(problem: PlanningProblem, q: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Return goal - q (n,), periodic joints the shorter way round, rad."""
    delta = goal - q
    wrapped = np.mod(delta + np.pi, 2.0 * np.pi) - np.pi
    return np.where(problem.grid.periodic, wrapped, delta)


@dataclass(frozen=True)
class PotentialFieldPlanner:
    """A C-space potential field with its default options (module doc)."""

    name: str
    defaults: FieldOptions

    def prepare(self, problem: PlanningProblem) -> None:
        """Build (and cache) the first attitude layers and the fields of the maps' attitude."""
        stack = attitude_stack(problem)
        stack.prepare()
        clearance_field(problem, stack, 0)
        coupling_field(problem)

    def solve(self, problem: PlanningProblem, request) -> np.ndarray:
        """
        Descent iterates (K, n) from request.start to request.goal.

        In rad, periodic joints continuous; raises PlanningError (LOCAL_MINIMUM, ITERATION_LIMIT,
        NO_VALID_PATH).
        """
        p = request.options
        goal = request.goal
        grid = problem.grid
        n = grid.n_joints
        step = float(np.min(grid.resolution)) if p.step is None else float(p.step)
        stack = attitude_stack(problem, request.in_motion)
        lo, hi = grid.lower, grid.upper
        bounded = ~grid.periodic
        q = np.asarray(request.start, dtype=float).copy()
        theta = request.start_attitude
        path = [q]
        best, best_at = np.inf, 0
        for iteration in range(p.max_iterations):
            if iteration % TERMINATION_STEPS == 0:
                request.termination.check(f'{self.name}: descending the field')
            offset = goal_offset(problem, q, goal)
            distance = float(np.linalg.norm(offset))
            if distance <= step:
                path.append(q + offset)
                break
            if distance < best - p.progress:
                best, best_at = distance, iteration
            elif iteration - best_at > p.stall_iterations:
                raise PlanningError(PlanStatus.LOCAL_MINIMUM,
                                    f'{self.name} stalled {distance:.3f} rad from the goal '
                                    f'(no progress in {p.stall_iterations} steps)')
            clearance = interpolate(grid, clearance_field(problem, stack,
                                                          int(stack.index(theta))), q, finite=True)
            coupling = interpolate(grid, coupling_field(problem), q, finite=True)
            rho = max(clearance[0], 1e-9)
            force = -p.coupling_gain * coupling[1:n + 1]
            if rho < p.influence_distance:
                force = force + p.repulsive_gain * (1.0 / rho - 1.0 / p.influence_distance) \
                    / rho**2 * clearance[1:]
            force = p.attractive_gain * offset \
                + min(1.0, distance / p.approach_distance) ** 2 * force
            magnitude = float(np.linalg.norm(force))
            if magnitude < 1e-12:
                raise PlanningError(
                    PlanStatus.LOCAL_MINIMUM,
                    f'{self.name}: the forces cancel {distance:.3f} rad from the goal')
            moved = q + step * force / magnitude
            moved[bounded] = np.clip(moved[bounded], lo[bounded], hi[bounded])
            if stack.turns:  # the base turns by J_bw . dq (J_bw interpolated at q: it only
                # picks the layer; the exact attitudes check the path at the end)
                theta += float(coupling[n + 1:] @ (moved - q))
            q = moved
            path.append(q)
        else:
            raise PlanningError(PlanStatus.ITERATION_LIMIT,
                                f'{self.name} used its {p.max_iterations} iterations, '
                                f'{distance:.3f} rad from the goal')
        path = np.array(path)
        if not stack.path_is_free(path, request.start_attitude):
            raise PlanningError(PlanStatus.NO_VALID_PATH,
                                f"{self.name}'s descent crossed a cell obstructed at the "
                                'attitude the base had there (raise repulsive_gain or lower step)')
        return path


LIU_APF = PotentialFieldPlanner('liu_apf', FieldOptions())
HYBRID_APF = PotentialFieldPlanner('hybrid_apf', HybridFieldOptions(coupling_weight=0.5))
