"""The paper's general-purpose redundant-coordinate formulation (Section 5).

Every body has the coordinates q_i = [R_i; theta_i]: its centroid and its
Euler parameters (eqs. 80-83), so the lift has n_q = 63 coordinates. The
constraints are the 9 normalization conditions (eq. 140) and 5 equations for
each revolute (eq. 149) and prismatic (eq. 150) joint, n_c = 79 (eq. 159).
The equations of motion are the index-1 augmented system of eq. (164) on an
independent subset of the constraints (eq. 161), made into a Drake System
with continuous state z = [q; q'] (eq. 166) whose constraint drift is removed
after every integration step by generalized coordinate partitioning (GCP),
at position and velocity level, as Section 6.1 describes.

Nothing here is specific to the lift except ``RedundantLiftModel``'s output
map (which bodies give theta, h and s): the mechanism is data
(``lift_drake.mechanism``).

Derivatives are exact: the rotation matrix A(theta) = E E-bar^T (eq. 84) is a
quadratic form in theta, so a body-fixed vector A u-bar has the Jacobian
2 B(theta, .) u-bar and the second time derivative J theta'' + 2 A(theta') u-bar.
"""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from lift_drake.errors import UserError, check_choice
from lift_drake.linalg import Band, Partition, partition
from lift_drake.mechanism import Mechanism, lift_mechanism
from lift_drake.models import LiftModel
from lift_drake.rotations import (cross_rows,
                                  euler_parameters_from_rotation, joint_triad,
                                  rotation_from_euler, skew)

N_P = 7
"""Coordinates per body: 3 translations and 4 Euler parameters (eq. 81)."""
ACCELERATION_METHODS = ("augmented", "partitioned")
"""How ``RedundantFormulation.accelerations`` solves eq. (163)."""


# --- rotations -----------------------------------------------------------

def rotation_matrix(theta) -> np.ndarray:
    """A = E E-bar^T, eqs. (84)-(86), of one set of Euler parameters."""
    return _rotations(np.asarray(theta, float)[None])[0]


def _dot(a, b):
    """Row-wise dot product of (K, 3) arrays."""
    return np.einsum("ij,ij->i", a, b)


_EYE = np.eye(3)
_SKEW_BASIS = np.array([skew(e) for e in _EYE])


def _rotations(theta):
    """A(theta) (B, 3, 3) for rows of theta: the quadratic form of eq. (84),
    also evaluated at theta' for the second-derivative term."""
    p0, p = theta[:, 0], theta[:, 1:]
    return ((p0**2 - np.einsum("bi,bi->b", p, p))[:, None, None] * _EYE
            + 2 * p[:, :, None] * p[:, None, :]
            + 2 * p0[:, None, None] * np.einsum("iac,bi->bac", _SKEW_BASIS,
                                                p))


def _rotation_derivatives(theta):
    """dA/d theta (B, 4, 3, 3) of the quadratic form (exact)."""
    p0, p = theta[:, 0], theta[:, 1:]
    dA = np.empty((len(theta), 4, 3, 3))
    dA[:, 0] = 2 * p0[:, None, None] * _EYE \
        + 2 * np.einsum("iac,bi->bac", _SKEW_BASIS, p)
    e_p = _EYE[None, :, :, None] * p[:, None, None, :]    # e_i p^T
    dA[:, 1:] = (-2 * p[:, :, None, None] * _EYE
                 + 2 * (e_p + e_p.transpose(0, 1, 3, 2))
                 + 2 * p0[:, None, None, None] * _SKEW_BASIS)
    return dA


def g_bar_matrices(theta) -> np.ndarray:
    """G-bar = 2 E-bar = 2 [-p, p0 I - p-tilde] (B, 3, 4) for rows of Euler
    parameters theta, eq. (103) with its erratum (docs/modeling.md)."""
    p0, p = theta[:, 0], theta[:, 1:]
    G = np.empty((len(theta), 3, 4))
    G[:, :, 0] = -p
    G[:, :, 1:] = p0[:, None, None] * _EYE - _skews(p)
    return 2 * G


def _skews(u):
    """u-tilde (K, 3, 3) of the rows of u."""
    u_skew = np.zeros((len(u), 3, 3))
    u_skew[:, 0, 1], u_skew[:, 0, 2] = -u[:, 2], u[:, 1]
    u_skew[:, 1, 0], u_skew[:, 1, 2] = u[:, 2], -u[:, 0]
    u_skew[:, 2, 0], u_skew[:, 2, 1] = -u[:, 1], u[:, 0]
    return u_skew


# --- the formulation -----------------------------------------------------

ConstraintAnalysis = Partition
"""Eq. (161) at a configuration (``linalg.Partition``)."""


