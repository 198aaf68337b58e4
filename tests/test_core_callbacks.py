"""Python parts inside the compiled loop: a user's IK controller, objective or UAV controller.

The compiled loop runs its own kinematics, plant and stop checks and calls back each part
it does not compile, with the GIL held only around the call. Whole runs are compared with
the Python loop within a tolerance (never bit for bit); the compiled SE(3) controller is
compared with its Python oracle one call at a time at random states.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import pinuam
from pinuam.control.base import IKController, Objective
from pinuam.control.linalg import SINGULAR_TOL
from pinuam.control.objectives import (
    CogOffset,
    JointLimitDistance,
    Manipulability,
    WeightedSum,
    step_kinematics,
)
from pinuam.control.se3 import GeometricController, SE3Gains
from pinuam.errors import JointLimitReached
from pinuam.sim import fast

pytestmark = pytest.mark.skipif(not fast.available(), reason=str(fast.unavailable_reason()))

FIELDS = ("W_p_B", "W_quat_B", "B_nu_B", "q", "qd", "W_p_EE", "B_p_G")


def assert_close_runs(a: pinuam.Result, b: pinuam.Result, rel: float = 1e-9) -> None:
    """Same stop and rows; every array within ``rel`` of its largest entry (at least 1)."""
    assert str(a.stop_reason) == str(b.stop_reason)
    assert a.n_steps == b.n_steps
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(1.0, float(np.max(np.abs(x))))
        assert float(np.max(np.abs(x - y))) <= rel * scale, name


class GramIK(IKController):
    """A user's minimum-norm IK (eq. 9) written in numpy: J^T (J J^T)^-1 b."""

    name = "gram-ik"

    def __init__(self) -> None:
        self.calls = 0
        self.ks: list[int] = []

    def joint_velocity(self, kin, B_v_task):
        self.calls += 1
        self.ks.append(kin.k)
        J = kin.B_J_task
        return J.T @ np.linalg.solve(J @ J.T, B_v_task)


@pytest.fixture(scope="module")
def uam4() -> pinuam.UAM:
    return pinuam.UAM.planar(4)


@pytest.fixture(scope="module")
def hextilt() -> pinuam.UAM:
    return pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")


def test_a_user_ik_controller_runs_in_the_compiled_loop(uam4) -> None:
    ctrl = GramIK()
    got = pinuam.simulate(uam4, "circle", ctrl, t_max=3.0, engine="compiled")
    assert got.meta.engine == "compiled" and got.stop_reason == "time_cap"
    # called once per step, with the step index, reading the state k-1
    assert ctrl.calls == got.n_steps and ctrl.ks == list(range(1, got.n_steps + 1))
    ref = pinuam.simulate(uam4, "circle", GramIK(), t_max=3.0, engine="python")
    assert_close_runs(ref, got)
    # it is the paper's pseudoinverse: the built-in gives the same run
    assert_close_runs(pinuam.simulate(uam4, "circle", "pseudoinverse", t_max=3.0), got)


def test_auto_takes_the_compiled_loop_for_user_parts(uam4) -> None:
    assert pinuam.simulate(uam4, "circle", GramIK(), t_max=0.1).meta.engine == "compiled"


class MidRange(Objective):
    """A user's objective: -sum (q - 0.3)^2, its gradient by hand."""

    name = "mid-range"

    def value(self, kin):
        return -float(np.sum((kin.q_arm - 0.3) ** 2))

    def gradient(self, kin):
        return -2.0 * (kin.q_arm - 0.3)


class MyJointLimits(JointLimitDistance):
    """A subclass of a compiled objective: it may change the gradient, so it is called back."""


@pytest.mark.parametrize("objective", [MidRange(), "joint-limits"], ids=["user", "subclass"])
def test_a_python_objective_under_the_compiled_null_space(uam4, objective) -> None:
    if objective == "joint-limits":
        objective = MyJointLimits(uam=uam4)
    kw = {"t_max": 3.0, "k0": 50.0, "objective": objective}
    ref = pinuam.simulate(uam4, "circle", "nullspace", engine="python", **kw)
    got = pinuam.simulate(uam4, "circle", "nullspace", engine="compiled", **kw)
    assert got.meta.engine == "compiled"
    assert_close_runs(ref, got)
    # the objective acts: the posture differs from the pseudoinverse's
    pinv = pinuam.simulate(uam4, "circle", "pseudoinverse", t_max=3.0)
    assert float(np.max(np.abs(pinv.q - got.q))) > 1e-3


