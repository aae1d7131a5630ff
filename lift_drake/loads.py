"""Loads for structural sizing: the force in every joint of Table 6.

**From the redundant model** (Section 5). Its equations of motion
M q'' + C_q^T lambda = Q (eq. 164) give the joints' forces as the
generalized constraint force -C_q^T lambda, split by the rows of each
joint; a joint's rows give the force it applies to each of its bodies (the
translational part) and the moment about the body's centroid (the
rotational part through G-bar: n-bar = G-bar Q_theta / 4, eqs. 103, 131).
At rest (q' = q'' = 0) at the eq. (39) force it is a static solve.

The lift is *overconstrained*: its 79 constraint rows have rank 62, so 17
self-stress states (lambda with C_q^T lambda = 0) leave part of the loads
undetermined by rigid-body statics (how a rigid platform shares its load
between the front and rear pantographs, for one, depends on the
structure's stiffness). ``JointLoads`` takes the minimum-norm multipliers,
the unique solution with no self-stress, and says which force components
are determined anyway (``determinate``). The sum of each front joint and
its rear twin in the pantographs' plane is determined, and is what the
planar free-body solution (``planar_loads``) checks. With the actuator on
both bottom rollers (``actuation="shared"``, half the force each) the
lift is symmetric and the minimum-norm loads are equal front and rear; with
the paper's actuator on the front roller only, the rear pantograph is held
through the platform and the split is the minimum-norm one.

**Dynamic loads** along a run: the same split of -C_q^T lambda with
lambda = argmin |lambda| subject to C_q^T lambda = Q - M q'' at each
sample (``RedundantLiftModel``'s ``joint_forces`` output port).
"""

import math
from dataclasses import dataclass

import numpy as np

from lift_drake.errors import UserError
from lift_drake.models.redundant import N_P, RedundantFormulation, \
    g_bar_matrices, rotation_matrix

GROUND = "ground"
ACTUATOR = "actuator"
"""The row name of an actuator's force on its body."""
ACTUATIONS = ("front", "shared")
"""Where the actuator pushes: the paper's front bottom roller, or both
bottom rollers with half the force each (``static_loads``)."""


@dataclass
class JointForce:
    """What one joint applies to one of its bodies (world frame)."""

    joint: str
    body: str
    force: np.ndarray
    """N."""
    moment: np.ndarray
    """N m, about the body's centroid (the force's own moment included)."""


def minimum_norm_solve(A, b) -> np.ndarray:
    """The least-squares solution of A x = b of least norm (LAPACK's
    complete orthogonal factorization, gelsy; a rank-deficient A is the
    rule here: relative singular values below 1e-10 count as zero)."""
    from scipy.linalg import lstsq

    return lstsq(A, b, cond=1e-10, lapack_driver="gelsy",
                 check_finite=False)[0]