class RedundantFormulation:
    """C(q), C_q, Q_d, M, Q_b of Section 5 for a ``Mechanism``."""

    def __init__(self, mechanism: Mechanism):
        mechanism.validate()
        self.mechanism = mechanism
        self.n_bodies = len(mechanism.bodies)
        self.n_q = N_P * self.n_bodies
        self._vectors = []          # (body, local vector, is point)
        self._rows = []             # (alpha terms, beta terms, c0)
        for joint in mechanism.joints:
            self._add_joint(joint)
        self._damper_points = [
            (self._vector(d.body_i, d.u_i, True),
             self._vector(d.body_j, d.u_j, True), d.damping, d.coulomb,
             d.regularization)
            for d in mechanism.dampers]
        self._dampers = tuple(np.array(column) for column in zip(
            *self._damper_points)) if self._damper_points else ()
        self._actuators = [
            (self._vector(a.body, a.point, True), a.share,
             np.asarray(a.direction, float),
             None if a.anchor is None else np.asarray(a.anchor, float))
            for a in mechanism.actuators]
        self._prepare_arrays()
        self.n_c = self.n_bodies + len(self._rows)

    # Registry of body-fixed vectors and of the dot-product rows.
    def _vector(self, body: int, local, is_point: bool) -> int:
        """Index of the body-fixed vector (registered once: joints share
        points and axes)."""
        local = np.asarray(local, float)
        for k, (b, u, point) in enumerate(self._vectors):
            if b == body and point == is_point and np.array_equal(u, local):
                return k
        self._vectors.append((body, local, is_point))
        return len(self._vectors) - 1

    def _point_difference(self, joint):
        return [(self._vector(joint.body_i, joint.u_i, True), 1.0),
                (self._vector(joint.body_j, joint.u_j, True), -1.0)]

    def _triad_vectors(self, body, v):
        triad = joint_triad(np.asarray(v, float))
        return [self._vector(body, triad[:, k], False) for k in range(3)]

    def _add_joint(self, joint):
        d = self._point_difference(joint)
        t_i = self._triad_vectors(joint.body_i, joint.v_i)
        t_j = self._triad_vectors(joint.body_j, joint.v_j)
        if joint.type == "revolute":                                # (149)
            for axis in np.eye(3):
                self._rows.append(([(self._vector(0, axis, False), 1.0)],
                                   d, 0.0))
            for k in (1, 2):
                self._rows.append(([(t_i[k], 1.0)], [(t_j[0], 1.0)], 0.0))
        else:                                                       # (150)
            a_i, b_i, a_j, b_j = joint.w_coefficients
            for k in (1, 2):
                self._rows.append(([(t_i[k], 1.0)], d, 0.0))
            for k in (1, 2):
                self._rows.append(([(t_i[0], 1.0)], [(t_j[k], 1.0)], 0.0))
            w_i = [(t_i[1], a_i), (t_i[2], b_i)]
            w_j = [(t_j[1], a_j), (t_j[2], b_j)]
            self._rows.append((w_i, w_j, None))   # c0 from q0, eq. (150)

    def _prepare_arrays(self):
        K = len(self._vectors)
        self._v_body = np.array([b for b, _, _ in self._vectors])
        self._v_local = np.array([u for _, u, _ in self._vectors])
        self._v_point = np.array([pt for _, _, pt in self._vectors])
        self._v_moving = self._v_body > 0
        base = N_P * (np.maximum(self._v_body, 1) - 1)
        self._v_cols = base[:, None] + np.arange(N_P)[None, :]
        self._moving_index = np.nonzero(self._v_moving)[0]
        self._moving_body = self._v_body[self._moving_index] - 1
        # A(theta) u is quadratic in theta: (A u)_i = theta^T W_i theta,
        # W_i (4 x 4, symmetric) half the constant Hessian. dA/d theta is
        # linear in theta, so at the unit vectors e_b it gives W's columns
        # exactly (entries 0 and +-2 times u's).
        basis = _rotation_derivatives(np.eye(4))     # [b, a] = dA/da at e_b
        self._quadratic = 0.5 * np.einsum(
            "baij,kj->kiab", basis, self._v_local[self._moving_index])
        self._point_index = np.nonzero(self._v_point & self._v_moving)[0]
        self._point_body = self._v_body[self._point_index] - 1
        self._ground_value = np.where(self._v_moving[:, None], 0.0,
                                      self._v_local)
        self._zeros_k3 = np.zeros((K, 3))
        self._zeros_J = np.zeros((K, 3, N_P))
        self._theta_block = (N_P * np.arange(self.n_bodies)[:, None, None]
                             + 3 + np.arange(4)[None, :, None],
                             N_P * np.arange(self.n_bodies)[:, None, None]
                             + 3 + np.arange(4)[None, None, :])
        # Row terms as (index, coefficient) pairs padded to 2 terms with a
        # zero coefficient on vector 0.
        def pad(terms):
            terms = list(terms) + [(0, 0.0)] * (2 - len(terms))
            return [t[0] for t in terms], [t[1] for t in terms]
        alpha = [pad(r[0]) for r in self._rows]
        beta = [pad(r[1]) for r in self._rows]
        self._ai = np.array([a[0] for a in alpha])
        self._ac = np.array([a[1] for a in alpha])
        self._bi = np.array([b[0] for b in beta])
        self._bc = np.array([b[1] for b in beta])
        R = len(self._rows)
        rows = np.arange(R)[:, None]
        self._row_flat_index = np.concatenate(
            [rows * self.n_q + self._v_cols[index[:, t]]
             for index in (self._bi, self._ai) for t in (0, 1)],
            axis=0).ravel()
        self._phi_rows = np.arange(self.n_bodies)[:, None]
        self._phi_cols = N_P * self._phi_rows + 3 + np.arange(4)[None, :]
        # C_q's structural pattern, for the band of eq. (164)'s augmented
        # matrix (``_augmented_band``): a joint's row a . b depends on the
        # columns of the moving bodies whose vectors a and b combine (with
        # a nonzero coefficient; the padding's and the ground's are not).
        psi = np.zeros((R, self.n_q), bool)
        for index, coef in ((self._ai, self._ac), (self._bi, self._bc)):
            for t in (0, 1):
                k = index[:, t]
                used = (coef[:, t] != 0) & self._v_moving[k]
                psi[np.nonzero(used)[0][:, None], self._v_cols[k[used]]] = \
                    True
        phi = np.zeros((self.n_bodies, self.n_q), bool)
        phi[self._phi_rows, self._phi_cols] = True
        self._cq_pattern = np.vstack([phi, psi])
        self._bands = {}
        self._last_band = None
        self.masses = np.array([b.total_mass for b in self.mechanism.bodies])
        """Each body's mass with its payload (the default of the methods'
        ``masses`` argument)."""
        self._moments = np.array([b.moments for b in self.mechanism.bodies])
        self._base_masses = np.array([b.mass for b in self.mechanism.bodies])
        # Payloads off their body's centroid: (body, offset in its frame).
        self._offset_payloads = [
            (k, np.asarray(b.payload_offset, float))
            for k, b in enumerate(self.mechanism.bodies)
            if np.any(np.asarray(b.payload_offset, float) != 0)]
        self._gravity_rows = N_P * np.arange(self.n_bodies) + 2
        self._c0 = np.zeros(len(self._rows))
        self._c0_unset = np.array([r[2] is None for r in self._rows])
        self._c0[self._c0_unset] = self._dot_rows(self.initial_positions(),
                                                  np.zeros(self.n_q))[0][
            self._c0_unset]

    # --- kinematics ------------------------------------------------------

    def initial_positions(self) -> np.ndarray:
        """q_0 from the bodies' Table 4 data, eqs. (87)-(98)."""
        return mechanism_positions(self.mechanism)

    def _vector_kinematics(self, q, v):
        """World value, velocity, compact Jacobian (K, 3, 7) over the
        vector's body columns ``_v_cols`` and second-derivative term of
        every registered body-fixed vector (ground vectors are constant)."""
        Q = q.reshape(-1, N_P)
        V = v.reshape(-1, N_P)
        m, body = self._moving_index, self._moving_body
        value, velocity = self._ground_value.copy(), self._zeros_k3.copy()
        kappa, J = self._zeros_k3.copy(), self._zeros_J.copy()
        # Each vector's A u = theta^T W theta (``_quadratic``): d(A u)/d
        # theta = 2 W theta, the velocity its product with theta', kappa
        # 2 A(theta') u (a quarter of the instructions of forming each
        # body's A and dA/d theta and contracting them with u).
        W, theta, theta_dot = self._quadratic, Q[body, 3:], V[body, 3:]
        half = np.einsum("kiab,kb->kia", W, theta)
        J_theta = 2 * half
        value[m] = np.einsum("kia,ka->ki", half, theta)
        kappa[m] = 2 * np.einsum("kia,ka->ki", np.einsum(
            "kiab,kb->kia", W, theta_dot), theta_dot)
        velocity[m] = np.einsum("kia,ka->ki", J_theta, theta_dot)
        J[m, :, 3:] = J_theta
        points, point_body = self._point_index, self._point_body
        value[points] += Q[point_body, :3]
        velocity[points] += V[point_body, :3]
        J[points, :, :3] = np.eye(3)
        return value, velocity, J, kappa

    def _dot_rows(self, q, v, with_jacobian=False):
        """The rows alpha . beta - c0 of the joints, their second-derivative
        terms and (optionally) their Jacobian."""
        value, velocity, J, kappa = self._vector_kinematics(q, v)
        ai, ac, bi, bc = self._ai, self._ac, self._bi, self._bc

        def combo(x, index, coef):
            return (coef[:, 0, None] * x[index[:, 0]]
                    + coef[:, 1, None] * x[index[:, 1]])

        # The value, velocity and kappa of each row's a and b together.
        X = np.concatenate([value, velocity, kappa], axis=1)
        A, B = combo(X, ai, ac), combo(X, bi, bc)
        a, a_dot, a_kappa = A[:, :3], A[:, 3:6], A[:, 6:]
        b, b_dot, b_kappa = B[:, :3], B[:, 3:6], B[:, 6:]
        C = _dot(a, b) - self._c0
        kappa_rows = (_dot(a, b_kappa) + _dot(b, a_kappa)
                      + 2 * _dot(a_dot, b_dot))
        vectors = (value, velocity, J)
        if not with_jacobian:
            return C, kappa_rows, None, vectors
        # d(a.b)/dq = a^T J_b + b^T J_a, scattered from the compact blocks
        # (in _row_flat_index's order: b's two terms, then a's).
        parts = []
        for other, index, coef in ((a, bi, bc), (b, ai, ac)):
            w, J_terms = coef[:, :, None] * other[:, None, :], J[index]
            # sum_x w_x J_x, written out (einsum's loops cost a third more
            # at these sizes).
            parts.append(w[..., 0, None] * J_terms[:, :, 0]
                         + w[..., 1, None] * J_terms[:, :, 1]
                         + w[..., 2, None] * J_terms[:, :, 2])
        weights = np.concatenate([part.transpose(1, 0, 2) for part in parts],
                                 axis=0).ravel()
        R = len(C)
        Cq = np.bincount(self._row_flat_index, weights,
                         minlength=R * self.n_q).reshape(R, self.n_q)
        return C, kappa_rows, Cq, vectors

    def constraint_terms(self, q, v=None, return_vectors=False):
        """(C, C_q, kappa) with C'' = C_q q'' + kappa, so Q_d = -kappa
        (eq. 160); rows: the n_bodies normalizations (eq. 140), then the
        joints' equations in Table 6 order."""
        v = np.zeros(self.n_q) if v is None else v
        C_psi, kappa_psi, Cq_psi, vectors = self._dot_rows(q, v, True)
        theta = q.reshape(-1, N_P)[:, 3:]
        theta_dot = v.reshape(-1, N_P)[:, 3:]
        C_phi = np.einsum("ij,ij->i", theta, theta) - 1.0
        Cq_phi = np.zeros((self.n_bodies, self.n_q))
        Cq_phi[self._phi_rows, self._phi_cols] = 2 * theta
        kappa_phi = 2 * np.einsum("ij,ij->i", theta_dot, theta_dot)
        terms = (np.concatenate([C_phi, C_psi]), np.vstack([Cq_phi, Cq_psi]),
                 np.concatenate([kappa_phi, kappa_psi]))
        return (*terms, vectors) if return_vectors else terms

    def constraints(self, q) -> np.ndarray:
        """C(q), eq. (158)."""
        theta = q.reshape(-1, N_P)[:, 3:]
        C_psi = self._dot_rows(q, np.zeros(self.n_q))[0]
        return np.concatenate([np.einsum("ij,ij->i", theta, theta) - 1.0,
                               C_psi])

    def analyse(self, q, tolerance: float = 1e-9) -> ConstraintAnalysis:
        """Rank, independent constraints and the dependent/independent
        partition of the coordinates (eq. 161), by Gaussian elimination with
        full pivoting on C_q (``linalg.partition``). The normalization rows
        are eliminated first, so all of them are always kept (each involves
        only its own body)."""
        return partition(self.constraint_terms(q)[1], tolerance,
                         first_rows=range(self.n_bodies))

    # --- dynamics --------------------------------------------------------

    def mass_matrix(self, q, G=None, masses=None) -> np.ndarray:
        """M, eqs. (130)-(131): m I and G-bar^T I-bar G-bar per body
        (``masses``: each body's mass, default ``self.masses``)."""
        G = self._G_bars(q) if G is None else G
        masses = self.masses if masses is None else masses
        M = np.zeros((self.n_q, self.n_q))
        translation = N_P * np.arange(self.n_bodies)[:, None] + np.arange(3)
        M[translation, translation] = masses[:, None]
        M[self._theta_block] = np.einsum("bxi,bx,bxj->bij", G,
                                         self._moments, G)
        for b, u, m, J_theta, _ in self._payload_terms(q, None, masses):
            # m J_c^T J_c of the payload point, J_c = [I, J_theta]; m I is
            # in the translational block already.
            R, theta = N_P * b + np.arange(3), N_P * b + 3 + np.arange(4)
            M[np.ix_(R, theta)] += m * J_theta
            M[np.ix_(theta, R)] += m * J_theta.T
            M[np.ix_(theta, theta)] += m * J_theta.T @ J_theta
        return M

    def _payload_terms(self, q, v, masses):
        """For each payload off its centroid: (body, offset, mass,
        d(A u)/d theta (3, 4), 2 A(theta') u, the point's acceleration
        beyond J_c q'' (None without v))."""
        for b, u in self._offset_payloads:
            m = masses[b] - self._base_masses[b]
            theta = q[N_P * b + 3:N_P * b + 7]
            J_theta = np.einsum("kij,j->ik", _rotation_derivatives(
                theta[None])[0], u)
            extra = None if v is None else 2 * _rotations(
                v[N_P * b + 3:N_P * b + 7][None])[0] @ u
            yield b, u, m, J_theta, extra

    def _G_bars(self, q) -> np.ndarray:
        """G-bar (n_bodies, 3, 4) of every body, eq. (103)."""
        return g_bar_matrices(q.reshape(-1, N_P)[:, 3:])

    def generalized_forces(self, q, v, control_force: float,
                           vectors=None, G=None, masses=None) -> np.ndarray:
        """Q_b + Q_c: quadratic velocity (eq. 133), gravity (eq. 113),
        dampers (eqs. 122-123) and the control force (eq. 136)."""
        value, velocity, J = vectors or self._dot_rows(q, v)[3]
        G = self._G_bars(q) if G is None else G
        masses = self.masses if masses is None else masses
        Q = np.zeros(self.n_q)
        Q[self._gravity_rows] = -masses * self.mechanism.gravity    # (114)
        omega = np.einsum("bxi,bi->bx", G, v.reshape(-1, N_P)[:, 3:])
        gyroscopic = cross_rows(omega, self._moments * omega)           # (133)
        Q.reshape(-1, N_P)[:, 3:] -= np.einsum("bxi,bx->bi", G, gyroscopic)
        if self._damper_points:                                     # (123)
            i, j, sigma, coulomb, eps = self._dampers
            l_vec = value[i] - value[j]
            l_dot = velocity[i] - velocity[j]
            length = np.sqrt(_dot(l_vec, l_vec))
            rate = _dot(l_vec, l_dot) / length
            # Viscous (eq. 123) and Coulomb along each element, all at
            # once (a loop over N3's four cost 60k instructions more an
            # evaluation).
            F = (-(sigma * rate + coulomb * np.tanh(rate / eps)))[:, None] \
                * l_vec / length[:, None]
            np.add.at(Q, self._v_cols[i], np.einsum("dxj,dx->dj", J[i], F))
            np.add.at(Q, self._v_cols[j], -np.einsum("dxj,dx->dj", J[j], F))
        for k, share, direction, anchor in self._actuators:     # (136)
            if anchor is not None:
                # A cylinder pinned at the anchor: along its own line.
                line = value[k] - anchor
                direction = line / math.sqrt(line @ line)
            Q[self._v_cols[k]] += J[k].T @ (share * control_force
                                            * direction)
        for b, u, m, J_theta, extra in self._payload_terms(q, v, masses):
            # J_c^T (m g - m a_extra); m g on R is in the gravity rows.
            weight = np.array([0.0, 0.0, -m * self.mechanism.gravity])
            Q[N_P * b:N_P * b + 3] -= m * extra
            Q[N_P * b + 3:N_P * b + 7] += J_theta.T @ (weight - m * extra)
        return Q

    def dynamics_terms(self, q, v, control_force: float, masses=None):
        """(C_q, kappa, M, Q_b + Q_c) at (q, v), all the constraint rows:
        what eq. (164) is assembled from (``accelerations``) and what the
        joints' forces are split from (``loads.JointLoads``)."""
        _, Cq, kappa, vectors = self.constraint_terms(q, v, True)
        G = self._G_bars(q)
        return (Cq, kappa, self.mass_matrix(q, G, masses),
                self.generalized_forces(q, v, control_force, vectors, G,
                                        masses))

    def accelerations(self, q, v, control_force: float,
                      analysis: ConstraintAnalysis,
                      method: str = "augmented",
                      masses=None, terms=None) -> np.ndarray:
        """q'' of the index-1 equations (163) on the independent rows.

        ``method='augmented'``: the augmented system of eq. (164),
        [M C^T; C 0] [q''; lambda] = [Q_b + Q_c; Q_d], factored whole
        (n_a = 125 for the lift).

        ``method='partitioned'``: the same equations solved in the GCP
        partition q = (q_d, q_i) (the embedding technique Section 5.5 names
        beside it): with C = [C_d C_i], q' = B q_i', B = [-C_d^-1 C_i; I],
        and q'' = B q_i'' + g, g_d = C_d^-1 Q_d; premultiplying eq. (163) by
        B^T (B^T C^T = 0) leaves (B^T M B) q_i'' = B^T (Q - M g): one LU of
        C_d (62 x 62) and an n_f x n_f system instead of the 125 x 125 one.
        Both give the same q'' (a test checks it). ``terms``: those of
        ``dynamics_terms`` at (q, v), when the caller has them.
        """
        rows = analysis.independent_rows
        Cq, kappa, M, Q = terms or self.dynamics_terms(q, v, control_force,
                                                       masses)
        Qd = -kappa[rows]
        if method == "augmented":
            n, m = self.n_q, len(rows)
            rhs = np.concatenate([Q, Qd])
            band = self._augmented_band(rows)
            if band is not None:
                return band.solve(M, Cq, rhs)[:n]
            Cq = Cq[rows]
            Ma = np.zeros((n + m, n + m))
            Ma[:n, :n] = M
            Ma[:n, n:], Ma[n:, :n] = Cq.T, Cq
            return np.linalg.solve(Ma, rhs)[:n]
        check_choice("method", method, ACCELERATION_METHODS)
        Cq = Cq[rows]
        dep, ind = analysis.dependent_coordinates, \
            analysis.independent_coordinates
        solved = np.linalg.solve(Cq[:, dep],
                                 np.column_stack([Cq[:, ind], Qd]))
        B = np.zeros((self.n_q, len(ind)))
        B[dep], B[ind] = -solved[:, :len(ind)], np.eye(len(ind))
        g = np.zeros(self.n_q)
        g[dep] = solved[:, len(ind)]
        qdd_ind = np.linalg.solve(B.T @ M @ B, B.T @ (Q - M @ g))
        return B @ qdd_ind + g

    def _augmented_band(self, rows) -> "_AugmentedBand | None":
        """The band of eq. (164)'s augmented matrix on the independent
        ``rows`` (built once per partition), or None where it does not pay
        (``linalg.Band.worthwhile``)."""
        last = self._last_band
        if last is not None and last[0] is rows:
            return last[1]             # the same partition's rows again
        key = tuple(rows)
        if key not in self._bands:
            band = _AugmentedBand(self._cq_pattern, self.n_bodies,
                                  list(key))
            self._bands[key] = band if band.band.worthwhile else None
        self._last_band = (rows, self._bands[key])
        return self._bands[key]

    # --- constraint stabilization (GCP) -----------------------------------

    def project(self, q, v, analysis: ConstraintAnalysis,
                tolerance: float = 1e-13, max_iterations: int = 20):
        """Generalized coordinate partitioning: keep the independent
        coordinates and velocities, solve the independent constraints for
        the dependent ones: Newton at position level (the Jacobian of the
        first iterate reused, a chord method: after an integration step the
        drift is tiny), then the linear velocity-level equations.
        Returns (q, v, position residual); keeps the dependent block's
        1-norm condition number (LAPACK's estimate from its LU factors,
        Higham's, a lower bound that is usually exact) in
        ``last_condition``."""
        from scipy.linalg import lu_factor, lu_solve
        from scipy.linalg.lapack import dgecon

        q, v = q.copy(), v.copy()
        rows, dep = analysis.independent_rows, analysis.dependent_coordinates
        ind = analysis.independent_coordinates
        C, Cq, _ = self.constraint_terms(q)
        C, Cq = C[rows], Cq[rows]
        C_d = Cq[:, dep]
        # One LU of C_d (a third of an inverse's instructions) for the
        # chord iterations and the velocities.
        factors = lu_factor(C_d, check_finite=False)
        # The condition of the dependent block: the partition chosen at
        # one configuration can degenerate at another.
        norm = float(np.abs(C_d).sum(axis=0).max())
        reciprocal, _ = dgecon(factors[0], norm, norm="1")
        self.last_condition = math.inf if reciprocal == 0 else \
            1.0 / reciprocal
        for _ in range(max_iterations):
            residual = np.abs(C).max()
            if residual < tolerance:
                break
            q[dep] -= lu_solve(factors, C, check_finite=False)
            C = self.constraints(q)[rows]
        else:
            raise RuntimeError(
                f"GCP did not converge: constraint residual {residual:.3e}")
        v[dep] = -lu_solve(factors, Cq[:, ind] @ v[ind], check_finite=False)
        return q, v, residual