@pytest.mark.parametrize("controller", ["pseudoinverse", "generalized-jacobian"])
def test_the_hextilt_on_the_full_plant_runs_compiled(hextilt, controller) -> None:
    kw = {"plant": "full", "t_max": 2.0}
    ref = pinuam.simulate(hextilt, "horizontal-line", controller, engine="python", **kw)
    got = pinuam.simulate(hextilt, "horizontal-line", controller, engine="compiled", **kw)
    assert got.meta.engine == "compiled"
    assert_close_runs(ref, got)
    for name in ("rotor_thrust", "joint_torque"):
        x, y = ref.extras[name], got.extras[name]
        assert float(np.max(np.abs(x - y))) <= 1e-9 * max(1.0, float(np.max(np.abs(x))))


class StopsAtStep(GramIK):
    def __init__(self, k_stop: int) -> None:
        super().__init__()
        self.k_stop = k_stop

    def joint_velocity(self, kin, B_v_task):
        if kin.k == self.k_stop:
            raise JointLimitReached("the user's limit")
        return super().joint_velocity(kin, B_v_task)


def test_a_stop_raised_by_a_python_part_is_the_runs_stop_reason(uam4) -> None:
    runs = [
        pinuam.simulate(uam4, "circle", StopsAtStep(40), engine=e) for e in ("python", "compiled")
    ]
    for r in runs:
        assert r.stop_reason == "joint_limit" and r.n_steps == 39
    assert_close_runs(*runs)


class Broken(GramIK):
    def joint_velocity(self, kin, B_v_task):
        if kin.k == 5:
            raise ZeroDivisionError("a bug in the user's controller")
        return super().joint_velocity(kin, B_v_task)


def test_another_error_in_a_python_part_reaches_the_caller(uam4) -> None:
    with pytest.raises(ZeroDivisionError, match="a bug in the user's controller"):
        pinuam.simulate(uam4, "circle", Broken(), engine="compiled")


class WrongSize(IKController):
    name = "wrong-size"

    def joint_velocity(self, kin, B_v_task):
        return np.zeros(kin.uam.n_dof + 1)


def test_a_wrong_sized_answer_is_one_line(uam4) -> None:
    with pytest.raises(ValueError, match="one rate per joint"):
        pinuam.simulate(uam4, "circle", WrongSize(), engine="compiled")


class Writer(IKController):
    name = "writer"

    def joint_velocity(self, kin, B_v_task):
        kin.B_J_full[0, 6] = 1.0  # the record is read-only: the loop owns these buffers
        return np.zeros(kin.uam.n_dof)


def test_the_kinematics_handed_to_python_are_read_only(uam4) -> None:
    with pytest.raises(ValueError, match="read-only"):
        pinuam.simulate(uam4, "circle", Writer(), engine="compiled")