class JointLoads:
    """Splits a mechanism's constraint forces by joint (see the module
    docstring). Rows of C: the n_bodies normalizations (eq. 140), then 5
    per joint in Table 6 order (eqs. 149, 150)."""

    ROWS_PER_JOINT = 5

    def __init__(self, formulation: RedundantFormulation):
        self.formulation = f = formulation
        mechanism = f.mechanism
        self.names = [GROUND] + [b.name for b in mechanism.bodies]
        self.joints = list(mechanism.joints)
        first = f.n_bodies
        self.rows = [np.arange(first + self.ROWS_PER_JOINT * k,
                               first + self.ROWS_PER_JOINT * (k + 1))
                     for k in range(len(self.joints))]
        assert first + self.ROWS_PER_JOINT * len(self.joints) == f.n_c
        body_i = np.array([j.body_i for j in self.joints])
        self._row_index = np.stack(self.rows)[:, :, None]
        self._column_index = (N_P * (body_i - 1))[:, None, None] \
            + np.arange(3)[None, None, :]

    def multipliers(self, q, v, qdd, control_force: float, masses=None,
                    terms=None):
        """(lambda, relative residual, C_q): the minimum-norm multipliers
        of C_q^T lambda = Q - M q'' (``terms``: ``dynamics_terms`` at
        (q, v), when the caller has them)."""
        Cq, _, M, Q = terms or self.formulation.dynamics_terms(
            q, v, control_force, masses)
        rhs = Q - M @ qdd
        lam = minimum_norm_solve(Cq.T, rhs)
        residual = np.linalg.norm(Cq.T @ lam - rhs) / max(
            np.linalg.norm(rhs), 1e-300)
        return lam, float(residual), Cq

    def body_i_forces(self, lam, Cq) -> np.ndarray:
        """(n_joints, 3): the force each joint applies to its body i (the
        translational part of ``joint_forces``, vectorized)."""
        blocks = Cq[self._row_index, self._column_index]   # (J, 5, 3)
        return -np.einsum("jrc,jr->jc", blocks, lam[self._row_index[:, :, 0]])

    def joint_forces(self, q, lam, Cq) -> list[JointForce]:
        """What every joint applies to each of its bodies (the ground
        included, as ``GROUND``), from the multipliers ``lam``."""
        out = []
        theta = q.reshape(-1, N_P)[:, 3:]
        for joint, rows in zip(self.joints, self.rows):
            generalized = -Cq[rows].T @ lam[rows]
            for body in (joint.body_i, joint.body_j):
                if body == 0:
                    continue
                block = generalized[N_P * (body - 1):N_P * body]
                n_bar = g_bar_matrices(theta[body - 1][None])[0] \
                    @ block[3:] / 4
                out.append(JointForce(
                    joint.name, self.names[body], block[:3].copy(),
                    rotation_matrix(theta[body - 1]) @ n_bar))
            if joint.body_j == 0:
                # The ground takes the reaction of what it applies.
                applied = out[-1]
                out.append(JointForce(joint.name, GROUND, -applied.force,
                                      np.full(3, np.nan)))
        return out

    def determinate(self, Cq, tolerance: float = 1e-9) -> dict:
        """(joint, body) -> three booleans: whether each world component of
        the force the joint applies to the body is fixed by rigid-body
        statics (orthogonal to every self-stress state)."""
        _, s, Vt = np.linalg.svd(Cq.T)
        rank = int(np.sum(s > tolerance * s[0]))
        null = Vt[rank:].T                     # self-stress states
        result = {}
        for joint, rows in zip(self.joints, self.rows):
            body = joint.body_i
            cols = slice(N_P * (body - 1), N_P * (body - 1) + 3)
            # force = -Cq[rows, cols]^T lambda[rows]: its functional of
            # lambda, applied to the self-stress states.
            functional = np.zeros((3, Cq.shape[0]))
            functional[:, rows] = -Cq[rows][:, cols].T
            scale = np.linalg.norm(functional, axis=1) + 1e-300
            leak = np.linalg.norm(functional @ null, axis=1) / scale
            result[(joint.name, self.names[body])] = leak < 1e-7
        return result


def _share_roller(mechanism) -> None:
    """Puts half the roller force on each bottom roller (``actuation =
    'shared'``) instead of the front one alone."""
    from lift_drake.mechanism import Actuation

    mechanism.actuators = [
        Actuation(mechanism.body_number(name), [0.0, 0.0, 0.0],
                  [1.0, 0.0, 0.0], share=0.5)
        for name in ("front_bottom_roller", "rear_bottom_roller")]


def actuator_forces(mechanism, force: float) -> list:
    """JointForce (joint ``actuator``) of each of the mechanism's
    actuators on its body at the mechanism's configuration: share x F along
    its direction, or for a cylinder along P - G, and its moment about the
    body's centroid."""
    from lift_drake.rotations import rotation_from_euler

    rows = []
    for a in mechanism.actuators:
        body = mechanism.bodies[a.body - 1]
        arm = rotation_from_euler(body.euler_xyz) @ np.asarray(a.point,
                                                               float)
        direction = np.asarray(a.direction, float)
        if a.anchor is not None:
            line = np.asarray(body.position, float) + arm - a.anchor
            direction = line / np.linalg.norm(line)
        applied = a.share * force * direction
        rows.append(JointForce(ACTUATOR, body.name, applied,
                               np.cross(arm, applied)))
    return rows


@dataclass
class StaticLoads:
    """The joints' forces at rest at one platform height."""

    height: float
    actuator_force: float
    """F (N) of eq. (39) at this height, all actuators together."""
    forces: list
    """JointForce of every joint on each of its bodies."""
    residual: float
    """|C_q^T lambda - Q| / |Q|: how closely the statics close."""
    determinate: dict
    actuator_forces: list
    """JointForce of each actuator on its body."""