MAX_CONDITION = 1e6
"""Largest 1-norm condition number of the dependent block C_d of the
chosen partition before the model chooses another at the current
configuration (``RedundantLiftModel``). Along a run it stays between 1e2
and 2e4 for one to five stages (measured), except where the partition
degenerates (four stages under the paper's PD: 1e8 within a few steps)."""


# --- the Drake System -----------------------------------------------------

def mechanism_positions(mechanism: Mechanism) -> np.ndarray:
    """q of the bodies' posed data (centroids, X-Y-Z Euler angles),
    eqs. (87)-(98)."""
    q = np.zeros(N_P * len(mechanism.bodies))
    for k, body in enumerate(mechanism.bodies):
        q[N_P * k:N_P * k + 3] = body.position
        q[N_P * k + 3:N_P * k + 7] = euler_parameters_from_rotation(
            rotation_from_euler(body.euler_xyz))
    return q


class _AugmentedBand:
    """Eq. (164)'s augmented matrix [M C^T; C 0] solved in its band
    (``linalg.Band``): its structural pattern (M's 7 x 7 blocks, one per
    body, and the joints' columns of C_q on the independent rows)
    reordered by reverse Cuthill-McKee, and filled straight from M and C_q
    into LAPACK's band storage, without the dense matrix. The paper's
    lift's 125 x 125 matrix has a half-bandwidth of 22, three stages' 237 x
    237 one 26 (tests/models/test_redundant.py)."""

    def __init__(self, cq_pattern: np.ndarray, n_bodies: int, rows):
        """``cq_pattern``: C_q's structural pattern (all its rows),
        ``rows``: the independent ones the matrix takes."""
        cq_pattern = cq_pattern[rows]
        m, n = cq_pattern.shape
        pattern = np.zeros((n + m, n + m), bool)
        pattern[:n, :n] = np.kron(np.eye(n_bodies, dtype=bool),
                                  np.ones((N_P, N_P), bool))
        pattern[:n, n:], pattern[n:, :n] = cq_pattern.T, cq_pattern
        self.band = Band(pattern)
        (bi, bj), (si, sj) = self.band.entries
        in_m, upper = (si < n) & (sj < n), (si < n) & (sj >= n)
        lower = (si >= n) & (sj < n)
        # Flat indices (a 1-D take and put cost a third of 2-D fancy
        # indexing): into the band storage, M's entries' in M, and C_q's,
        # from the lower block C and the upper C^T, in the whole C_q.
        columns = self.band.storage().shape[1]
        rows = np.asarray(rows)
        c_rows = np.concatenate([si[lower] - n, sj[upper] - n])
        c_cols = np.concatenate([sj[lower], si[upper]])
        self._m = (bi[in_m] * columns + bj[in_m], si[in_m] * n + sj[in_m])
        self._c = (np.concatenate([bi[lower], bi[upper]]) * columns
                   + np.concatenate([bj[lower], bj[upper]]),
                   rows[c_rows] * n + c_cols)

    def solve(self, M, Cq, rhs) -> np.ndarray:
        """[q''; lambda] of eq. (164) for M and C_q (all its rows: the
        band takes the independent ones)."""
        ab = self.band.storage()
        flat = ab.reshape(-1)
        for (to, source), matrix in ((self._m, M), (self._c, Cq)):
            flat[to] = matrix.reshape(-1)[source]
        return self.band.solve_stored(ab, rhs)


