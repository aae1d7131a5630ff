"""The lift in MuJoCo: the peer that issue 27 measures the SAP plant against.

    python benchmarks/mujoco_peer.py [--time-steps 5e-4 2e-4 1e-4]

(``run_benchmarks.py --only mujoco`` runs it beside the SAP and continuous
plants; it needs ``pip install mujoco``, which the project itself does not.)

The MJCF is written from the same SDF the plant parses (``lift_sdf_text``),
through Drake's own reading of it: every body with its mass, centre of mass
and inertia, every tree joint (revolute, prismatic, weld) with its axis and
damping, nested as MuJoCo's kinematic tree, and every
``drake:ball_constraint`` as a MuJoCo ``connect`` equality. Gravity is
Table 3's. MuJoCo's equality constraints are soft, like SAP's: their time
constant is set to twice the time step, the stiffest MuJoCo accepts
(``solref``; MuJoCo's documentation, "Solver parameters"), damping ratio 1,
and their impedance (``solimp``'s d_min, d_max: the share of the reference
acceleration the solver enforces) is MuJoCo's default 0.9-0.95 or closer
to 1, which the benchmark varies: it sets the closures' steady sag.
The integrator is ``implicitfast`` (joint damping implicit). The paper's
controller (eqs. 60-64, the values ``PaperController.parameter_values``
gives) is evaluated in Python before every ``mj_step``, as a MuJoCo user
writes it, on the roller's position s = s_0 + q_slider_A and speed; its
force acts on slider_A through a motor actuator. h is the platform's
origin height (the SDF places it at h, Table 4).

What is timed is what a user waits for: writing and compiling the model,
the stepping loop and the recording of h at the output period (1 ms).
"""

import argparse
import math
import time
import xml.etree.ElementTree as ET

import numpy as np

ACTUATED_SLIDER = "slider_A"
PLATFORM = "platform"


def _vector(values) -> str:
    return " ".join(repr(float(v)) for v in values)


MUJOCO_DEFAULT_IMPEDANCE = (0.9, 0.95)
"""MuJoCo's default d_min, d_max of a constraint's impedance (solimp)."""


def mjcf_from_sdf(sdf_text: str, gravity: float, time_step: float,
                  impedance=MUJOCO_DEFAULT_IMPEDANCE) -> str:
    """The MJCF of the SDF's tree and ball closures (module docstring);
    ``impedance``: the closures' (d_min, d_max), the share of the
    constraint's reference acceleration MuJoCo's solver enforces (its
    "solimp"; 1 would be rigid)."""
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.parsing import Parser
    from lift_drake.models.continuous_plant import read_ball_constraints
    from pydrake.multibody.tree import (BodyIndex, PrismaticJoint,
                                        RevoluteJoint, WeldJoint)

    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(sdf_text, "sdf")
    plant.Finalize()
    context = plant.CreateDefaultContext()
    world = plant.world_body()

    root = ET.Element("mujoco", model="scissor_lift")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    option = ET.SubElement(root, "option", timestep=repr(time_step),
                           gravity=_vector([0, 0, -gravity]),
                           integrator="implicitfast")
    ET.SubElement(option, "flag", contact="disable")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "equality", solref=_vector([2 * time_step, 1.0]),
                  solimp=_vector([*impedance, 0.001, 0.5, 2.0]))
    worldbody = ET.SubElement(root, "worldbody")

    # The tree: each body under its parent, posed at the SDF's
    # configuration (q = 0), its joint in its own frame.
    joint_of = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        joint_of[joint.child_body().index()] = joint
    elements = {world.index(): worldbody}
    pending = [plant.get_body(BodyIndex(i))
               for i in range(1, plant.num_bodies())]
    while pending:
        for body in list(pending):
            joint = joint_of[body.index()]
            parent = joint.parent_body()
            if parent.index() not in elements:
                continue
            pending.remove(body)
            X_WP = plant.EvalBodyPoseInWorld(context, parent)
            X_WB = plant.EvalBodyPoseInWorld(context, body)
            X_PB = X_WP.inverse() @ X_WB
            element = ET.SubElement(
                elements[parent.index()], "body", name=body.name(),
                pos=_vector(X_PB.translation()),
                quat=_vector(X_PB.rotation().ToQuaternion().wxyz()))
            elements[body.index()] = element
            M = body.CalcSpatialInertiaInBodyFrame(context)
            com = M.get_com()
            I = M.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()
            # A point mass (the load) gets a negligible inertia, which
            # MuJoCo requires of every body with mass.
            I = I + np.eye(3) * 1e-9
            ET.SubElement(element, "inertial", pos=_vector(com),
                          mass=repr(M.get_mass()), fullinertia=_vector(
                              [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2],
                               I[1, 2]]))
            if isinstance(joint, WeldJoint):
                continue
            X_BJ = joint.frame_on_child().CalcPoseInBodyFrame(context)
            if isinstance(joint, RevoluteJoint):
                kind, axis = "hinge", joint.revolute_axis()
            elif isinstance(joint, PrismaticJoint):
                kind, axis = "slide", joint.translation_axis()
            else:
                raise ValueError(f"joint {joint.name()}: {joint.type_name()}"
                                 " has no MuJoCo counterpart here")
            ET.SubElement(element, "joint", name=joint.name(), type=kind,
                          pos=_vector(X_BJ.translation()),
                          axis=_vector(X_BJ.rotation().matrix() @ axis),
                          damping=repr(joint.default_damping()))
    equality = ET.SubElement(root, "equality")
    for _, body_A, p_AP, body_B, _ in read_ball_constraints(sdf_text):
        ET.SubElement(equality, "connect", body1=body_A, body2=body_B,
                      anchor=_vector(p_AP))
    actuator = ET.SubElement(root, "actuator")
    ET.SubElement(actuator, "motor", joint=ACTUATED_SLIDER, gear="1")
    return ET.tostring(root, encoding="unicode")