def static_loads(lift, height: float, actuation: str = "front") -> \
        StaticLoads:
    """The redundant model of the lift (any number of stages, either
    actuator) at rest at ``height``, held by eq. (39)'s force (see the
    module docstring). ``actuation`` places the roller force; a cylinder
    always acts on both pantographs."""
    from lift_drake.design import equilibrium_force_at_height
    from lift_drake.errors import check_choice
    from lift_drake.mechanism import lift_mechanism
    from lift_drake.models.redundant import mechanism_positions

    check_choice("actuation", actuation, ACTUATIONS)
    mechanism = lift_mechanism(lift, height)
    if actuation == "shared" and lift.actuator.type == "roller":
        _share_roller(mechanism)
    formulation = RedundantFormulation(mechanism)
    loads = JointLoads(formulation)
    q = mechanism_positions(mechanism)
    zero = np.zeros(formulation.n_q)
    force = equilibrium_force_at_height(lift, height)
    lam, residual, Cq = loads.multipliers(q, zero, zero, force)
    return StaticLoads(height, force, loads.joint_forces(q, lam, Cq),
                       residual, loads.determinate(Cq),
                       actuator_forces(mechanism, force))


# --- the planar free-body solution ---------------------------------------

PLANAR_JOINTS = ("O", "E", "B", "A", "D", "A_guide", "B_guide")
"""The front pantograph's joints, as in Table 6 (forces on body i)."""


def planar_loads(lift, height: float, pantographs: int = 2,
                 force: float | None = None) -> dict:
    """The pantograph's free-body diagrams in its plane (x, z), an
    independent check of ``static_loads``: bar OB, bar AD, the bottom and
    top rollers and the platform, the forces in O, E, B, A, D (2 each) and
    the guides' normal forces (1 each): 12 unknowns, 13 equations (3 per
    bar and for the platform, 2 per roller), consistent at eq. (39)'s
    force, solved by least squares.

    ``pantographs=2``: front and rear superposed (bars and rollers twice,
    the whole platform, the whole force): their sums, which rigid statics
    determines whatever the split. ``pantographs=1``: one pantograph with
    half the platform and half the force (the symmetric split).

    Returns joint -> (x, z) force on Table 6's body i, and the relative
    residual under 'residual'."""
    from lift_drake.design import equilibrium_force_at_height

    p, i = lift, lift.inertia
    g, L = p.g, p.L
    theta = p.theta_of_height(height)
    s, h = L * math.cos(theta), L * math.sin(theta)
    share = 1.0 if pantographs == 2 else 0.5
    F = (equilibrium_force_at_height(p, height) if force is None
         else force) * share
    w_bar = -pantographs * i.bar_mass * g
    w_roller = -pantographs * i.roller_mass * g
    w_platform = -share * (i.platform_mass + i.load_mass) * g
    # Unknowns: O(2) E(2) B(2) A(2) D(2) N_A N_B.
    index = {"O": 0, "E": 2, "B": 4, "A": 6, "D": 8}
    n_A, n_B = 10, 11
    rows, rhs = [], []

    def equation(terms, constant):
        row = np.zeros(12)
        for k, c in terms:
            row[k] += c
        rows.append(row)
        rhs.append(-constant)

    # Each body: list of (unknown x index or None, unknown z index,
    # sign, point) contributions, plus its weight and where it acts.
    bodies = {
        "bar_OB": ([("O", 1, (0.0, 0.0)), ("E", 1, (s / 2, h / 2)),
                    ("B", 1, (s, h))], [], w_bar, (s / 2, h / 2)),
        "bar_AD": ([("E", -1, (s / 2, h / 2)), ("A", 1, (s, 0.0)),
                    ("D", 1, (0.0, h))], [], w_bar, (s / 2, h / 2)),
        "bottom_roller": ([("A", -1, (s, 0.0))], [(n_A, 1, (s, 0.0))],
                          w_roller, (s, 0.0)),
        "top_roller": ([("B", -1, (s, h))], [(n_B, 1, (s, h))], w_roller,
                       (s, h)),
        "platform": ([("D", -1, (0.0, h))], [(n_B, -1, (s, h))],
                     w_platform, (L / 2, h)),
    }
    for name, (pins, normals, weight, at) in bodies.items():
        fx, fz, moment = [], [], []
        for joint, sign, (x, z) in pins:
            k = index[joint]
            fx.append((k, sign))
            fz.append((k + 1, sign))
            moment += [(k, -sign * z), (k + 1, sign * x)]   # x f_z - z f_x
        for k, sign, (x, z) in normals:
            fz.append((k, sign))
            moment.append((k, sign * x))
        actuator = F if name == "bottom_roller" else 0.0
        equation(fx, actuator)
        equation(fz, weight)
        if name not in ("bottom_roller", "top_roller"):
            # Rollers: pins at their centroids, no moment equation.
            equation(moment, at[0] * weight)
    A, b = np.array(rows), np.array(rhs)
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    residual = np.linalg.norm(A @ x - b) / np.linalg.norm(b)
    result = {name: np.array([x[k], x[k + 1]]) for name, k in index.items()}
    result["A_guide"] = np.array([0.0, x[n_A]])
    result["B_guide"] = np.array([0.0, x[n_B]])
    result["residual"] = float(residual)
    return result


