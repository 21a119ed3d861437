"""Tests of scaratune.Robot (ctest python.pytest; by hand:
PYTHONPATH=build/python SCARATUNE_SOURCE_DIR=. /usr/bin/python3 -m pytest python/tests/test_robot.py).

The references are known without the module: the paper SCARA's closed-form M(q)
and C(q, dq) dq (the consistent reading of paper Eq. (1),
docs/explanation/model-and-laws.md), the planar arm's g(q) from its potential
energy, and, when PyKDL imports, Orocos KDL's ChainDynParam on a KDL chain built
here from the URDF text (kdl_parser's rules: one segment per joint, the joint
axis turned into the parent frame, the inertia turned into the link frame).
"""

import json
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import scaratune

SOURCE = os.environ.get("SCARATUNE_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
ROBOTS = os.path.join(SOURCE, "data", "robots")
SHIPPED = ["paper_scara.urdf", "scara_flange.urdf", "planar3.urdf", "ur5_like.urdf"]


def robot_path(name):
    return os.path.join(ROBOTS, name)


def consistent_scara(q, dq):
    """M and C dq of paper Eq. (1), the consistent reading (C from M's Christoffel symbols)."""
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    m12 = 0.003006 * c2 - 0.002535 * s2 + 0.02934
    M = np.array([[0.006012 * c2 - 0.00507 * s2 + 0.065, m12], [m12, 0.02934]])
    h = 0.003006 * s2 + 0.002535 * c2
    C = np.array([[-h * dq[1], -h * (dq[0] + dq[1])], [h * dq[0], 0.0]])
    return M, C @ dq


def test_paper_scara_is_the_consistent_closed_form():
    robot = scaratune.Robot(robot_path("paper_scara.urdf"))
    assert robot.dof == 2
    assert len(robot.joint_names) == 2 and len(robot.link_names) == 2
    rng = np.random.default_rng(28)
    for _ in range(200):
        q = rng.uniform(-2 * math.pi, 2 * math.pi, 2)
        dq = rng.uniform(-20, 20, 2)
        ddq = rng.uniform(-100, 100, 2)
        M, Cdq = consistent_scara(q, dq)
        # Round-off: entries of M about 0.07 kg·m² through ~20 flops; C dq with |dq|² up to 800.
        tol = 16 * np.finfo(float).eps * 0.1
        np.testing.assert_allclose(robot.mass_matrix(q), M, rtol=0, atol=tol)
        np.testing.assert_allclose(robot.coriolis(q, dq), Cdq, rtol=0, atol=tol * (dq @ dq))
        # Vertical axes: gravity does no work on the SCARA.
        np.testing.assert_allclose(robot.gravity(q), 0.0, rtol=0, atol=tol * 9.81)
        np.testing.assert_allclose(robot.inverse_dynamics(q, dq, ddq), M @ ddq + Cdq, rtol=0,
                                   atol=tol * (dq @ dq + np.abs(ddq).sum()))


def planar3_gravity(q, g=9.81):
    """dV/dq of planar3.urdf (joints about -y, so link i's angle above +x is q1 + ... + qi)."""
    m1, m2, m3, l1, l2, c1, c2, c3 = 2.0, 1.5, 0.8, 0.40, 0.35, 0.2, 0.175, 0.125
    C1, C2, C3 = math.cos(q[0]), math.cos(q[0] + q[1]), math.cos(q[0] + q[1] + q[2])
    return g * np.array([m1 * c1 * C1 + m2 * (l1 * C1 + c2 * C2) + m3 * (l1 * C1 + l2 * C2 + c3 * C3),
                         m2 * c2 * C2 + m3 * (l2 * C2 + c3 * C3),
                         m3 * c3 * C3])


def test_gravity_is_the_torque_that_holds_the_planar_arm():
    robot = scaratune.Robot(robot_path("planar3.urdf"))
    assert robot.joint_names == ["shoulder", "elbow", "wrist"]
    assert robot.link_names == ["upper_link", "middle_link", "end_link"]
    assert robot.gravity_vector == [0.0, 0.0, -9.81]
    moon = scaratune.Robot(robot_path("planar3.urdf"), gravity_vector=[0, 0, -1.62])
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(-2.8, 2.8, 3)
        g = planar3_gravity(q)
        assert np.abs(g).max() > 0.5
        np.testing.assert_allclose(robot.gravity(q), g, rtol=0, atol=1e-13 * 15)
        np.testing.assert_allclose(robot.inverse_dynamics(q, np.zeros(3), np.zeros(3)), g, rtol=0, atol=1e-13 * 15)
        np.testing.assert_allclose(moon.gravity(q), planar3_gravity(q, 1.62), rtol=0, atol=1e-13 * 15)
        # coriolis has no gravity in it.
        np.testing.assert_allclose(robot.coriolis(q, np.zeros(3)), 0.0, rtol=0, atol=1e-15)


# ---- Orocos KDL (PyKDL), from the URDF text ----

def kdl_chain(path):
    """The KDL chain from the root to the one leaf of the URDF at path, as kdl_parser builds it."""
    kdl = pytest.importorskip("PyKDL")
    root = ET.parse(path).getroot()
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    links = {l.get("name"): l for l in root.findall("link")}
    parents = {j.find("parent").get("link") for j in root.findall("joint")}
    (tip,) = [name for name in links if name not in parents]
    path_joints = []
    link = tip
    while link in joints:
        path_joints.insert(0, joints[link])
        link = joints[link].find("parent").get("link")

    def floats(element, key, default):
        return [float(x) for x in element.get(key, default).split()] if element is not None else \
            [float(x) for x in default.split()]

    def frame(origin):
        xyz = floats(origin, "xyz", "0 0 0")
        rpy = floats(origin, "rpy", "0 0 0")
        return kdl.Frame(kdl.Rotation.RPY(*rpy), kdl.Vector(*xyz))

    def inertia(link_element):
        inertial = link_element.find("inertial")
        if inertial is None:
            return kdl.RigidBodyInertia()
        origin = inertial.find("origin")
        F = frame(origin)
        i = inertial.find("inertia")
        I = np.array([[float(i.get("ixx")), float(i.get("ixy")), float(i.get("ixz"))],
                      [float(i.get("ixy")), float(i.get("iyy")), float(i.get("iyz"))],
                      [float(i.get("ixz")), float(i.get("iyz")), float(i.get("izz"))]])
        R = np.array([[F.M[r, c] for c in range(3)] for r in range(3)])
        J = R @ I @ R.T  # the inertia about the COM in the link's axes
        return kdl.RigidBodyInertia(float(inertial.find("mass").get("value")), F.p,
                                    kdl.RotationalInertia(J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]))

    chain = kdl.Chain()
    for j in path_joints:
        F = frame(j.find("origin"))
        kind = j.get("type")
        if kind in ("revolute", "continuous", "prismatic"):
            axis = kdl.Vector(*floats(j.find("axis"), "xyz", "1 0 0"))
            joint_type = kdl.Joint.TransAxis if kind == "prismatic" else kdl.Joint.RotAxis
            joint = kdl.Joint(j.get("name"), F.p, F.M * axis, joint_type)
        else:
            joint = kdl.Joint(j.get("name"), kdl.Joint.Fixed)
        child = j.find("child").get("link")
        chain.addSegment(kdl.Segment(child, joint, F, inertia(links[child])))
    return kdl, chain


