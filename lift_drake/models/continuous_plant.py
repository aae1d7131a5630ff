"""The SDF plant in continuous time with exact loop closures.

Drake enforces ``drake:ball_constraint`` only in a discrete SAP plant, and
compliantly. Here the same SDF is parsed into a *continuous* MultibodyPlant,
its ball constraints are read from the SDF itself and removed from the
plant, and the closed chain's accelerations come from the plant's own
quantities (mass matrix, bias, gravity, joint damping, actuation, and the
closure points' Jacobians and bias accelerations, batched per body) and
the closures as exact constraints:

    [ M   J_r^T ] [ v' ]   [ tau_g - C v - D v + B u ]
    [ J_r   0   ] [ -l ] = [ -(J v)'_bias, rows r    ]

J stacks the 3 rows of every closure (the lift of one stage: 15 rows of
rank n_q - 1 = 8; of N stages 3 (2 N + 3) rows of rank n_q - 1 = 8 N).
It is rank deficient, so the rows r are chosen once, at the
initial configuration, by Gaussian elimination with full pivoting
(``linalg.partition``), which also splits the coordinates into dependent
ones (a pivot each) and independent ones (the lift: one). The choice is
checked at every projection: where the dependent block's condition number
exceeds ``MAX_CONDITION`` the partition is chosen again there. Near a
singular configuration, where J itself loses rank, the accelerations come
from an augmented Lagrangian on all rows and the projections are damped
(``ClosedChain.derivatives``, ``ClosedChain.project_damped``).

Drift: after every integration step that leaves a closure gap above
``PROJECTION_THRESHOLD`` the state is projected back onto the closures by
coordinate partitioning (Section 5's GCP on the plant's
coordinates): the independent coordinates and speeds are kept, Newton's
method solves the independent rows for the dependent coordinates, the
velocity constraints for the dependent speeds. Every closure then holds to
``PROJECTION_TOLERANCE``.

``ClosedChain`` does the numerics for any SDF with ball closures;
``ClosedChainSystem_`` is its Drake System (float and AutoDiffXd, so
``Linearize`` runs through it); ``ContinuousPlantLiftModel`` is the lift's
model of the contract.
"""

import math
import xml.etree.ElementTree as ET

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.linalg.lapack import dgesv
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, ForceElementIndex, \
    JacobianWrtVariable, RevoluteSpring
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (BasicVector_, Diagram, DiagramBuilder,
                                       EventStatus, LeafSystem_)

from lift_drake.errors import UserError
from lift_drake.linalg import (Band, lu_factor, lu_solve, partition,
                               singular_value_ratio, solve)
from lift_drake.models.plant import (LOAD, LiftPlant, PlantOutputsModel,
                                     guide_friction, guide_velocity_indices)
from lift_drake.parameters import LiftParameters
from lift_drake.scalars import template_system
from lift_drake.sdf_model import closures, lift_sdf_text, mount_damping
from lift_drake.tree_kinematics import PointKinematics, moved_bodies, supports

DRAKE_NS = "{http://drake.mit.edu}"
PROJECTION_TOLERANCE = 1e-12
"""Largest closure gap (m) the projection leaves (round-off of the
kinematics of a metre-sized mechanism: 1e-12 m is ~5000 ulp)."""
PROJECTION_THRESHOLD = 1e-10
"""A step that leaves every closure gap below this (m) is not projected:
a projection costs about a step's worth of derivative evaluations, and
the state's gaps then stay below this plus one step's drift (2e-10 m on
B1 at accuracy 1e-7), within the 1e-9 m the closures must hold."""
CLOSING_TOLERANCE = 1e-9
"""A closure that projection cannot bring below this gap (m) from the
SDF's own configuration cannot close: the SDF is refused."""
MAX_CONDITION = 1e10
"""Largest condition number (1-norm estimate) of the dependent block
J_r,d the chosen partition may reach before it is declared degenerate and
re-chosen."""
APPROACH = 0.1
"""The closing rows' Jacobian J_r whose ratio of extreme singular values
(sigma_min / sigma_max, ``linalg.singular_value_ratio``) falls below this
fraction of the largest ratio seen approaches a singular configuration
(``ClosedChain.approaching``): the N four-bar's falls in proportion to its
distance to the flat position; Andrews' squeezer's varies by 25 % along
its motion, which passes none."""
RELEASE = 1e-4
"""Near a singular configuration a closure direction whose singular value
(of J M^-1/2, relative to the largest) falls below this is released: the
augmented Lagrangian's penalty and the projections' damping are scaled so
that it no longer holds the motion (see ``ClosedChain.derivatives``)."""
AL_ITERATIONS = 4
"""Augmented Lagrangian iterations per evaluation: each divides the
closures' acceleration residual by (sigma / (RELEASE sigma_max))^2 (1e-8
at a regular configuration)."""
AXES_FROM_BODIES = 20
"""From this many bodies carrying closure points on, their Jacobians and
bias accelerations come from the joints' axes in one vectorized pass
(``tree_kinematics.PointKinematics``: a fixed ~50 us of numpy, then ~4 us
a body) rather than Drake's calls a body (~5 us each at 10 bodies, growing
with the tree: 12 us each at 80). Measured in one run on one machine, the
Jacobians with their bias by Drake's calls / from the axes: the lift of
one stage (7 bodies) 53 / 105 us, of three stages (15 bodies) 115 / 137,
the N four-bar with N = 10 (20 bodies) 113-162 / 94-154, N = 20 (40)
354 / 212, N = 40 (80) 1,000 / 400."""
RANK_TOLERANCE = 1e-10
"""Singular values below this fraction of the largest count as zero where
the initial configuration is solved (``ClosedChain.close``)."""