def simulate_mujoco(scenario, time_step: float,
                    impedance=MUJOCO_DEFAULT_IMPEDANCE) -> dict:
    """``scenario`` (the paper's controller on a one-stage roller lift) in
    MuJoCo at ``time_step``: {'time', 'h', 'wall', 'steps'}."""
    import mujoco

    from lift_drake.controllers.paper import (PaperController,
                                              feedback_law, feedforward_law)
    from lift_drake.sdf_model import lift_sdf_text

    lift = scenario.lift
    start = time.perf_counter()
    model = mujoco.MjModel.from_xml_string(
        mjcf_from_sdf(lift_sdf_text(lift), lift.g, time_step, impedance))
    data = mujoco.MjData(model)
    (F_0, F_e, T_a), (k_c, sigma_c, s_e) = \
        PaperController.parameter_values(lift)
    slider = model.joint(ACTUATED_SLIDER)
    i_q, i_v = int(slider.qposadr[0]), int(slider.dofadr[0])
    platform = model.body(PLATFORM).id
    s_0 = lift.s_0
    period = scenario.output_period
    steps = round(scenario.duration / time_step)
    every = max(1, round(period / time_step))
    times, heights = [0.0], [float(data.xpos[platform][2])]
    qpos, qvel, ctrl, xpos = data.qpos, data.qvel, data.ctrl, data.xpos
    mujoco.mj_forward(model, data)
    heights[0] = float(xpos[platform][2])
    for k in range(1, steps + 1):
        t = data.time
        ctrl[0] = (feedforward_law(t, F_0, F_e, T_a)
                   + feedback_law(s_0 + qpos[i_q], qvel[i_v], k_c, sigma_c,
                                  s_e))
        mujoco.mj_step(model, data)
        if k % every == 0:
            times.append(data.time)
            heights.append(float(xpos[platform][2]))
    wall = time.perf_counter() - start
    return {"time": np.array(times), "h": np.array(heights), "wall": wall,
            "steps": steps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-steps", type=float, nargs="+",
                        default=[5e-4, 2e-4, 1e-4])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--impedance", type=float, nargs=2,
                        default=list(MUJOCO_DEFAULT_IMPEDANCE),
                        metavar=("D_MIN", "D_MAX"))
    args = parser.parse_args()
    from lift_drake.scenario import load_scenario

    scenario = load_scenario("B1").replace(duration=args.duration,
                                           output_period=1e-3)
    h_e = scenario.lift.physical.final_height
    for dt in args.time_steps:
        run = simulate_mujoco(scenario, dt, args.impedance)
        print(f"MuJoCo {dt:g} s: {run['wall']:.2f} s wall, {run['steps']} "
              f"steps, steady-state error {abs(run['h'][-1] - h_e):.2e} m, "
              f"max h {run['h'].max():.4f} m"
              + ("" if math.isfinite(run["h"][-1]) else " (diverged)"))


if __name__ == "__main__":
    main()