@pytest.mark.parametrize("name", SHIPPED)
def test_agrees_with_orocos_kdl(name):
    kdl, chain = kdl_chain(robot_path(name))
    robot = scaratune.Robot(robot_path(name))
    n = robot.dof
    assert chain.getNrOfJoints() == n
    dyn = kdl.ChainDynParam(chain, kdl.Vector(0, 0, -9.81))
    rng = np.random.default_rng(len(name))

    def jnt(values):
        a = kdl.JntArray(n)
        for i, v in enumerate(values):
            a[i] = v
        return a

    for _ in range(20):
        q, dq, ddq = rng.uniform(-math.pi, math.pi, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)
        M = kdl.JntSpaceInertiaMatrix(n)
        dyn.JntToMass(jnt(q), M)
        M = np.array([[M[r, c] for c in range(n)] for r in range(n)])
        C = kdl.JntArray(n)
        dyn.JntToCoriolis(jnt(q), jnt(dq), C)
        G = kdl.JntArray(n)
        dyn.JntToGravity(jnt(q), G)
        C = np.array([C[i] for i in range(n)])
        G = np.array([G[i] for i in range(n)])
        # 1e-10 relative to the largest entry of M (torques to the largest of the terms).
        scale = np.abs(M).max()
        np.testing.assert_allclose(robot.mass_matrix(q), M, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(robot.coriolis(q, dq), C, rtol=0, atol=1e-10 * (scale + np.abs(C).max()))
        np.testing.assert_allclose(robot.gravity(q), G, rtol=0, atol=1e-10 * (scale + np.abs(G).max()))
        tau = M @ ddq + C + G
        np.testing.assert_allclose(robot.inverse_dynamics(q, dq, ddq), tau, rtol=0,
                                   atol=1e-10 * (scale + np.abs(tau).max()))


# ---- errors ----

def test_bad_file_raises_value_error_naming_it(tmp_path):
    missing = str(tmp_path / "nope.urdf")
    with pytest.raises(scaratune.RobotError, match="nope.urdf") as e:
        scaratune.Robot(missing)
    assert isinstance(e.value, ValueError)
    assert e.value.file == missing
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r">\n  <link name="a">\n</robot>\n')
    with pytest.raises(ValueError, match="bad.urdf") as e:
        scaratune.Robot(bad)  # os.PathLike
    assert e.value.line > 0
    floating = tmp_path / "floating.urdf"
    floating.write_text('<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/>'
                        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
                        '<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(scaratune.RobotError, match="floating") as e:
        scaratune.Robot(str(floating))
    assert "j" in e.value.element
    with pytest.raises(scaratune.RobotError, match="no_such_link"):
        scaratune.Robot(robot_path("ur5_like.urdf"), tip="no_such_link")
    with pytest.raises(ValueError, match="gravity_vector"):
        scaratune.Robot(robot_path("ur5_like.urdf"), gravity_vector=[0, -9.81])


def test_wrong_length_raises_value_error_naming_the_argument():
    robot = scaratune.Robot(robot_path("ur5_like.urdf"))
    assert robot.dof == 6
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\).*shape \(5,\)"):
        robot.mass_matrix(np.zeros(5))
    with pytest.raises(ValueError, match=r"dq: expected shape \(6,\)"):
        robot.coriolis(np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match=r"ddq: expected shape \(6,\).*\(2, 3\)"):
        robot.inverse_dynamics(np.zeros(6), np.zeros(6), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"q\[2\] is not finite"):
        robot.gravity([0, 0, float("nan"), 0, 0, 0])


def test_sequences_in_float_arrays_out():
    robot = scaratune.Robot(robot_path("scara_flange.urdf"))
    M = robot.mass_matrix([0, 1])  # ints and a list
    assert isinstance(M, np.ndarray) and M.dtype == np.float64 and M.shape == (2, 2)
    np.testing.assert_array_equal(M, M.T)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    for v in (robot.coriolis((0.1, 0.2), (1, 2)), robot.gravity([0.3, 0.4]),
              robot.inverse_dynamics([0, 0], [0, 0], [1, 0])):
        assert isinstance(v, np.ndarray) and v.dtype == np.float64 and v.shape == (2,)
    assert "scara" in repr(robot) and "2 joints" in repr(robot)
    assert robot.file.endswith("scara_flange.urdf")


def test_load_study_of_a_robot_plant():
    """A study whose plant is a URDF robot with a payload loads, from a file (the URDF beside it)
    and from a dict (an absolute URDF path), and simulates; the payload slows the step."""
    path = os.path.join(SOURCE, "studies", "robots", "scara_flange_payload.json")
    study = scaratune.load_study(path)
    assert study.name == "scara_flange_payload" and study.controllers == ["hybrid"]
    with open(path) as f:
        doc = json.load(f)
    doc.pop("uncertainty")
    doc["simulation"]["duration"] = 0.1
    for block in ("plant", "controller_model"):
        doc[block]["robot"] = robot_path("scara_flange.urdf")
    heavy = scaratune.load_study(doc)
    doc["plant"].pop("payload")
    light = scaratune.load_study(doc)
    (run_heavy,), (run_light,) = heavy.simulate(), light.simulate()
    assert run_heavy["status"] == "ok" and run_light["status"] == "ok"
    iae = [r["metrics"]["joints"][0]["iae"] for r in (run_heavy, run_light)]
    assert iae[0] != iae[1]