# --- tables, files, figures ----------------------------------------------

CSV_COLUMNS = ("joint", "body", "fx", "fy", "fz", "magnitude")
ONE_SIDED = {"A_guide": 1.0, "A'_guide": 1.0, "B_guide": -1.0,
             "B'_guide": -1.0}
"""The supports that push one way only, and the sign of the vertical
force each can apply to its roller (the joint's body i): a bottom roller
rests on the floor's guide (pushed up, +1), the platform rests on its top
rollers (pushes them down, -1). A reaction of the other sign pulls the
roller off its guide: a lift-off unless the guide holds it from both
sides (``lift_offs``)."""


def static_rows(statics: list) -> list:
    """(height, JointForce) of every joint on each body, and the
    actuator, for a list of StaticLoads."""
    return [(s.height, f) for s in statics
            for f in s.forces + s.actuator_forces]


def run_rows(result) -> list:
    """(time, JointForce) of every joint on its body i, and the actuator,
    from a run that recorded ``joint_forces``."""
    from lift_drake.mechanism import lift_mechanism

    from lift_drake.models import model_class

    signals = [name for name in model_class(result.scenario.model)
               .load_signals if name in result.signals]
    if not signals:
        raise UserError("the run recorded no joint forces: run it with "
                        "record_loads on a model that gives them")
    mechanism = result.scenario.load_mechanism() or lift_mechanism(
        result.scenario.lift)
    names = [GROUND] + [b.name for b in mechanism.bodies]
    joints = {joint.name: joint for joint in mechanism.joints}
    series = []                     # (joint, body i, (N, 3) forces)
    for name in signals:
        columns = result.signal_columns[name]
        values = result.signals[name]
        for k in range(0, len(columns), 3):
            joint = columns[k].rsplit(".", 1)[0]
            series.append((joint, names[joints[joint].body_i],
                           values[:, k:k + 3]))
    applied = result.lift_force
    theta = result.signals["lift_state"][:, 0]
    for a in mechanism.actuators:
        direction = np.broadcast_to(np.asarray(a.direction, float),
                                    (len(theta), 3))
        if a.anchor is not None:
            # The cylinder's line P - G at each theta, in its pantograph's
            # plane.
            x, z = result.scenario.lift.actuator.pin_offset(theta)
            line = np.column_stack([x, np.zeros_like(theta), z])
            direction = line / np.linalg.norm(line, axis=1)[:, None]
        series.append((ACTUATOR, names[a.body],
                       a.share * applied[:, None] * direction))
    return [(t, JointForce(joint, body, forces[k], np.zeros(3)))
            for k, t in enumerate(result.time)
            for joint, body, forces in series]


def _csv(rows, first: str) -> str:
    lines = [",".join((first, *CSV_COLUMNS))]
    for x, f in rows:
        lines.append(f"{x:.9g},{f.joint},{f.body}," + ",".join(
            f"{c:.9g}" for c in (*f.force, np.linalg.norm(f.force))))
    return "\n".join(lines) + "\n"


def _peaks(rows, key_body) -> dict:
    """joint -> (largest |force| on the joint's reported body, at x)."""
    peaks = {}
    for x, f in rows:
        if f.body != key_body.get(f.joint, f.body):
            continue
        magnitude = float(np.linalg.norm(f.force))
        if f.joint not in peaks or magnitude > peaks[f.joint][0]:
            peaks[f.joint] = (magnitude, float(x))
    return peaks


def _twin(joint: str) -> str:
    """The same joint of the other pantograph (A_guide <-> A'_guide)."""
    head, _, tail = joint.partition("_")
    return (head[:-1] if head.endswith("'") else head + "'") + "_" + tail