class ClosureError(UserError):
    """An SDF whose ball closures cannot all close."""


def _floats(text: str) -> np.ndarray:
    return np.array([float(x) for x in text.split()])


def read_ball_constraints(sdf_text: str):
    """(model name, body A, p_AP, body B, p_BQ) of every
    ``drake:ball_constraint`` of the SDF, in document order: the closures
    read from the same description the plant is parsed from."""
    root = ET.fromstring(sdf_text)
    found = []
    for model in root.iter("model"):
        for ball in model.findall(f"{DRAKE_NS}ball_constraint"):
            def text(tag):
                element = ball.find(f"{DRAKE_NS}ball_constraint_{tag}")
                return element.text.strip()
            found.append((model.get("name"), text("body_A"),
                          _floats(text("p_AP")), text("body_B"),
                          _floats(text("p_BQ"))))
    return found


class ClosedChain:
    """A continuous MultibodyPlant from ``sdf_text`` with its ball closures
    as exact constraints (see the module docstring). ``gravity``: the
    vertical gravity (m/s^2), default Drake's. ``default_positions``: q of
    the initial configuration (default: the SDF's, projected).
    ``singular_passages``: watch for singular configurations and pass them
    (``derivatives``); off, the KKT system of the partition's rows is
    solved everywhere (the lift's model: its stroke keeps the scissor away
    from its flat position, its closures' singular-value ratio staying
    within 0.38 of its largest along B1, and the watch costs a Cholesky
    factorization per evaluation)."""

    def __init__(self, sdf_text: str, gravity: float | None = None,
                 default_positions=None, singular_passages: bool = True):
        plant = self.plant = MultibodyPlant(0.0)
        try:
            Parser(plant).AddModelsFromString(sdf_text, "sdf")
            self.specs = read_ball_constraints(sdf_text)
        except (RuntimeError, ET.ParseError) as error:
            first = str(error).strip().splitlines()[0] if str(error) else ""
            raise UserError(f"the SDF does not parse: {first}") from None
        if gravity is not None:
            plant.mutable_gravity_field().set_gravity_vector(
                [0, 0, -gravity])
        ids = plant.GetConstraintIds()
        if len(ids) != len(self.specs):
            raise UserError(
                f"the SDF has {len(ids)} constraints but "
                f"{len(self.specs)} ball constraints: only ball closures "
                "can be integrated in continuous time")
        for constraint in ids:
            plant.RemoveConstraint(constraint)
        plant.Finalize()
        self.n_q, self.n_v = plant.num_positions(), plant.num_velocities()
        if self.n_q != self.n_v:
            raise UserError("the continuous closed chain needs q' = v "
                            "(revolute, prismatic and weld joints only)")
        self._closures = []
        for model, name_A, p_AP, name_B, p_BQ in self.specs:
            instance = plant.GetModelInstanceByName(model)
            self._closures.append(
                (plant.GetBodyByName(name_A, instance), p_AP,
                 plant.GetBodyByName(name_B, instance), p_BQ))
        # Points grouped by body: one Jacobian call per body and scalar.
        by_body = {}
        for k, (body_A, p_AP, body_B, p_BQ) in enumerate(self._closures):
            for body, point, side in ((body_A, p_AP, 0), (body_B, p_BQ, 1)):
                by_body.setdefault(int(body.index()), (body, []))[1].append(
                    (point, k, side))
        self._groups, stacked = [], {}
        for body, entries in by_body.values():
            for _, k, side in entries:
                stacked[k, side] = len(stacked)
            self._groups.append((body, np.array([e[0] for e in entries]).T))
        # Each stacked point's group and its offset p_BP on the body.
        self._point_group = np.concatenate([
            np.full(points.shape[1], g)
            for g, (_, points) in enumerate(self._groups)]).astype(int)
        self._point_offsets = (np.concatenate(
            [points.T for _, points in self._groups]) if self._groups
            else np.zeros((0, 3)))
        self._group_bodies = [int(body.index()) for body, _ in self._groups]
        # The structure: which speeds move which bodies (the joint's
        # outboard bodies), hence which speeds each closure's rows and each
        # entry of the mass matrix can depend on (``repartition``).
        moves = moved_bodies(plant)
        self._closure_speeds = np.array([
            moves[:, int(body_A.index())] | moves[:, int(body_B.index())]
            for body_A, _, body_B, _ in self._closures]).reshape(-1, self.n_v)
        self._mass_pattern = (moves.astype(int) @ moves.T.astype(int)) > 0
        # Row 3 k + i of the closures' stack is row 3 a + i minus row
        # 3 b + i of the stacked point rows (a, b: closure k's points).
        self._plus, self._minus = (
            np.array([3 * stacked[k, side] + i
                      for k in range(len(self._closures)) for i in range(3)])
            for side in (0, 1))
        self._point_rows = np.cumsum([0] + [3 * points.shape[1]
                                            for _, points in self._groups])
        self.actuation = plant.MakeActuationMatrix()
        damping = np.zeros(self.n_v)
        for index in plant.GetJointIndices():
            joint = plant.get_joint(index)
            if joint.num_velocities():
                start = joint.velocity_start()
                damping[start:start + joint.num_velocities()] = \
                    joint.default_damping_vector()
        self.damping = damping
        # Springs (the compliant load mount's): tau_i -= k (q_i - q_0).
        springs = [plant.get_force_element(index) for index in
                   map(ForceElementIndex, range(plant.num_force_elements()))]
        springs = [s for s in springs if isinstance(s, RevoluteSpring)]
        self._spring_q = np.array([s.joint().position_start()
                                   for s in springs], int)
        self._spring_v = np.array([s.joint().velocity_start()
                                   for s in springs], int)
        self._spring_k = np.array([s.default_stiffness() for s in springs])
        self._spring_q0 = np.array([s.default_nominal_angle()
                                    for s in springs])
        self.applied_force = None
        """A function (plant, context, v, T) -> generalized forces added to
        the plant's, at the state set in ``context`` of ``plant`` (the
        plant of scalar T): friction the plant cannot model, a spring
        between two points the SDF cannot carry; None: none."""
        self._contexts = {float: plant.CreateDefaultContext()}
        self._plants = {float: plant}
        self._frames = {}
        self._last_masses = {}
        # The points' kinematics from the joints' axes where the joints
        # allow and the bodies with points are many (``AXES_FROM_BODIES``;
        # lift_drake.tree_kinematics), else Drake's calls a body.
        self._kinematics = (PointKinematics(
            plant, [self._group_bodies[g] for g in self._point_group],
            self._point_offsets)
            if supports(plant) and len(self._groups) >= AXES_FROM_BODIES
            else None)
        self.sdf_positions = plant.GetPositions(self._contexts[float])
        """q of the SDF's own configuration (all joints at zero)."""
        q = (self.sdf_positions if default_positions is None
             else np.array(default_positions, float))
        self._counts = {"partitions": 0,
                        "augmented_lagrangian_evaluations": 0,
                        "damped_projections": 0}
        self._ratio_reference = self._sigma_reference = 0.0
        self._approach = 1.0
        self.singular_passages = singular_passages
        self.repartition(q)
        q, _ = self._check_closes(q)
        self.default_positions = q

    # --- kinematics -------------------------------------------------------

    def _plant_context(self, T, x=None, q=None):
        if T not in self._plants:
            self._plants[T] = self.plant.ToAutoDiffXd()
            self._contexts[T] = self._plants[T].CreateDefaultContext()
        if T not in self._frames:
            plant = self._plants[T]
            self._frames[T] = [plant.get_body(body.index()).body_frame()
                               for body, _ in self._groups]
        plant, context = self._plants[T], self._contexts[T]
        if x is not None:
            plant.SetPositionsAndVelocities(context, x)
        elif q is not None:
            plant.SetPositions(context, q)
        return plant, context

    def gaps(self, q, T=float) -> np.ndarray:
        """p_WP - p_WQ of every closure, stacked (3 per closure)."""
        plant, context = self._plant_context(T, q=q)
        world = plant.world_frame()
        points = np.concatenate([
            plant.CalcPointsPositions(context, frame, p, world).T.ravel()
            for frame, (_, p) in zip(self._frames[T], self._groups)])
        return points[self._plus] - points[self._minus]

    def closure_distances(self, q) -> np.ndarray:
        """|p_WP - p_WQ| (m) of every closure."""
        return np.linalg.norm(self.gaps(q).reshape(-1, 3), axis=1)

    def jacobian(self, q=None, T=float, with_bias=False, select=None):
        """d(p_WP - p_WQ)/dv stacked (3 rows per closure), and with
        ``with_bias`` the bias acceleration (J v)' - J v' at the state set
        in the plant context by the caller (or at ``q`` at rest);
        ``select``: only these rows."""
        plant, context = self._plant_context(T, q=q)
        plus, minus = ((self._plus, self._minus) if select is None else
                       (self._plus[select], self._minus[select]))
        if T is float and self._kinematics is not None:
            stack, bias_stack = self._kinematics(context, with_bias)
        else:
            stack, bias_stack = self._points_jacobian(T, plant, context,
                                                      with_bias)
        J = stack[plus] - stack[minus]
        if not with_bias:
            return J
        return J, bias_stack[plus] - bias_stack[minus]

    def _points_jacobian(self, T, plant, context, with_bias):
        """The stacked points' Jacobian and bias accelerations (or None)
        by Drake's calls on ``plant`` of T at ``context``, one a body: any
        joint, any scalar."""
        world = plant.world_frame()
        kV = JacobianWrtVariable.kV
        dtype = float if T is float else object
        rows = self._point_rows
        stack = np.empty((rows[-1], self.n_v), dtype=dtype)
        bias_stack = np.empty(rows[-1], dtype=dtype) if with_bias else None
        for k, (frame, (_, points)) in enumerate(zip(self._frames[T],
                                                     self._groups)):
            stack[rows[k]:rows[k + 1]] = \
                plant.CalcJacobianTranslationalVelocity(
                    context, kV, frame, points, world, world)
            if with_bias:
                bias_stack[rows[k]:rows[k + 1]] = \
                    plant.CalcBiasTranslationalAcceleration(
                        context, kV, frame, points, world, world).T.ravel()
        return stack, bias_stack

    def _bodies_of(self, T=float):
        """Every body but the world, in index order, of the plant of T."""
        plant = self._plants[T]
        return [plant.get_body(BodyIndex(i))
                for i in range(1, plant.num_bodies())]

    def default_masses(self) -> np.ndarray:
        """The bodies' masses as the SDF gives them (``_bodies_of``)."""
        return np.array([b.default_mass() for b in self._bodies_of()])

    def set_masses(self, masses, T=float) -> None:
        """Writes the bodies' masses (``default_masses`` order) into the
        plant context of scalar ``T`` where they differ."""
        plant, context = self._plant_context(T)
        last = self._last_masses.get(T)
        values = (masses if T is float else np.array(
            [m.value() if hasattr(m, "value") else m for m in masses],
            float))
        if last is not None and np.array_equal(last, values):
            return                       # the usual case: nothing changed
        for body, mass in zip(self._bodies_of(T), masses):
            body.SetMass(context, mass)
        self._last_masses[T] = values

    # --- dynamics ---------------------------------------------------------

    def _forces(self, plant, context, v, u, T):
        """tau_g - C v - D v + B u (+ ``applied_force``) at the state set
        in ``context``."""
        tau = (plant.CalcGravityGeneralizedForces(context)
               - plant.CalcBiasTerm(context) - self.damping * v
               + self.actuation @ np.asarray(u))
        if len(self._spring_q):
            q = plant.GetPositions(context)
            tau[self._spring_v] -= self._spring_k * (q[self._spring_q]
                                                     - self._spring_q0)
        if self.applied_force is not None:
            tau = tau + self.applied_force(plant, context, v, T)
        return tau

    def accelerations(self, x, u, T=float):
        """v' of the closed chain at state x = [q; v] under actuation u
        (see the module docstring)."""
        return self.derivatives(x, u, T)[self.n_q:]

    def derivatives(self, x, u, T=float):
        """x' = [q'; v'] of the closed chain at state x = [q; v] under
        actuation u: q' = v and v' from the KKT system on the partition's
        rows (see the module docstring).

        Approaching a singular configuration (the ratio of J_r's extreme
        singular values below ``APPROACH`` of the largest ratio seen) v'
        comes instead from all the closure rows by the augmented
        Lagrangian method (Bayo and Ledesma, "Augmented Lagrangian and
        mass-orthogonal projection methods for constrained multibody
        dynamics", Nonlinear Dynamics 9, 1996), at the acceleration level:

            (M + a J^T J) v'_k = tau - J^T l_k - a J^T b,
            l_k+1 = l_k + a (J v'_k + b),

        with the penalty a = m / (RELEASE sigma_max)^2 (m: the largest
        diagonal entry of M, sigma_max: J's largest singular value at the
        partition's choice). Where the closures' singular values are
        regular the iterations converge to the KKT solution (by 1e-8 each);
        where one vanishes (the singular configuration: two branches of
        the configuration space cross) its direction is released smoothly
        instead of turning the state's drift into accelerations of
        drift / sigma, which throw the motion onto the other branch."""
        plant, context = self._plant_context(T, x=x)
        M = plant.CalcMassMatrix(context)
        v = x[self.n_q:]
        tau = self._forces(plant, context, v, u, T)
        rows = self.partition.independent_rows
        n, m = self.n_v, len(rows)
        if not m:
            return np.concatenate([v, solve(M, tau)])
        J_r, bias_r = self.jacobian(T=T, with_bias=True, select=rows)
        if T is not float:
            K = np.full((n + m, n + m), 0.0, dtype=object)
            K[:n, :n], K[:n, n:], K[n:, :n] = M, J_r.T, J_r
            return np.concatenate(
                [v, solve(K, np.concatenate([tau, -bias_r]))[:n]])
        K = self._kkt                    # its lower right block stays zero
        K[:n, :n], K[:n, n:], K[n:, :n] = M, J_r.T, J_r
        rhs = np.concatenate([tau, -bias_r])
        # LAPACK's dgesv directly: numpy's solve costs 4 us more per call, a
        # tenth of an evaluation of the lift.
        solution = (self._kkt_band.solve(K, rhs) if self._kkt_band.worthwhile
                    else dgesv(K, rhs)[2])
        if not self.singular_passages:
            return np.concatenate([v, solution[:n]])
        ratio = singular_value_ratio(J_r, self._gram_band)
        self._ratio_reference = max(self._ratio_reference, ratio)
        self._approach = ratio / self._ratio_reference
        if self._approach >= APPROACH:
            return np.concatenate([v, solution[:n]])
        return np.concatenate([v, self._augmented_lagrangian(M, tau)])

    def approaching(self) -> bool:
        """Whether the last derivative evaluated approached a singular
        configuration (``derivatives``). Then every step's end is
        projected, speeds included (``project``): the velocity equations'
        residual r = J v, left alone, stays constant along the motion, and
        as the singular value sigma of the closing rows vanishes it becomes
        a speed r / sigma along the branch that crosses."""
        return self._approach < APPROACH

    def _penalty(self, M) -> float:
        return float(np.abs(np.diag(M)).max()) / (
            RELEASE * self._sigma_reference) ** 2

    def _augmented_lagrangian(self, M, tau):
        """v' by ``AL_ITERATIONS`` augmented Lagrangian iterations on all
        the closure rows (``derivatives``), at the state already set in
        the plant's float context."""
        self._counts["augmented_lagrangian_evaluations"] += 1
        J, bias = self.jacobian(with_bias=True)
        a = self._penalty(M)
        factor = cho_factor(M + a * J.T @ J)
        lam = np.zeros(len(J))
        for _ in range(AL_ITERATIONS):
            vdot = cho_solve(factor, tau - J.T @ (lam + a * bias))
            lam += a * (J @ vdot + bias)
        return vdot

    def closure_forces(self, x, u) -> np.ndarray:
        """(n_closures, 3): the force each closure applies to its body A
        at P (world frame; -it on body B at Q), from the minimum-norm
        multipliers of all its rows, J^T l = M v' - tau: the rows are
        rank deficient, and the minimum-norm l carries no self-stress
        (``lift_drake.loads``)."""
        from lift_drake.loads import minimum_norm_solve

        vdot = self.accelerations(x, u)      # sets the plant's context
        plant, context = self._plant_context(float)
        tau = self._forces(plant, context, np.asarray(x[self.n_q:], float),
                           np.asarray(u, float), float)
        residual = plant.CalcMassMatrix(context) @ vdot - tau
        return minimum_norm_solve(self.jacobian().T, residual).reshape(-1, 3)

    # --- projection onto the closures ---------------------------------

    def _dependent_factor(self, J):
        """The LU of the partition's dependent block J_r,d, or None where
        it is degenerate (condition number above ``MAX_CONDITION``)."""
        part = self.partition
        factor = lu_factor(np.ascontiguousarray(
            J[np.ix_(part.independent_rows, part.dependent_coordinates)]))
        return factor if factor[2] * MAX_CONDITION > 1.0 else None

    def repartition(self, q) -> None:
        """Re-chooses the partition at configuration ``q`` (Gaussian
        elimination with full pivoting, as at the start)."""
        J = self.jacobian(q)
        self.partition = partition(J, tolerance=1e-9)
        self._counts["partitions"] += 1
        self._sigma_reference = max(self._sigma_reference,
                                    float(np.linalg.norm(J, 2)))
        n, m = self.n_v, self.partition.rank
        self._kkt = np.zeros((n + m, n + m))
        # The KKT matrix's and J_r J_r^T's structural patterns, reordered
        # into bands: banded solves where they pay (linalg.Band).
        rows = self._closure_speeds[self.partition.independent_rows // 3]
        pattern = np.zeros((n + m, n + m), bool)
        pattern[:n, :n], pattern[:n, n:], pattern[n:, :n] = \
            self._mass_pattern, rows.T, rows
        self._kkt_band = Band(pattern)
        self._gram_band = Band((rows.astype(int) @ rows.T.astype(int)) > 0)

    def project(self, q, v, max_iterations: int = 20):
        """Coordinate partitioning: the independent coordinates and speeds
        kept, the dependent ones solved from the independent rows (Newton
        with the Jacobian refreshed, then the velocity constraints).
        Where the partition's dependent block degenerates the partition is
        re-chosen at ``q``; approaching a singular configuration
        (``approaching``) no partition will do, and the projection is the
        damped one (``project_damped``). Returns (q, v, largest closure
        gap)."""
        q, v = np.array(q, float), np.array(v, float)
        if not self.specs:
            return q, v, 0.0
        if self.approaching():
            return self.project_damped(q, v, max_iterations)
        J = self.jacobian(q)
        factor = self._dependent_factor(J)
        if factor is None:
            self.repartition(q)
            J = self.jacobian(q)
            factor = self._dependent_factor(J)
            if factor is None:
                return self.project_damped(q, v, max_iterations)
        part = self.partition
        rows, dep, ind = (part.independent_rows, part.dependent_coordinates,
                          part.independent_coordinates)
        for iteration in range(max_iterations):
            gaps = self.gaps(q)
            if np.abs(gaps).max() <= PROJECTION_TOLERANCE:
                break
            if iteration:
                J = self.jacobian(q)
                factor = self._dependent_factor(J)
                if factor is None:
                    return self.project_damped(q, v, max_iterations)
            q[dep] -= lu_solve(factor, gaps[rows])
        else:
            gaps = self.gaps(q)
        # The last Newton Jacobian, at most one correction (1e-11 m after a
        # step) away from q: the velocity constraints to that relative
        # error, far below the integrator's.
        v[dep] = -lu_solve(factor, J[np.ix_(rows, ind)] @ v[ind])
        return q, v, float(np.abs(gaps).max())

    def project_damped(self, q, v, max_iterations: int = 20):
        """The projection that needs no partition, in the mass matrix's
        metric (the mass-orthogonal projections of Bayo and Ledesma):
        damped Gauss-Newton steps on all the closure rows for q, then the
        correction of v onto J v = 0, both damped as the augmented
        Lagrangian's penalty releases (``RELEASE``): a direction whose
        singular value vanishes is not corrected by gap / sigma. Returns
        (q, v, largest closure gap)."""
        self._counts["damped_projections"] += 1
        q, v = np.array(q, float), np.array(v, float)
        plant, context = self._plant_context(float, q=q)

        def step(J, r):
            """x minimizing |x|_M^2 + a |J x - r|^2 (a: the penalty), and
            M, at the q ``jacobian`` last set in the context."""
            M = plant.CalcMassMatrix(context)
            a = self._penalty(M)
            return cho_solve(cho_factor(M + a * J.T @ J), a * J.T @ r), M

        for _ in range(max_iterations):
            gaps = self.gaps(q)
            if np.abs(gaps).max() <= PROJECTION_TOLERANCE:
                break
            q -= step(self.jacobian(q), gaps)[0]
        else:
            gaps = self.gaps(q)
        J = self.jacobian(q)
        correction, M = step(J, J @ v)
        kinetic = v @ M @ v
        v -= correction
        # The mass-orthogonal correction takes the kinetic energy of the
        # speed it removes, which the integration put into the closures'
        # violation: the speeds are scaled back to the kinetic energy they
        # had, along the motion the closures allow (J v stays as small).
        # Without it A02 (N = 3) lost 2.5e-6 of its energy over 5 s in 390
        # damped projections.
        corrected = v @ M @ v
        if corrected > 0:
            v *= math.sqrt(kinetic / corrected)
        return q, v, float(np.abs(gaps).max())

    def close(self, q, keep=(), names=(), max_iterations: int = 50):
        """q moved onto the closures with the coordinates ``keep`` fixed
        (Gauss-Newton of least norm on the others): the initial
        configuration of a run whose caller set some joints (``names``,
        for the error). A ClosureError if the closures cannot all hold."""
        q = np.array(q, float)
        if not self.specs:
            return q
        free = np.setdiff1d(np.arange(self.n_q), np.asarray(keep, int))
        for _ in range(max_iterations):
            gaps = self.gaps(q)
            if np.abs(gaps).max() <= PROJECTION_TOLERANCE or not len(free):
                break
            J = self.jacobian(q)[:, free]
            q[free] -= np.linalg.lstsq(J, gaps, rcond=RANK_TOLERANCE)[0]
        distances = self.closure_distances(q)
        worst = int(np.argmax(distances))
        if distances[worst] > CLOSING_TOLERANCE:
            _, name_A, _, name_B, _ = self.specs[worst]
            given = (f" with {', '.join(names)} as given" if len(names)
                     else "")
            raise ClosureError(
                f"ball constraint {worst + 1} ({name_A} - {name_B}) cannot "
                f"close{given}: {distances[worst]:.3g} m apart after "
                f"{max_iterations} Newton steps (tolerance "
                f"{CLOSING_TOLERANCE:g} m)")
        return q

    def solve_statistics(self) -> dict:
        """How often the robust paths were taken since the chain was made:
        the partitions chosen (the first included), the derivative
        evaluations solved by the rank-revealing solve, the minimum-norm
        projections."""
        return dict(self._counts)

    def _check_closes(self, q):
        if not self.specs:
            return q, np.zeros(0)
        before = self.closure_distances(q)
        try:
            q, _, _ = self.project(q, np.zeros(self.n_v))
        except (RuntimeError, np.linalg.LinAlgError):
            pass                     # judged by the distances below
        distances = self.closure_distances(q)
        worst = int(np.argmax(distances))
        if distances[worst] > CLOSING_TOLERANCE:
            model, name_A, _, name_B, _ = self.specs[worst]
            before = before[worst]
            raise ClosureError(
                f"ball constraint {worst + 1} ({name_A} - {name_B}) cannot "
                f"close: its points are {before:.6g} m apart in the SDF's "
                f"configuration and still {distances[worst]:.3g} m after "
                f"projection (tolerance {CLOSING_TOLERANCE:g} m)")
        return q, distances


@template_system("ClosedChainSystem_")
def ClosedChainSystem_(T):

    class Impl(LeafSystem_[T]):
        """A ``ClosedChain`` as a Drake System: input ``actuation`` (the
        plant's actuators), continuous state x = [q; v] (default: the
        chain's default configuration at rest), output ``state``; after
        every step the state is projected onto the closures (float).
        ``statistics``: keep the run's closure residuals in abstract state
        (``ClosureStatistics``); Linearize needs it False."""

        def _construct(self, chain: ClosedChain, statistics: bool = True,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.chain = chain
            self.statistics = statistics
            n_q, n_v = chain.n_q, chain.n_v
            # Kept: looking a port up costs as much as evaluating it.
            self._actuation = self.DeclareVectorInputPort(
                "actuation", chain.actuation.shape[1])
            # The bodies' masses, in the order of plant.GetBodyIndices of
            # the chain's bodies: parameters of this system's context,
            # copied into the chain's plant context when they change.
            self._masses = self.DeclareNumericParameter(
                BasicVector_[T](chain.default_masses()))
            # The joints' damping per velocity (the guides' sigma, the
            # load mount's), likewise: ``ClosedChain.damping``.
            self.damping_parameter = self.DeclareNumericParameter(
                BasicVector_[T](chain.damping))
            # The closure statistics of a run live in abstract state;
            # Linearize wants only continuous state: statistics=False.
            self._residual = (self.DeclareAbstractState(
                AbstractValue.Make(np.zeros(2))) if statistics else None)
            self.DeclareContinuousState(BasicVector_[T](np.concatenate(
                [chain.default_positions, np.zeros(n_v)])), n_q, n_v, 0)
            self.DeclareVectorOutputPort(
                "state", n_q + n_v,
                lambda context, out: out.SetFromVector(
                    context.get_continuous_state_vector().CopyToVector()),
                {self.all_state_ticket()})
            self.DeclareVectorOutputPort(
                "closure_forces", 3 * len(chain.specs), self._forces,
                {self.all_state_ticket(), self.all_input_ports_ticket(),
                 self.all_parameters_ticket()})
            if T is float:
                self.DeclarePerStepUnrestrictedUpdateEvent(self._project)

        def _forces(self, context, output):
            """``ClosedChain.closure_forces``, in double (under AutoDiffXd
            the values, without derivatives)."""
            value = (lambda a: a) if T is float else (
                lambda a: np.array([e.value() for e in a]))
            x = value(context.get_continuous_state_vector().CopyToVector())
            u = value(self._actuation.Eval(context))
            self.chain.set_masses(value(context.get_numeric_parameter(
                self._masses).CopyToVector()))
            self.chain.damping = value(context.get_numeric_parameter(
                self.damping_parameter).CopyToVector())
            output.SetFromVector(self.chain.closure_forces(x, u).ravel())

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.chain, other.statistics,
                            converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector().CopyToVector()
            u = self._actuation.Eval(context)
            scalar = float if T is float else AutoDiffXd
            self.chain.set_masses(context.get_numeric_parameter(
                self._masses).CopyToVector(), scalar)
            self.chain.damping = context.get_numeric_parameter(
                self.damping_parameter).CopyToVector()
            derivatives.get_mutable_vector().SetFromVector(
                self.chain.derivatives(x, u, scalar))

        def _project(self, context, state):
            x = context.get_continuous_state_vector().CopyToVector()
            n = self.chain.n_q
            if not self.chain.specs:
                return EventStatus.DidNothing()
            drift = float(np.abs(self.chain.gaps(x[:n])).max())
            residual = drift
            if drift >= PROJECTION_THRESHOLD or self.chain.approaching():
                q, v, residual = self.chain.project(x[:n], x[n:])
                state.get_mutable_continuous_state().SetFromVector(
                    np.concatenate([q, v]))
            if self._residual is not None:
                worst = context.get_abstract_state(
                    self._residual).get_value()
                state.get_mutable_abstract_state(self._residual).set_value(
                    np.maximum(worst, [residual, drift]))
            return EventStatus.Succeeded()

        def ClosureStatistics(self, context) -> dict:
            """The largest closure gap (m) the integrator's state held
            after a step's projection, and the largest a step left before
            it (the drift it corrected), since the context was made."""
            if self._residual is None:
                return {}
            residual, drift = context.get_abstract_state(
                self._residual).get_value()
            return {"max_closure_residual": float(residual),
                    "max_step_drift": float(drift)}

    return Impl


ClosedChainSystem = ClosedChainSystem_[None]


class ContinuousPlantLiftModel(Diagram, PlantOutputsModel):
    """The lift's SDF in continuous time with exact closures, behind the
    model contract: input ``control_force``; outputs ``lift_state``,
    ``actuator_state``, ``constraint_violation``, ``platform_tilt`` and
    ``state`` (the plant's [q; v]). The bodies' masses (the load's among
    them) are numeric parameters of the context."""

    label = "3D plant, continuous (exact closures)"
    gives_loads = True
    load_signals = ("closure_forces",)
    linearization_note = (
        "its state, the tree's q and v, has directions off the closure "
        "manifold with zero eigenvalues, and its closure statistics are "
        "discrete state")
    marker = "D"
    expected_cost = 0.1
    max_stages = None
    actuator_types = ("roller", "cylinder")
    agreement_tolerance = 1e-6
    """Integrated with error control at Table 7's accuracy like the minimal
    model, with the closures exact to 1e-12 m: the two agree to the
    integrators' error (the minimal model's own is 1e-7 m at 1e-8)."""
    rest_tolerance = 1e-12
    """Projected onto the closures to PROJECTION_TOLERANCE."""

    def __init__(self, params: LiftParameters):
        Diagram.__init__(self)
        self.params = params
        sdf = lift_sdf_text(params)
        probe = MultibodyPlant(1e-3)
        Parser(probe).AddModelsFromString(sdf, "sdf")
        probe.Finalize()
        lift_probe = LiftPlant(probe, None, params)
        q0 = lift_probe.consistent_positions(params.physical.initial_height)
        chain = self.chain = ClosedChain(sdf, params.g, q0,
                                         singular_passages=False)
        if params.friction.coulomb > 0:
            indices = guide_velocity_indices(chain.plant)
            chain.applied_force = lambda plant, context, v, T: \
                guide_friction(v, indices, params.friction)
        builder = DiagramBuilder()
        dynamics = self._dynamics = builder.AddNamedSystem(
            "closed_chain", ClosedChainSystem(chain))
        self._export_outputs(builder, LiftPlant(chain.plant, None, params),
                             dynamics.GetOutputPort("state"),
                             dynamics.GetInputPort("actuation"))
        builder.ExportOutput(dynamics.GetOutputPort("closure_forces"),
                             "closure_forces")
        self.load_outputs = {"closure_forces": tuple(
            f"{joint}.{axis}" for joint in closures(params.stages)
            for axis in ("fx", "fy", "fz"))}
        builder.BuildInto(self)
        self.set_name("continuous_plant_model")
        load = chain.plant.GetBodyByName(LOAD)
        self._load_index = [b.index() for b in chain._bodies_of()].index(
            load.index())

    @classmethod
    def from_scenario(cls, scenario, meshcat=None):
        return cls(scenario.lift)

    def state_of_continuous(self, x: np.ndarray) -> np.ndarray | None:
        """The ``state`` output, the plant's [q; v], is the closed chain's
        continuous state, the model's only one: the rows themselves."""
        if self.num_continuous_states() != self.chain.n_q + self.chain.n_v:
            return None
        return x

    def SetRestState(self, context, height: float) -> None:
        q = self.lift.consistent_positions(height)
        q, _, _ = self.chain.project(q, np.zeros(self.chain.n_v))
        own = self._dynamics.GetMyMutableContextFromRoot(context)
        if self.lift.mount:
            # The load's static tilt, at the context's load mass.
            self.chain.set_masses(own.get_numeric_parameter(0).CopyToVector())
            plant, plant_context = self.chain._plant_context(float, q=q)
            self.lift.settle_mount(plant, plant_context)
            q = plant.GetPositions(plant_context)
        own.SetContinuousState(np.concatenate([q, np.zeros(self.chain.n_v)]))

    def SetLiftParameters(self, context, lift: LiftParameters) -> None:
        own = self._dynamics.GetMyMutableContextFromRoot(context)
        masses = own.get_numeric_parameter(0).CopyToVector()
        masses[self._load_index] = lift.inertia.load_mass
        own.get_mutable_numeric_parameter(0).SetFromVector(masses)
        if self.lift.mount:
            damping = own.get_numeric_parameter(
                self._dynamics.damping_parameter).CopyToVector()
            for joint, c in zip(self.lift.mount, mount_damping(
                    lift, lift.inertia.load_mass)):
                damping[joint.velocity_start()] = c
            own.get_mutable_numeric_parameter(
                self._dynamics.damping_parameter).SetFromVector(damping)

    def run_statistics(self, context) -> dict:
        return self._dynamics.ClosureStatistics(
            self._dynamics.GetMyContextFromRoot(context))

    def RestAccelerations(self, context) -> np.ndarray:
        own = self._dynamics.GetMyContextFromRoot(context)
        x = own.get_continuous_state_vector().CopyToVector()
        x[self.chain.n_q:] = 0.0
        u = self._dynamics.get_input_port().Eval(own)
        self.chain.set_masses(own.get_numeric_parameter(0).CopyToVector())
        return self.chain.accelerations(x, u)

    def residual_at_rest(self, context) -> float:
        own = self._dynamics.GetMyContextFromRoot(context)
        q = own.get_continuous_state_vector().CopyToVector()[:self.chain.n_q]
        return float(self.chain.closure_distances(q).max())
