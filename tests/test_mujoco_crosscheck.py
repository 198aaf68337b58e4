"""An independent engine for the dynamics: MuJoCo against Pinocchio, same URDF text.

MuJoCo parses the very URDF text each UAM keeps (visuals and collisions stripped,
static links kept as bodies: ``fusestatic="false"``) and gets a free joint on the
root body. Its conventions differ from Pinocchio's:

* qpos quaternion ``w x y z`` (Pinocchio ``x y z w``);
* free-joint qvel ``[W_v (world), B_omega (local)]`` (Pinocchio ``[B_v, B_omega]``, both
  local): ``v_mj = T v_pin`` with ``T = blkdiag(R, I_3, I_n)``;
* hence ``M_pin = T^T M_mj T``, ``nle_pin = T^T (bias_mj + M_mj Tdot v)`` with
  ``Tdot v = [R (omega x v_B), 0]``, ``tau_pin = T^T tau_mj`` and
  ``qacc_mj = T a_pin + Tdot v``;
* ``xfrc_applied`` is a force and torque in WORLD at the body's CoM, Pinocchio's
  ``fext`` a wrench in each joint's LOCAL frame about its origin.

Joint limits, damping and springs (which MuJoCo imports from the URDF but the paper's
rigid-body plant does not model) are switched off in MuJoCo.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam.dynamics import base_acceleration, partition

mujoco = pytest.importorskip("mujoco")

N_STATES = 6
MODELS = ("planar-3", "planar-4", "hextilt_flying_arm_5", "iris+so101")
_MJ_COMPILER = (
    '<mujoco><compiler discardvisual="true" fusestatic="false" balanceinertia="false" '
    'boundmass="0" boundinertia="0"/></mujoco>'
)


def _load(name: str) -> pinuam.UAM:
    if name.startswith("planar-"):
        return pinuam.UAM.planar(int(name[-1]))
    if name == "iris+so101":
        return pinuam.UAM.compose("iris", "so101", ((0.0, 0.0, -0.1), (math.pi, 0.0, 0.0)))
    return pinuam.UAM.from_example_robot_data(name)


def _mj_model(uam: pinuam.UAM):
    """The UAM's URDF text in MuJoCo, free joint on the root body, no passive forces."""
    text = re.sub(
        r"<(visual|collision)\b[^>]*/>|<(visual|collision)\b.*?</\2>", "", uam.urdf_text, flags=re.S
    )
    text = re.sub(r"(<robot\b[^>]*>)", r"\1" + _MJ_COMPILER, text, count=1)
    spec = mujoco.MjSpec.from_string(text)
    spec.worldbody.first_body().add_freejoint()
    m = spec.compile()
    m.opt.gravity[:] = uam.model.gravity.linear
    # passive forces: DAMPER and SPRING since MuJoCo 3.3, PASSIVE before
    for flag in ("mjDSBL_CONSTRAINT", "mjDSBL_DAMPER", "mjDSBL_SPRING", "mjDSBL_PASSIVE"):
        if hasattr(mujoco.mjtDisableBit, flag):
            m.opt.disableflags |= int(getattr(mujoco.mjtDisableBit, flag))
    return m


