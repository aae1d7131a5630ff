"""Rotation helpers shared by the SDF generator and the redundant model.

The paper poses every body by Euler angles of the X-Y-Z sequence
(eqs. 87-91) and describes its orientation by Euler parameters
(eqs. 80-86, 95-98); these are written here once.
"""

import math

import numpy as np


def rotation_from_euler(euler_xyz) -> np.ndarray:
    """A = A_x(alpha) A_y(beta) A_z(gamma), eqs. (88)-(91)."""
    a, b, c = euler_xyz
    Ax = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)],
                   [0, math.sin(a), math.cos(a)]])
    Ay = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0],
                   [-math.sin(b), 0, math.cos(b)]])
    Az = np.array([[math.cos(c), -math.sin(c), 0],
                   [math.sin(c), math.cos(c), 0], [0, 0, 1]])
    return Ax @ Ay @ Az


def euler_parameters_from_rotation(A: np.ndarray) -> np.ndarray:
    """Euler parameters of A, eqs. (95)-(98)."""
    a, b, c = A[:, 0], A[:, 1], A[:, 2]
    trace = a[0] + b[1] + c[2]                                     # (95)
    p0 = 0.5 * math.sqrt(max(1.0 + trace, 0.0))                    # (96)
    if p0 > 1e-8:                                                  # (97)
        return np.array([p0, (b[2] - c[1]) / (4 * p0),
                         (c[0] - a[2]) / (4 * p0), (a[1] - b[0]) / (4 * p0)])
    p = [math.sqrt(max(0.25 * (1 + 2 * d - trace), 0.0))           # (98)
         for d in (a[0], b[1], c[2])]
    return np.array([0.0, *p])


def cross_rows(a, b) -> np.ndarray:
    """Row-wise a x b of (n, 3) arrays (numpy's ``cross`` costs two to
    three times as much at these sizes)."""
    return np.column_stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]])


def skew(v) -> np.ndarray:
    """v-tilde, eq. (86)."""
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def joint_triad(v) -> np.ndarray:
    """[v_1 v_2 v_3] of a joint axis v (local), eqs. (141)-(146)."""
    vx, vy, vz = v
    w = math.hypot(vx, vz)                                         # (142)
    if w > 1e-12:                                                  # (143)
        v2 = np.array([-vx * vy / w, w, -vy * vz / w])
        v3 = np.array([-vz / w, 0.0, vx / w])
    else:                                                          # (145)
        v2 = np.array([0.0, 0.0, vy])
        v3 = np.array([vy, 0.0, 0.0])
    return np.column_stack([np.asarray(v, float), v2, v3])