class OwnHover(GeometricController):
    """A user's UAV controller (a subclass: the loop calls it back, it is not compiled)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.calls = 0

    def command(self, q, v_l, R_l, dt):
        self.calls += 1
        return super().command(q, v_l, R_l, dt)


def test_a_python_uav_controller_is_called_back(hextilt) -> None:
    from pinuam.sim.full_plant import FullPlant

    kw = {"plant": "full", "t_max": 0.5}
    ref = pinuam.simulate(hextilt, "horizontal-line", "pseudoinverse", engine="python", **kw)
    q = hextilt.configuration(np.array(ref.meta.q0))
    own = FullPlant().uav_controller(hextilt, q, planar=False, trim=True)
    assert type(own) is GeometricController
    mine = OwnHover(own.mass, own.g, own.J, own.W_p_ref, gains=own.gains, B_tau_trim=own.tau_trim)
    got = pinuam.simulate(hextilt, "horizontal-line", "pseudoinverse", uav=mine, **kw)
    assert got.meta.engine == "compiled" and mine.calls == got.n_steps
    assert_close_runs(ref, got)


unit = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    p=st.lists(unit, min_size=3, max_size=3),
    nu=st.lists(unit, min_size=6, max_size=6),
    rv=st.lists(unit, min_size=3, max_size=3),
    yaw=st.floats(-3.0, 3.0),
)
def test_the_compiled_se3_controller_against_its_python_oracle(p, nu, rv, yaw) -> None:
    """Lee et al. 2010, one call at a time at random states, to 1e-12 relative."""
    import pinocchio as pin

    J = np.array([[0.3, 0.01, 0.0], [0.01, 0.35, 0.02], [0.0, 0.02, 0.5]])
    gains = SE3Gains.from_bandwidth(4.0, np.diag(J))
    ctrl = GeometricController(
        4.0, 9.81, J, np.array([0.1, -0.2, 1.0]), yaw, gains, (0.01, -0.02, 0.0)
    )
    R = pin.exp3(np.array(rv))
    q = np.concatenate([p, [0, 0, 0, 1.0]])
    v = np.array(nu)
    ref = np.array(ctrl.command(q, v.tolist(), R.tolist(), 2e-3))
    g = ctrl.gains
    got = fast._fastloop.geometric_command(
        *(np.array(x, dtype=float) for x in (g.k_x, g.k_v, g.k_R, g.k_Omega)),
        ctrl.mass, ctrl.g, ctrl.J, ctrl.W_p_ref, ctrl.b1d, np.array(ctrl.tau_trim), q, v, R,
    )  # fmt: skip
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))


@pytest.mark.parametrize("drift", ["control", "momentum"])
@pytest.mark.parametrize("second_order", [True, False])
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_the_compiled_generalized_jacobian_against_its_python_oracle(
    hextilt, drift, second_order, data
) -> None:
    """GeneralizedJacobian.task (J*, v*) one call at a time at random states, to 1e-12."""
    import pinocchio as pin

    from pinuam.control.generalized import GeneralizedJacobian
    from pinuam.kinematics import BodyKinematics

    ctrl = GeneralizedJacobian(drift=drift, second_order=second_order)
    dt = 5e-4
    loop = fast.compiled_loop(hextilt, (0, 1, 2), ctrl, pinuam.Eq17Variant.FULL, 0.0, dt)
    n = hextilt.n_dof
    draw = lambda k: np.array(data.draw(st.lists(unit, min_size=k, max_size=k)))  # noqa: E731
    q_arm, qd, nu, f, b = draw(n), draw(n), draw(6), draw(6), draw(3)
    R = pin.exp3(draw(3))
    body = BodyKinematics(hextilt, (0, 1, 2))
    kin = body.at(q_arm, W_R_B=R, W_p_B=draw(3), B_nu_B=nu, qd=qd, dt=dt)
    kin.B_f_ctrl = 10.0 * f + np.array([0, 0, hextilt.m_total * 9.81, 0, 0, 0])
    ctrl.reset(kin)
    J_ref, v_ref = ctrl.task(kin, b)
    J, v = loop.generalized(kin.q, kin.v, kin.B_f_ctrl, b)
    scale = max(1.0, float(np.max(np.abs(J_ref))))
    np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(
        v, v_ref, rtol=0, atol=1e-12 * max(1.0, float(np.max(np.abs(v_ref))))
    )


@pytest.mark.parametrize("robot", ["hextilt_flying_arm_5", "borinot_flying_arm_2"])
@settings(max_examples=80, deadline=None)
@given(data=st.data())
def test_the_compiled_allocation_against_its_python_oracle(robot, data) -> None:
    """Allocator.allocate at random (often saturating) wrenches, to 1e-9 of the thrust range.

    The hextilt's tilted rotors make any wrench; the Borinot's flat ones four of six.
    """
    from pinuam.actuation.allocation import Allocator
    from pinuam.actuation.rotors import for_robot

    alloc = Allocator(for_robot(robot))
    r = alloc.A.shape[1]
    lb, ub = (np.broadcast_to(b, (r,)).astype(float) for b in (alloc.lb, alloc.ub))
    hover = float(np.sum(ub)) / 2.0
    f = np.array(data.draw(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6)))
    scale = np.array([0.3 * hover, 0.3 * hover, hover, 0.05 * hover, 0.05 * hover, 0.02 * hover])
    w = f * scale + np.array([0.0, 0.0, hover, 0.0, 0.0, 0.0])
    ref = alloc.allocate(w)
    T, saturated = fast._fastloop.allocate(alloc.A, np.diag(alloc.W), lb, ub, w)
    assert saturated == ref.saturated
    tol = 1e-9 * float(np.max(ub - lb))
    assert np.all(T >= lb - tol) and np.all(T <= ub + tol)
    if alloc.rank == r:  # a unique optimum: the same thrusts
        np.testing.assert_allclose(T, ref.thrust, rtol=0, atol=tol)
    else:  # thrusts in the null space of A are free: the same wrench, the same optimum
        wrench = alloc.A @ T
        np.testing.assert_allclose(wrench, ref.wrench, rtol=0, atol=tol * np.abs(alloc.A).max())
        cost = lambda x: float(np.linalg.norm(alloc.W @ (alloc.A @ x - w)))  # noqa: E731
        assert cost(T) == pytest.approx(cost(ref.thrust), rel=1e-9, abs=tol)


def _objectives(uam: pinuam.UAM) -> dict[str, Objective]:
    """The objectives the compiled loop computes (fast.compiled_objective), a sum included."""
    return {
        "joint-limits": JointLimitDistance(uam=uam),
        "manipulability": Manipulability(),
        "sum": WeightedSum(
            [
                (1.0, CogOffset(axes=(0, 1))),
                (0.003, JointLimitDistance(uam=uam)),
                (
                    0.5,
                    WeightedSum(
                        [(2.0, Manipulability()), (1.0, CogOffset(gradient="finite-difference"))]
                    ),
                ),
            ]
        ),
    }


@pytest.mark.parametrize("robot", ["planar", "hextilt"])
@pytest.mark.parametrize("name", ["joint-limits", "manipulability", "sum"])
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_the_compiled_objectives_against_their_python_oracles(
    uam4, hextilt, robot, name, data
) -> None:
    """dw/dq of JointLimitDistance, Manipulability and a WeightedSum, compiled and in Python,
    one call at a time at random joint angles, to 1e-12 of the gradient's largest entry."""
    from pinuam.control.ik import NullSpace

    uam, rows = (uam4, (0, 2)) if robot == "planar" else (hextilt, (0, 1, 2))
    obj = _objectives(uam)[name]
    assert fast.compiled_objective(obj, uam.n_dof) is not None
    ctrl = NullSpace(objective=obj, k0=1.0)
    loop = fast.compiled_loop(uam, rows, ctrl, pinuam.Eq17Variant.FULL, 0.0, 2e-3)
    n = uam.n_dof
    q_arm = np.array(data.draw(st.lists(st.floats(-1.5, 1.5), min_size=n, max_size=n)))
    kin = step_kinematics(uam, q_arm, task_axes=rows)
    A = kin.B_J_task @ kin.B_J_task.T
    # a singular task (the IK stops there): w = sqrt(max(det A, 0)) of a det at its last bits
    assume(np.linalg.det(A) > SINGULAR_TOL * (np.trace(A) / len(rows)) ** len(rows))
    obj.reset(kin)
    ref = obj.gradient(kin)
    got = loop.objective_gradient(uam.configuration(q_arm))
    assert got.shape == ref.shape == (n,)
    scale = max(1e-300, float(np.max(np.abs(ref))))
    # eq. 15's forward differences (in the sum) divide last bits by epsilon = 1e-6, and the
    # manipulability's (J J^T)^-1 J multiplies them by the condition number of J J^T
    # (about 6e6 at the hextilt's q = (0, 0, 0, 1, 0))
    cond = float(np.linalg.cond(A))
    tol = {"joint-limits": 1e-12, "manipulability": max(1e-12, 1e-15 * cond)}.get(
        name, max(1e-9, 1e-15 * cond)
    )
    np.testing.assert_allclose(got, ref, rtol=0, atol=tol * scale)


@pytest.mark.parametrize("name", ["joint-limits", "manipulability", "sum"])
def test_a_null_space_run_with_a_compiled_objective_calls_nothing_back(uam4, name) -> None:
    """The run stays in C++ (the Python gradient is never called) and equals the Python loop."""
    obj = _objectives(uam4)[name]
    kw = {"t_max": 2.0, "k0": 20.0, "objective": obj}
    ref = pinuam.simulate(uam4, "circle", "nullspace", engine="python", **kw)
    calls = {"n": 0}
    gradient = type(obj).gradient

    def counted(self, kin):
        calls["n"] += 1
        return gradient(self, kin)

    try:
        type(obj).gradient = counted  # type: ignore[method-assign]
        got = pinuam.simulate(uam4, "circle", "nullspace", engine="compiled", **kw)
    finally:
        type(obj).gradient = gradient  # type: ignore[method-assign]
    assert got.meta.engine == "compiled" and calls["n"] == 0
    assert_close_runs(ref, got, rel=1e-8 if name == "sum" else 1e-10)
    pinv = pinuam.simulate(uam4, "circle", "pseudoinverse", t_max=2.0)
    assert float(np.max(np.abs(pinv.q - got.q))) > 1e-4  # the objective acts
