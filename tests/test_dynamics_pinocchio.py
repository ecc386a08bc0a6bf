"""Independent check of the rigid-body dynamics against Pinocchio.

The URDF exported by quadgait is loaded into Pinocchio with a free-flyer root. Pinocchio's
free-flyer conventions (``joint-free-flyer.hpp``): ``q = [translation of the base in the world
(3), quaternion world_R_base as (x, y, z, w), joints]``; ``v = [base linear velocity in the
base frame (3), base angular velocity in the base frame (3), joint rates]`` ("following
Featherstone's convention, all tangent vectors are body rather than spatial vectors"); ``aba``
returns ``dv/dt`` in that layout (LOCAL convention, the default); ``tau`` for the root is the
base wrench in the base frame (force, then moment). These are exactly quadgait's layouts, so
the arrays are compared entry by entry with no conversion. Gravity: Pinocchio's default
``model.gravity`` is (0, 0, -9.81) m/s², quadgait's is 9.81 m/s² along -z (checked below).
"""

import numpy as np
import pinocchio as pin
import pytest

import quadgait_env as qe

N_STATES = 120
RTOL = 1e-8


@pytest.fixture(scope="module")
def model():
    return pin.buildModelFromXML(qe.robot_urdf(), pin.JointModelFreeFlyer())


@pytest.fixture(scope="module")
def states(model):
    """Random states: base anywhere (any orientation, quaternion given unnormalised to
    quadgait), joints uniform within their limits, velocities and joint torques random."""
    rng = np.random.default_rng(20240607)
    lower = model.lowerPositionLimit[7:]
    upper = model.upperPositionLimit[7:]
    out = []
    for _ in range(N_STATES):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q = np.concatenate([rng.uniform(-3.0, 3.0, 3), quat, rng.uniform(lower, upper)])
        q_qe = q.copy()
        q_qe[3:7] *= rng.uniform(0.5, 2.0)  # quadgait normalises; Pinocchio needs a unit one
        v = np.concatenate([rng.normal(0.0, 1.0, 6), rng.normal(0.0, 3.0, 16)])
        tau = np.concatenate([np.zeros(6), rng.normal(0.0, 80.0, 16)])
        out.append((q, q_qe, v, tau))
    return out


def rel_err(x, ref):
    return np.linalg.norm(x - ref) / max(np.linalg.norm(ref), 1.0)


def test_model_structure(model):
    assert model.nq == 23 and model.nv == 22
    assert list(model.names)[:2] == ["universe", "root_joint"]
    assert list(model.names)[2:] == list(qe.JOINT_NAMES)
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    assert pin.computeTotalMass(model) == pytest.approx(100.0, rel=1e-12)
    np.testing.assert_array_equal(model.gravity.linear, [0.0, 0.0, -9.81])
    np.testing.assert_array_equal(model.gravity.angular, [0.0, 0.0, 0.0])


def test_model_matches_table_3_1(model):
    """Masses and link lengths of Table 3.1, read from Pinocchio's model of the URDF (so a
    wrong URDF cannot pass the dynamics comparison by also being wrong in Rust)."""
    masses = {name: model.inertias[j].mass for j, name in enumerate(model.names)}
    assert masses["root_joint"] == pytest.approx(50.0)
    for leg in qe.LEG_NAMES:
        assert masses[f"{leg}_hip1"] == 0.0  # the hip link between hip1 and hip2 is massless
        assert masses[f"{leg}_hip2"] == pytest.approx(4.8)  # thigh
        assert masses[f"{leg}_knee"] == pytest.approx(3.85)  # shank
        assert masses[f"{leg}_ankle"] == pytest.approx(3.85)  # foot (ankle link)
    data = model.createData()
    q0 = pin.neutral(model)
    pin.forwardKinematics(model, data, q0)
    pos = {name: data.oMi[j].translation for j, name in enumerate(model.names)}
    for leg, (sx, sy) in zip(qe.LEG_NAMES, [(1, 1), (1, -1), (-1, 1), (-1, -1)], strict=True):
        np.testing.assert_allclose(pos[f"{leg}_hip1"], [0.6 * sx, 0.3 * sy, 0.0], atol=1e-15)
        np.testing.assert_allclose(pos[f"{leg}_hip2"], pos[f"{leg}_hip1"], atol=1e-15)
        np.testing.assert_allclose(pos[f"{leg}_knee"] - pos[f"{leg}_hip2"], [0, 0, -0.28])
        np.testing.assert_allclose(pos[f"{leg}_ankle"] - pos[f"{leg}_knee"], [0, 0, -0.27])
    for name in qe.JOINT_NAMES:  # hip1 abducts about x; hip2, knee and ankle pitch about y
        expected = "JointModelRX" if name.endswith("_hip1") else "JointModelRY"
        assert model.joints[model.getJointId(name)].shortname() == expected, name


def test_forward_dynamics_matches_aba(model, states):
    data = model.createData()
    for q, q_qe, v, tau in states:
        ref = pin.aba(model, data, q, v, tau)
        err = rel_err(qe.forward_dynamics(q_qe, v, tau), ref)
        assert err <= RTOL, (err, q, v, tau)


def test_forward_dynamics_matches_aba_at_rest(model, states):
    """v = 0 isolates gravity and the joint torques (no velocity-product terms)."""
    data = model.createData()
    for q, q_qe, _, tau in states[:20]:
        v = np.zeros(22)
        for t in (tau, np.zeros(22)):
            ref = pin.aba(model, data, q, v, t)
            assert rel_err(qe.forward_dynamics(q_qe, v, t), ref) <= RTOL


def test_mass_matrix_matches_crba(model, states):
    data = model.createData()
    for q, q_qe, _, _ in states:
        m = pin.crba(model, data, q)  # only the upper triangle is filled in
        m = np.triu(m) + np.triu(m, 1).T
        h = qe.mass_matrix(q_qe)
        assert h.shape == (22, 22)
        assert rel_err(h, m) <= RTOL
        assert np.abs(h - h.T).max() <= 1e-12 * np.abs(h).max()


def test_bias_forces_match_rnea(model, states):
    data = model.createData()
    for q, q_qe, v, _ in states:
        ref = pin.rnea(model, data, q, v, np.zeros(22))
        assert rel_err(qe.bias_forces(q_qe, v), ref) <= RTOL
        nle = pin.nonLinearEffects(model, data, q, v)
        assert rel_err(qe.bias_forces(q_qe, v), nle) <= RTOL


def test_equation_of_motion_is_consistent(states):
    """H(q) dv/dt + b(q, v) = tau within quadgait itself (ABA vs RNEA/mass matrix)."""
    for _, q_qe, v, tau in states[:30]:
        a = qe.forward_dynamics(q_qe, v, tau)
        lhs = qe.mass_matrix(q_qe) @ a + qe.bias_forces(q_qe, v)
        assert rel_err(lhs, tau) <= RTOL