class RedundantLiftModel(LeafSystem, LiftModel):
    """The redundant-coordinate model of Section 5 as a Drake System.

    Input ``control_force`` (F_c, N). Continuous state z = [q; q'] (126 for
    the lift, eq. 166), by default the mechanism's posed configuration at
    rest. Outputs ``lift_state`` [theta, theta', h, h', s, s'] (from bodies
    1, 5 and 6), ``actuator_state`` [s, s'] and ``state`` z. After every
    integration step the state is projected onto the constraints by GCP (a
    per-step unrestricted update). ``method`` picks how q'' is solved
    (``RedundantFormulation.accelerations``).

    The bodies' payload masses (the lift's load) are a numeric parameter of
    the context. ``rest_positions(height)`` gives the posed q at a platform
    height (for ``SetRestState``).
    """

    label = "redundant model"
    gives_loads = True
    load_signals = ("joint_forces",)
    marker = "s"
    expected_cost = 0.6
    reads_mechanism_files = True
    max_stages = None
    actuator_types = ("roller", "cylinder")

    def __init__(self, mechanism: Mechanism, bar="front_left_bar",
                 platform="platform", roller="front_bottom_roller",
                 method: str = "augmented", rest_positions=None,
                 actuator_state=None):
        LeafSystem.__init__(self)
        self._actuator_state = actuator_state
        check_choice("redundant_method", method, ACCELERATION_METHODS)
        self.method = method
        self.formulation = f = RedundantFormulation(mechanism)
        self._rest_positions = rest_positions
        self._base_masses = np.array([b.mass for b in mechanism.bodies])
        self._platform_name = platform
        names = [b.name for b in mechanism.bodies]
        self._bar, self._platform, self._roller = (
            names.index(bar), names.index(platform), names.index(roller))
        self.q0 = mechanism_positions(mechanism)
        self.analysis = f.analyse(self.q0)
        self.repartitions = 0
        """How often the partition was chosen again (``_repartition``)."""
        # Kept: looking a port up costs as much as evaluating it.
        self._force_port = self.DeclareVectorInputPort("control_force", 1)
        self.DeclareContinuousState(
            BasicVector(np.concatenate([self.q0, np.zeros(f.n_q)])),
            f.n_q, f.n_q, 0)
        self._payload = self.DeclareNumericParameter(BasicVector(
            [b.payload_mass for b in mechanism.bodies]))
        self.DeclareVectorOutputPort("lift_state", 6, self._calc_lift_state,
                                     {self.all_state_ticket()})
        self.DeclareVectorOutputPort("actuator_state", 2,
                                     self._calc_actuator_state,
                                     {self.all_state_ticket()})
        self.DeclareVectorOutputPort(
            "state", 2 * f.n_q,
            lambda context, out: out.SetFromVector(self._state(context)),
            {self.all_state_ticket()})
        from lift_drake.loads import JointLoads

        self._loads = JointLoads(f)
        self.load_outputs = {"joint_forces": tuple(
            f"{joint.name}.{axis}" for joint in mechanism.joints
            for axis in ("fx", "fy", "fz"))}
        self.DeclareVectorOutputPort(
            "joint_forces", 3 * len(mechanism.joints), self._calc_loads,
            {self.all_state_ticket(), self.all_input_ports_ticket(),
             self.all_parameters_ticket()})
        self.DeclarePerStepUnrestrictedUpdateEvent(self._project)

    @classmethod
    def check_scenario(cls, scenario) -> None:
        check_choice("redundant_method", scenario.redundant_method,
                     ACCELERATION_METHODS)

    @classmethod
    def from_scenario(cls, scenario, meshcat=None) -> "RedundantLiftModel":
        lift = scenario.lift
        mechanism = scenario.load_mechanism()
        if mechanism is not None:
            return cls(mechanism, method=scenario.redundant_method)
        cylinder = lift.actuator.type == "cylinder"
        return cls(lift_mechanism(lift, scenario.start_height),
                   method=scenario.redundant_method,
                   rest_positions=lambda h: mechanism_positions(
                       lift_mechanism(lift, h)),
                   actuator_state=(lambda state: lift.actuator_state(
                       state[0], state[1])) if cylinder else None)

    def run_statistics(self, context) -> dict:
        """How often the partition was chosen again since the last
        ``SetRestState``."""
        return {"repartitions": self.repartitions}

    def SetRestState(self, context, height: float) -> None:
        self.repartitions = 0
        if self._rest_positions is None:
            # A mechanism given as data is posed at one configuration only.
            posed = self.lift_state_of(np.concatenate(
                [self.q0, np.zeros(self.formulation.n_q)]))[2]
            if abs(posed - height) > 1e-9:
                raise UserError(
                    f"height = {height!r} m is not where this mechanism is "
                    f"posed (h = {posed:.9g} m): a run of a mechanism file "
                    "starts from its own configuration (set "
                    "initial_height to it)")
            q = self.q0
        else:
            q = self._rest_positions(height)
        self.GetMyMutableContextFromRoot(context).SetContinuousState(
            np.concatenate([q, np.zeros(self.formulation.n_q)]))

    def SetLiftParameters(self, context, lift) -> None:
        own = self.GetMyMutableContextFromRoot(context)
        payload = own.get_numeric_parameter(self._payload).CopyToVector()
        payload[self._platform] = lift.inertia.load_mass
        own.get_mutable_numeric_parameter(self._payload).SetFromVector(
            payload)

    agreement_tolerance = 1e-6
    """Integrated with error control at Table 7's accuracy 1e-8 like the
    minimal model, and projected onto its constraints after every step:
    the two agree to the integrators' error (measured 1.0e-7 m over B1)."""
    rest_tolerance = 1e-10
    """Euler parameters from the posed rotations (eqs. 95-98): round-off
    of the 79 constraint equations (measured 2e-16)."""

    def RestAccelerations(self, context) -> np.ndarray:
        own = self.GetMyMutableContextFromRoot(context)
        n = self.formulation.n_q
        z = self._state(own)
        z[n:] = 0.0
        own.SetContinuousState(z)
        return self.EvalTimeDerivatives(own).CopyToVector()[n:]

    def residual_at_rest(self, context) -> float:
        z = self._state(self.GetMyContextFromRoot(context))
        return float(np.abs(self.formulation.constraints(
            z[:self.formulation.n_q])).max())

    def _masses(self, context) -> np.ndarray:
        return self._base_masses + context.get_numeric_parameter(
            self._payload).get_value()
    def lift_state_of(self, z) -> np.ndarray:
        """[theta, theta', h, h', s, s'] of a state z: theta from bar 1's
        local x axis, theta' from its angular velocity about -Y."""
        n = self.formulation.n_q
        q, v = z[:n], z[n:]
        b, p, r = N_P * self._bar, N_P * self._platform, N_P * self._roller
        # The entries of A (eq. 84) and of A G-bar theta' (eq. 103) this
        # needs, written out on floats (forming A and G-bar on numpy cost
        # 5 % of N3_electric's run: a cylinder reads it at every
        # evaluation).
        p0, p1, p2, p3 = q[b + 3:b + 7].tolist()
        d0, d1, d2, d3 = v[b + 3:b + 7].tolist()
        diagonal = p0 * p0 - (p1 * p1 + p2 * p2 + p3 * p3)
        a00 = diagonal + 2 * p1 * p1
        a20 = 2 * p3 * p1 - 2 * p0 * p2
        # omega-bar = G-bar theta' = 2 (-p d0 + p0 d - p x d).
        w1 = 2 * (-p1 * d0 + p0 * d1 - (p2 * d3 - p3 * d2))
        w2 = 2 * (-p2 * d0 + p0 * d2 - (p3 * d1 - p1 * d3))
        w3 = 2 * (-p3 * d0 + p0 * d3 - (p1 * d2 - p2 * d1))
        omega_y = ((2 * p2 * p1 + 2 * p0 * p3) * w1
                   + (diagonal + 2 * p2 * p2) * w2
                   + (2 * p2 * p3 - 2 * p0 * p1) * w3)
        return np.array([math.atan2(a20, a00), -omega_y,
                         q[p + 2], v[p + 2], q[r], v[r]])

    def _state(self, context):
        return context.get_continuous_state_vector().CopyToVector()

    def _calc_lift_state(self, context, output: BasicVector):
        output.SetFromVector(self.lift_state_of(self._state(context)))

    def _calc_actuator_state(self, context, output: BasicVector):
        if self._actuator_state is not None:
            output.SetFromVector(self._actuator_state(
                self.lift_state_of(self._state(context))))
            return
        z = context.get_continuous_state_vector()
        r = N_P * self._roller
        output.SetFromVector([z.GetAtIndex(r),
                              z.GetAtIndex(self.formulation.n_q + r)])

    def _repartition(self, q) -> None:
        """Chooses the independent rows and dependent coordinates again at
        ``q``: the ones chosen at the initial configuration can lose rank
        elsewhere (measured on four stages: C_d's smallest singular value
        4e-8 after 0.1 s). Any full-rank choice gives the same motion."""
        self.analysis = self.formulation.analyse(q)
        self.repartitions += 1

    def _partitioned(self, q, solve):
        """``solve()``, with the partition chosen again at ``q`` first if
        the present one makes its system singular."""
        try:
            return solve()
        except np.linalg.LinAlgError:
            self._repartition(q)
            return solve()

    def DoCalcTimeDerivatives(self, context, derivatives):
        z = self._state(context)
        n = self.formulation.n_q
        force = self._force_port.Eval(context)[0]
        qdd = self._partitioned(z[:n], lambda: self.formulation.accelerations(
            z[:n], z[n:], force, self.analysis, self.method,
            self._masses(context)))
        derivatives.get_mutable_vector().SetFromVector(
            np.concatenate([z[n:], qdd]))

    def _calc_loads(self, context, output: BasicVector):
        """The force each joint applies to its body i (world frame), from
        the minimum-norm multipliers at the state's accelerations
        (``loads.JointLoads``)."""
        z = self._state(context)
        n = self.formulation.n_q
        q, v = z[:n], z[n:]
        force = self._force_port.Eval(context)[0]
        masses = self._masses(context)
        # One assembly of eq. (164)'s terms for both solves.
        terms = self.formulation.dynamics_terms(q, v, force, masses)
        qdd = self._partitioned(q, lambda: self.formulation.accelerations(
            q, v, force, self.analysis, self.method, masses, terms))
        lam, _, Cq = self._loads.multipliers(q, v, qdd, force, masses,
                                             terms=terms)
        output.SetFromVector(self._loads.body_i_forces(lam, Cq).ravel())

    def _project(self, context, state):
        z = self._state(context)
        n = self.formulation.n_q
        q, v, _ = self._partitioned(z[:n], lambda: self.formulation.project(
            z[:n], z[n:], self.analysis))
        if self.formulation.last_condition > MAX_CONDITION:
            self._repartition(q)
        state.get_mutable_continuous_state().SetFromVector(
            np.concatenate([q, v]))
        return EventStatus.Succeeded()