def lift_offs(rows, key_body) -> dict:
    """joint -> where a one-sided support (``ONE_SIDED``) would have to
    pull: {'at': the first height or time, 'fz': the most adverse vertical
    force (N, on the joint's body i), 'where_most': its height or time,
    'determined': the first height or time at which the joint and its twin
    of the other pantograph pull together (None: never)}. Rigid statics
    leave the split between the pantographs undetermined (the minimum-norm
    one is reported, the module docstring), their sum not: a pull of the sum is a lift-off whatever
    the structure's stiffness, a pull of one share alone may not be. The
    supports that only push as they can are left out."""
    vertical = {}                   # x -> joint -> fz on its body i
    for x, f in rows:
        if f.joint in ONE_SIDED and f.body == key_body.get(f.joint, f.body):
            vertical.setdefault(float(x), {})[f.joint] = float(f.force[2])
    found = {}
    for x, forces in vertical.items():
        for joint, fz in forces.items():
            sign = ONE_SIDED[joint]
            if sign * fz >= 0:
                continue
            both = fz + forces.get(_twin(joint), 0.0)
            entry = found.setdefault(joint, {"at": x, "fz": fz,
                                             "where_most": x,
                                             "determined": None})
            if sign * fz < sign * entry["fz"]:
                entry.update(fz=fz, where_most=x)
            if sign * both < 0 and entry["determined"] is None:
                entry["determined"] = x
    return found


def summary(static, run=None) -> dict:
    """Per joint: the static maximum over the heights, the dynamic peak
    over the run and their ratio (the dynamic amplification factor), each
    on the joint's body i; for a one-sided support (``ONE_SIDED``) which
    way it pushes and where it would have to pull instead
    (``lift_offs``: None where it never does)."""
    body_i = {}
    for _, f in static:
        body_i.setdefault(f.joint, f.body)
    statics = _peaks(static, body_i)
    dynamics = _peaks(run, body_i) if run else {}
    static_offs = lift_offs(static, body_i)
    run_offs = lift_offs(run, body_i) if run else {}
    joints = {}
    for joint, (value, height) in statics.items():
        entry = {"body": body_i[joint], "static_max": value,
                 "static_max_height": height}
        if joint in dynamics:
            peak, time = dynamics[joint]
            entry.update(dynamic_peak=peak, dynamic_peak_time=time,
                         amplification=peak / value if value > 0
                         else math.inf)
        if joint in ONE_SIDED:
            entry["pushes"] = "up" if ONE_SIDED[joint] > 0 else "down"
            entry["lifts_off_statics"] = static_offs.get(joint)
            if run:
                entry["lifts_off_run"] = run_offs.get(joint)
        joints[joint] = entry
    pins = {j: e for j, e in joints.items() if j != ACTUATOR}
    result = {"joints": joints,
              "most_loaded": max(pins, key=lambda j: pins[j]["static_max"])}
    moving = [j for j in pins if "dynamic_peak" in pins[j]]
    if moving:
        result["most_loaded_in_run"] = max(
            moving, key=lambda j: pins[j]["dynamic_peak"])
    return result