class Pair:
    """A UAM, its MuJoCo model, and the index maps between the two."""

    def __init__(self, name: str) -> None:
        self.uam = _load(name)
        self.m = _mj_model(self.uam)
        self.d = mujoco.MjData(self.m)
        model = self.uam.model
        assert self.m.nv == model.nv and self.m.nq == model.nq
        # arm joints by name: Pinocchio v index -> MuJoCo dof address, q likewise
        self.v_mj = np.arange(model.nv)
        self.q_mj = np.arange(model.nq)
        for j in self.uam.arm_joint_ids:
            jm = self.m.joint(model.names[j])
            self.v_mj[model.joints[j].idx_v] = jm.dofadr[0]
            self.q_mj[model.joints[j].idx_q] = jm.qposadr[0]
        self.base_body = self.m.body(self.uam.base_link).id

    def state(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A random Pinocchio state: any pose, arm angles in [-pi, pi], O(1) rates."""
        model = self.uam.model
        quat = rng.normal(size=4)
        q = np.concatenate([rng.normal(size=3), quat / np.linalg.norm(quat)])
        q = np.concatenate([q, rng.uniform(-np.pi, np.pi, size=model.nq - 7)])
        return q, rng.normal(size=model.nv)

    def set(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Load ``(q, v)`` into MuJoCo; return ``T`` and ``Tdot v``."""
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        T = np.eye(len(v))
        T[:3, :3] = R
        Tdv = np.zeros(len(v))
        Tdv[:3] = R @ np.cross(v[3:6], v[:3])
        self.d.qpos[:7] = np.concatenate([q[:3], [q[6]], q[3:6]])  # quaternion xyzw -> wxyz
        self.d.qpos[self.q_mj[7:]] = q[7:]
        self.d.qvel[self.v_mj] = T @ v
        self.d.qfrc_applied[:] = 0.0
        self.d.xfrc_applied[:] = 0.0
        return T, Tdv

    def to_pin(self, x: np.ndarray) -> np.ndarray:
        """A MuJoCo dof vector in Pinocchio's dof order."""
        return np.asarray(x)[self.v_mj]

    def mass_matrix(self) -> np.ndarray:
        """MuJoCo's dense mass matrix in Pinocchio's dof order (after mj_forward)."""
        M = np.zeros((self.m.nv, self.m.nv))
        if hasattr(self.d, "qM"):  # MuJoCo 3: mj_fullM(m, dst, qM)
            mujoco.mj_fullM(self.m, M, self.d.qM)
        else:  # MuJoCo 4: mj_fullM(m, d, dst)
            mujoco.mj_fullM(self.m, self.d, M)
        return M[np.ix_(self.v_mj, self.v_mj)]


@pytest.fixture(scope="module", params=MODELS)
def pair(request) -> Pair:
    return Pair(request.param)


def test_inertias_transfer_exactly(pair):
    """Masses and spatial inertias, grouped by rigid (welded) body, agree at a random pose."""
    model, data, m, d = pair.uam.model, pair.uam.data, pair.m, pair.d
    assert m.body_mass.sum() == pytest.approx(sum(i.mass for i in model.inertias), rel=1e-15)
    q, v = pair.state(np.random.default_rng(5))
    pair.set(q, v)
    mujoco.mj_kinematics(m, d)
    pin.forwardKinematics(model, data, q)
    welded = [pin.Inertia.Zero() for _ in range(m.nbody)]
    for b in range(1, m.nbody):  # each body's inertia in WORLD, about the world origin
        principal = pin.Inertia(m.body_mass[b], np.zeros(3), np.diag(m.body_inertia[b]))
        pose = pin.SE3(d.ximat[b].reshape(3, 3), d.xipos[b].copy())
        welded[m.body_weldid[b]] += pose.act(principal)
    for j in range(1, model.njoints):
        bid = pair.base_body if j == 1 else m.jnt_bodyid[m.joint(model.names[j]).id]
        expected = data.oMi[j].act(model.inertias[j])
        assert welded[bid].mass == pytest.approx(expected.mass, rel=1e-14)
        np.testing.assert_allclose(welded[bid].matrix(), expected.matrix(), rtol=0, atol=1e-13)


def test_mass_matrix_and_bias_match_partition(pair):
    """H_b, H_bm, H_m, c_b + g_b and g_b of eq. 7 against mj_fullM and qfrc_bias."""
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(N_STATES):
        q, v = pair.state(rng)
        T, Tdv = pair.set(q, v)
        mujoco.mj_forward(pair.m, pair.d)
        M_mj = pair.mass_matrix()
        M = T.T @ M_mj @ T
        nle = T.T @ (pair.to_pin(pair.d.qfrc_bias) + M_mj @ Tdv)
        P = partition(pair.uam, q, v)
        pair.set(q, np.zeros_like(v))
        mujoco.mj_forward(pair.m, pair.d)
        g = T.T @ pair.to_pin(pair.d.qfrc_bias)
        errs = [
            np.abs(P.H_b - M[:6, :6]).max(),
            np.abs(P.H_bm - M[:6, 6:]).max(),
            np.abs(P.H_m - M[6:, 6:]).max(),
            np.abs(P.c_b + P.g_b - nle[:6]).max(),
            np.abs(P.g_b - g[:6]).max(),
        ]
        worst = max(worst, *errs)
    assert worst < 1e-12, worst


def test_base_acceleration_matches_mujoco_forward(pair):
    """Eq. 16 (base rows) given MuJoCo's joint accelerations returns MuJoCo's base ones."""
    rng = np.random.default_rng(11)
    for _ in range(N_STATES):
        q, v = pair.state(rng)
        T, Tdv = pair.set(q, v)
        tau = rng.normal(size=len(v))  # [B_f_ctrl at the base origin in B, arm torques]
        tau_mj = np.linalg.solve(T.T, tau)
        pair.d.qfrc_applied[pair.v_mj] = tau_mj
        mujoco.mj_forward(pair.m, pair.d)
        a = np.linalg.solve(T, pair.to_pin(pair.d.qacc) - Tdv)
        B_a = base_acceleration(pair.uam, q, v, a[6:], tau[:6])
        np.testing.assert_allclose(B_a, a[:6], rtol=0, atol=1e-10 * np.abs(a).max())


def _rotor_wrench(pair: Pair, rng: np.random.Generator) -> np.ndarray:
    """A wrench at the base origin in B from random rotor thrusts."""
    from pinuam.actuation import rotors

    name = pair.uam.source.removeprefix("example-robot-data:")
    rs = rotors.for_robot(name) if name in rotors.ROBOT_ROTORS else rotors.paper_default()
    thrusts = rng.uniform(rs.thrust_min, rs.thrust_max)
    return rs.allocation_matrix() @ thrusts


def test_aba_with_external_wrench_matches_mujoco(pair):
    """pin.aba with a base wrench in fext and arm torques equals MuJoCo's qacc."""
    model, data = pair.uam.model, pair.uam.data
    rng = np.random.default_rng(13)
    worst = 0.0
    for _ in range(N_STATES):
        q, v = pair.state(rng)
        T, Tdv = pair.set(q, v)
        w = _rotor_wrench(pair, rng)
        tau = np.zeros(model.nv)
        tau[6:] = rng.normal(size=model.nv - 6)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[1] = pin.Force(w[:3], w[3:])
        a = pin.aba(model, data, q, v, tau, fext).copy()
        # MuJoCo: the same wrench, in WORLD, moved to the base body's CoM
        mujoco.mj_kinematics(pair.m, pair.d)
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        f_W, n_W = R @ w[:3], R @ w[3:]
        lever = pair.d.xipos[pair.base_body] - pair.d.xpos[pair.base_body]
        pair.d.xfrc_applied[pair.base_body] = np.concatenate([f_W, n_W - np.cross(lever, f_W)])
        pair.d.qfrc_applied[pair.v_mj[6:]] = tau[6:]
        mujoco.mj_forward(pair.m, pair.d)
        qacc = pair.to_pin(pair.d.qacc)
        expected = T @ a + Tdv
        worst = max(worst, np.linalg.norm(expected - qacc) / np.linalg.norm(qacc))
    assert worst < 1e-9, worst