def loads_figure(rows, xlabel: str, title: str):
    """Small multiples: a panel per joint, its front pantograph's force
    solid and its rear twin's dashed (magnitudes on the joint's body i,
    kN), the points where a one-sided support would have to pull marked
    x (``lift_offs``)."""
    import matplotlib.pyplot as plt

    body_i = {}
    for _, f in rows:
        body_i.setdefault(f.joint, f.body)
    series = {}
    for x, f in rows:
        if f.body == body_i[f.joint]:
            points = series.setdefault(f.joint, ([], [], []))
            points[0].append(x)
            points[1].append(np.linalg.norm(f.force) / 1e3)
            points[2].append(ONE_SIDED.get(f.joint, 0.0) * f.force[2] < 0)
    panels = {}                    # front joint name -> its joints
    for joint in series:
        panels.setdefault(joint.replace("'", ""), []).append(joint)
    columns = min(4, len(panels))
    count = -(-len(panels) // columns)
    figure, axes = plt.subplots(count, columns, sharex=True, squeeze=False,
                                figsize=(3.2 * columns, 2.2 * count + 0.8))
    for axis, (name, joints) in zip(axes.flat, panels.items()):
        for joint in joints:
            x, y, pulls = (np.asarray(v) for v in series[joint])
            axis.plot(x, y, "--" if "'" in joint else "-", color="k",
                      lw=1.0, label=f"{joint} ({body_i[joint]})")
            if pulls.any():
                axis.plot(x[pulls], y[pulls], "x", color="C3",
                          label=f"{joint} must pull (lift-off)")
        axis.set_title(name, fontsize=9)
        axis.grid(True, alpha=0.3)
        axis.tick_params(labelsize=7)
        axis.legend(fontsize=6, loc="best")
    for axis in axes.flat[len(panels):]:
        axis.set_visible(False)
    for axis in axes[:, 0]:
        axis.set_ylabel("|force| (kN)", fontsize=8)
    for axis in axes[-1]:
        axis.set_xlabel(xlabel, fontsize=8)
    figure.suptitle(f"{title}: each joint's force on its body i, front "
                    "pantograph solid, rear dashed", fontsize=10)
    figure.tight_layout()
    return figure


def write_loads(folder, static, run=None, note: str = "") -> list:
    """loads_static.csv, loads_summary.json, loads_static.png and, with a
    run, loads_run.csv and loads_run.png, published together into the
    output folder ``folder`` (``lift_drake.outputs``); a study without a
    run removes the run files of an earlier one."""
    import json

    from lift_drake.figures import save_figure
    from lift_drake.outputs import open_output

    data = summary(static, run)
    data["note"] = note
    with open_output(folder, "loads") as out:
        with out.transaction() as staging:
            staging.write_text("loads_static.csv", _csv(static, "height"))
            staging.write_text("loads_summary.json",
                               json.dumps(data, indent=2) + "\n")
            save_figure(loads_figure(static, "platform height h (m)",
                                     "static joint forces (eq. 39 held)"),
                        staging.file("loads_static.png"))
            if run:
                staging.write_text("loads_run.csv", _csv(run, "time"))
                save_figure(loads_figure(run, "t (s)", "joint forces along "
                                         "the run"),
                            staging.file("loads_run.png"))
        if not run:
            for name in ("loads_run.csv", "loads_run.png"):
                out.remove(name)
    return [out.path / name for name in (
        "loads_static.csv", "loads_summary.json", "loads_static.png",
        *(("loads_run.csv", "loads_run.png") if run else ()))]


def summary_text(data: dict) -> str:
    """The summary as a table: each row the magnitude of the force in one
    joint, or of one actuator (a cylinder is one per pantograph: the
    whole lift's force is their sum, ``lift-drake statics``)."""
    lines = ["the force in each joint, one joint at a time (a pantograph's "
             "own: front and rear rows apart; an actuator row: that one "
             "actuator's force), magnitudes",
             f"{'joint':<10s}{'body':<22s}{'static max (N)':>15s}"
             f"{'at h (m)':>10s}{'dynamic peak (N)':>18s}{'at t (s)':>10s}"
             f"{'ratio':>8s}"]
    for joint, e in data["joints"].items():
        line = (f"{joint:<10s}{e['body']:<22s}{e['static_max']:>15.6g}"
                f"{e['static_max_height']:>10.3f}")
        if "dynamic_peak" in e:
            line += (f"{e['dynamic_peak']:>18.6g}"
                     f"{e['dynamic_peak_time']:>10.3f}"
                     f"{e['amplification']:>8.2f}")
        lines.append(line)
    lines.append(f"most loaded joint: {data['most_loaded']} (statics)"
                 + (f", {data['most_loaded_in_run']} (the run)"
                    if "most_loaded_in_run" in data else ""))
    for joint, e in data["joints"].items():
        for key, where in (("lifts_off_statics", "h"),
                           ("lifts_off_run", "t")):
            off = e.get(key)
            if off:
                unit = "m" if where == "h" else "s"
                pull = "down" if e["pushes"] == "up" else "up"
                sure = off["determined"] is not None
                lines.append(
                    (f"LIFT-OFF: {joint} must pull {e['body']} {pull}"
                     if sure else
                     f"possible lift-off: {joint}'s share pulls "
                     f"{e['body']} {pull}")
                    + f" first at {where} = "
                    f"{off['determined'] if sure else off['at']:.3f} {unit}"
                    " (fz = "
                    f"{off['fz']:.6g} N at {where} = "
                    f"{off['where_most']:.3f} {unit}): "
                    + (f"the two pantographs' {joint.split('_')[0].strip(chr(39))}"
                       " guides pull together, so a guide that only pushes "
                       f"{e['pushes']} lets the rollers lift off; it must "
                       "hold them from both sides" if sure else
                       "the front/rear split is the minimum-norm one, which "
                       "rigid statics leave undetermined; their sum pushes"))
    return "\n".join(lines)
