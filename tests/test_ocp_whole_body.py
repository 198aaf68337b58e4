"""The whole-body problem on Crocoddyl's multibody models (issue 21 items 2, 5)."""

import math

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("crocoddyl")

import crocoddyl  # noqa: E402
from fd import numeric_jacobian  # noqa: E402

import pinuam  # noqa: E402
from pinuam.actuation.rotors import default_rotors  # noqa: E402
from pinuam.errors import ParameterError  # noqa: E402
from pinuam.ocp import (  # noqa: E402
    WholeBodyOCP,
    WholeBodySettings,
    WholeBodyWeights,
    planar_state,
    thrusters,
    whole_body_optimum,
)
from pinuam.ocp.whole_body import hover_control  # noqa: E402

ROBOTS = ("hextilt_flying_arm_5", "borinot_flying_arm_2")


def _uam(name):
    if name.startswith("planar"):
        return pinuam.UAM.planar(int(name[-1]))
    return pinuam.UAM.from_example_robot_data(name)


@pytest.fixture(scope="module")
def planar():
    return pinuam.UAM.planar(4)


@pytest.mark.parametrize("name", ("planar4", *ROBOTS))
def test_thrusters_make_the_allocation_wrench_and_pass_the_arm_torques(name):
    """Crocoddyl's thrusters (CW = spin +1) reproduce A T; the joint torques pass through."""
    uam = _uam(name)
    rs = default_rotors(uam)
    state = crocoddyl.StateMultibody(uam.model)
    act = crocoddyl.ActuationModelFloatingBaseThrusters(state, thrusters(rs))
    assert act.nu == len(rs) + uam.n_dof
    data = act.createData()
    rng = np.random.default_rng(0)
    u = rng.uniform(0.5, 3.0, act.nu)
    act.calc(data, state.rand(), u)
    np.testing.assert_allclose(data.tau[:6], rs.allocation_matrix() @ u[: len(rs)], atol=1e-12)
    np.testing.assert_allclose(data.tau[6:], u[len(rs) :], atol=0)
    np.testing.assert_allclose(act.u_lb[: len(rs)], rs.thrust_min)
    np.testing.assert_allclose(act.u_ub[: len(rs)], rs.thrust_max)


def test_crocoddyl_thruster_types_have_the_documented_sign():
    """CW adds +ctorque about the thrust axis, CCW -ctorque (what thrusters() relies on)."""
    uam = pinuam.UAM.planar(3)
    state = crocoddyl.StateMultibody(uam.model)
    for kind, sign in ((crocoddyl.ThrusterType.CW, 1.0), (crocoddyl.ThrusterType.CCW, -1.0)):
        th = crocoddyl.Thruster(pin.SE3.Identity(), 0.1, kind)
        act = crocoddyl.ActuationModelFloatingBaseThrusters(state, [th])
        data = act.createData()
        u = np.zeros(act.nu)
        u[0] = 2.0
        act.calc(data, state.zero(), u)
        np.testing.assert_allclose(data.tau[:6], [0, 0, 2.0, 0, 0, sign * 0.2], atol=1e-15)


def test_whole_body_matches_the_custom_model_oracle(planar):
    """Both models solve the same planar problem: their optimal costs agree.

    The oracle (tests/wb_oracle.py, the pre-issue-21 model) groups the quad X's rotors in
    pairs, so a group thrust carries two rotors' control weight. The two problems have
    the same dynamics (ABA, semi-implicit Euler) and the same costs at in-plane states;
    the Crocoddyl solution stays in the plane (by symmetry) so the optimum is the same
    point. Both are solved to th_stop = 1e-10; what is left is the solvers' convergence
    (measured 3e-12 relative), so 1e-7 leaves margin without hiding a modelling error
    (a changed weight or a missed term moves the cost by > 1e-3).
    """
    import wb_oracle

    w = WholeBodyWeights()
    s = WholeBodySettings(max_iter=100, threshold=1e-10)
    run = whole_body_optimum(planar, "horizontal-line", t_max=0.6, weights=w, settings=s)
    assert run.converged
    plant = wb_oracle.WholeBodyPlant(planar, run.rotors)
    nq = planar.model.nq
    y0 = planar_state(run.xs[0, :nq], run.xs[0, nq:])[:-2]
    g = plant.P.shape[1]
    w_u = np.concatenate([np.full(g, 2 * w.control), np.full(planar.n_dof, w.torque)])
    P = run.result.W_p_EE_des[:, [0, 2]]
    problem = wb_oracle.oracle_problem(plant, P, y0, w, s.knot_dt, w_u=w_u)
    us0 = [plant.u_hover.copy() for _ in range(len(P) - 1)]
    xs0 = list(problem.rollout(us0))
    solver = crocoddyl.SolverBoxFDDP(problem)
    solver.th_stop = 1e-10
    assert solver.solve(xs0, us0, 100, True)
    assert abs(solver.cost - run.cost) <= 1e-7 * run.cost
    # the same controls: the pairs' thrusts and the joint torques
    pairs = plant.P.argmax(axis=0)  # one rotor of each group
    np.testing.assert_allclose(np.array(solver.us)[:, :g], run.us[:, pairs], atol=1e-4)
    # in the plane: no side force, roll or yaw torque
    np.testing.assert_allclose(run.result.U[:, [1, 3]], 0.0, atol=1e-9)


def _knot_derivatives_match_finite_differences(uam, weights, integrator):
    """A running knot's Fx, Fu, Lx, Lu (Crocoddyl, analytic) against central differences."""
    rs = default_rotors(uam)
    q_arm = pinuam.sim.setup.initial_posture(uam, None, uam.is_planar, (0, 1, 2))
    x0 = np.concatenate([uam.configuration(q_arm), np.zeros(uam.model.nv)])
    ocp = WholeBodyOCP(uam, rs, x0, weights, 0.02, 2, integrator)
    p = ocp.W_M_EE0.translation + [0.03, -0.02, 0.01]
    R = pin.exp3(np.array([0.1, -0.2, 0.3])) @ ocp.W_M_EE0.rotation
    ocp.set_targets(np.array([p, p, p]), np.array([R, R, R]))
    model = ocp.problem.runningModels[0]
    data = model.createData()
    st = ocp.state
    rng = np.random.default_rng(1)
    x = st.integrate(x0, 0.1 * rng.standard_normal(st.ndx))
    u = ocp.u_hover + 0.3 * rng.standard_normal(ocp.nu)
    model.calc(data, x, u)
    model.calcDiff(data, x, u)
    xn = data.xnext.copy()

    def nxt(dx, du):
        d = model.createData()
        model.calc(d, st.integrate(x, dx), u + du)
        return st.diff(xn, d.xnext), d.cost

    zx, zu = np.zeros(st.ndx), np.zeros(ocp.nu)
    Fx = numeric_jacobian(lambda dx: nxt(dx, zu)[0], zx)
    Fu = numeric_jacobian(lambda du: nxt(zx, du)[0], zu)
    Lx = numeric_jacobian(lambda dx: np.array([nxt(dx, zu)[1]]), zx)[0]
    Lu = numeric_jacobian(lambda du: np.array([nxt(zx, du)[1]]), zu)[0]
    for ana, num in ((data.Fx, Fx), (data.Fu, Fu), (data.Lx, Lx), (data.Lu, Lu)):
        scale = max(1.0, float(np.abs(num).max()))
        np.testing.assert_allclose(ana, num, atol=1e-6 * scale, rtol=0)
    # Crocoddyl's own numerical differentiation of calc agrees as well (forward steps)
    nd = crocoddyl.ActionModelNumDiff(model, True)
    nd_data = nd.createData()
    nd.calc(nd_data, x, u)
    nd.calcDiff(nd_data, x, u)
    for ana, num in ((data.Fx, nd_data.Fx), (data.Fu, nd_data.Fu), (data.Lu, nd_data.Lu)):
        scale = max(1.0, float(np.abs(num).max()))
        np.testing.assert_allclose(ana, num, atol=1e-4 * scale, rtol=0)


@pytest.mark.parametrize("name", ("planar4", *ROBOTS))
@pytest.mark.parametrize("integrator", ("euler", "rk4"))
def test_analytic_derivatives_match_finite_differences(name, integrator):
    w = WholeBodyWeights(ee_rotation=10.0, ee_rotation_axes=(1.0, 0.5, 2.0))
    _knot_derivatives_match_finite_differences(_uam(name), w, integrator)


def test_terminal_cost_is_not_scaled_by_the_knot_time(planar):
    """The terminal knot's cost is its state terms unscaled; a running knot's times dt."""
    rs = default_rotors(planar)
    x0 = np.concatenate([planar.configuration(np.zeros(4) + 0.3), np.zeros(planar.model.nv)])
    ocp = WholeBodyOCP(planar, rs, x0, WholeBodyWeights(), 0.02, 1)
    x = x0.copy()
    x[0] += 0.01  # 1 cm off in x: base translation 0.5 w dx^2
    term = ocp.problem.terminalModel
    d = term.createData()
    term.calc(d, x)
    ee_off = np.sum((ocp.W_M_EE0.translation + [0.01, 0, 0] - ocp.W_M_EE0.translation) ** 2)
    expected = 0.5 * WholeBodyWeights().base_translation * 1e-4 + 0.5 * 1e5 * ee_off
    assert d.cost == pytest.approx(expected, rel=1e-9)
    run = ocp.problem.runningModels[0]
    dr = run.createData()
    run.calc(dr, x, ocp.u_hover)
    assert dr.cost == pytest.approx(0.02 * expected, rel=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_whole_body_on_the_robots_with_rotors(name):
    uam = _uam(name)
    run = whole_body_optimum(uam, "circle", t_max=0.6, settings=WholeBodySettings(max_iter=30))
    ocp = run.ocp
    assert run.cost < run.cost0
    assert np.all(run.us >= ocp.u_lb - 1e-9) and np.all(run.us <= ocp.u_ub + 1e-9)
    T = run.result.extras["rotor_thrust"]
    assert T.shape == (len(run.t), len(run.rotors))
    m = run.result.metrics()
    assert m.max_ee_error_m < 2e-3
    assert run.result.violations == ()
    assert run.result.meta.plant == "whole-body-ocp"


def test_hover_is_an_equilibrium_of_the_crocoddyl_model():
    uam = _uam("hextilt_flying_arm_5")
    rs = default_rotors(uam)
    q_arm = pinuam.sim.setup.initial_posture(uam, None, False, (0, 1, 2))
    x0 = np.concatenate([uam.configuration(q_arm), np.zeros(uam.model.nv)])
    ocp = WholeBodyOCP(uam, rs, x0, WholeBodyWeights(), 0.02, 5)
    xs = ocp.rollout([ocp.u_hover] * 5)
    assert max(np.linalg.norm(ocp.state.diff(x0, x)) for x in xs) < 1e-10
    u = hover_control(uam, rs, x0[: uam.model.nq])
    np.testing.assert_allclose(ocp.acceleration(x0, u), 0.0, atol=1e-10)


def _tilt(t):
    """A pose target's rotation: 0.3 rad about W x, ramped in over the first 0.5 s."""
    return pin.exp3(np.array([0.3 * min(1.0, t / 0.5), 0.0, 0.0]))


def test_ee_orientation_cost_tracks_a_pose_trajectory():
    """Hextilt: a plan with the orientation weighted follows the pose; position-only not."""
    uam = _uam("hextilt_flying_arm_5")
    s = WholeBodySettings(max_iter=60)
    base = whole_body_optimum(uam, "horizontal-line", t_max=1.0, settings=s)
    R0 = base.ocp.W_M_EE0.rotation

    def orientation(t):
        return _tilt(t) @ R0

    pos_only = whole_body_optimum(
        uam, "horizontal-line", t_max=1.0, settings=s, orientation=orientation
    )
    pose = whole_body_optimum(
        uam, "horizontal-line", t_max=1.0, settings=s, orientation=orientation,
        weights=WholeBodyWeights(ee_rotation=1e3),
    )  # fmt: skip
    err_p = pos_only.info["ee_rotation_error_rad"]
    err_f = pose.info["ee_rotation_error_rad"]
    # the position-only plan leaves the EE orientation near the start: 0.3 rad off at the end
    assert err_p[-1] > 0.2
    assert err_f[-1] < 0.5 * err_p[-1]
    assert float(np.mean(err_f)) < 0.5 * float(np.mean(err_p))
    assert pose.result.metrics().max_ee_error_m < 5e-3
    assert pose.describe()["max_ee_rotation_error_rad"] == pytest.approx(float(err_f.max()))


def test_ee_orientation_subset_of_axes_leaves_the_others_free():
    """Only the EE's z axis weighted (0, 0, 1): the error about it drops, not the others."""
    uam = _uam("hextilt_flying_arm_5")
    s = WholeBodySettings(max_iter=60)
    base = whole_body_optimum(uam, "horizontal-line", t_max=0.6, settings=s)
    R0 = base.ocp.W_M_EE0.rotation
    turn = pin.exp3(np.array([0.0, 0.0, 0.2]))  # 0.2 rad about the EE's own z

    def orientation(t):
        return R0 @ turn

    z_only = whole_body_optimum(
        uam, "horizontal-line", t_max=0.6, settings=s, orientation=orientation,
        weights=WholeBodyWeights(ee_rotation=1e3, ee_rotation_axes=(0.0, 0.0, 1.0)),
    )  # fmt: skip
    model, data = uam.model, uam.model.createData()
    q = z_only.xs[-1, : model.nq]
    pin.framesForwardKinematics(model, data, q)
    err = pin.log3((R0 @ turn).T @ data.oMf[uam.ee_frame_id].rotation)
    assert abs(err[2]) < 0.1  # the weighted axis: from 0.2 rad to below half of it
    assert z_only.info["ee_rotation_error_rad"][-1] < 0.2


def test_bad_whole_body_input_is_refused_before_any_work(planar):
    with pytest.raises(ParameterError, match="weight ee must be finite and >= 0"):
        WholeBodyWeights(ee=-1.0)
    with pytest.raises(ParameterError, match="weight ee_rotation_axes"):
        WholeBodyWeights(ee_rotation_axes=(1.0, math.nan, 1.0))
    with pytest.raises(ParameterError, match="ee_rotation_axes must have 3"):
        WholeBodyWeights(ee_rotation_axes=(1.0, 1.0))
    with pytest.raises(ParameterError, match="integrator must be one of euler, rk4"):
        WholeBodySettings(integrator="rk2")
    with pytest.raises(ParameterError, match="warm must be"):
        WholeBodySettings(warm="cold")
    with pytest.raises(ParameterError, match="t_max must be > 0"):
        whole_body_optimum(planar, t_max=-1.0)
    with pytest.raises(ParameterError, match="orientation must be"):
        whole_body_optimum(planar, t_max=0.1, orientation=np.eye(3))


def test_whole_body_mpc_flies_the_hextilt_on_the_full_plant():
    """100 Hz re-solves on the full plant (rotor lag, servos): tracks, holds the base."""
    from pinuam.ocp import WholeBodyMPC
    from pinuam.sim.full_plant import FullPlant

    uam = _uam("hextilt_flying_arm_5")
    mpc = WholeBodyMPC("horizontal-line")
    assert mpc.dts.sum() == pytest.approx(0.5) and mpc.n_knots == 20
    res = pinuam.simulate(uam, "horizontal-line", mpc, plant=FullPlant(), uav=mpc.uav, t_max=0.3)
    assert str(res.stop_reason) == "time_cap" and res.meta.controller == "whole-body-mpc"
    t = mpc.timing()
    assert t["solves"] == 30 and t["budget_s"] == 0.01
    assert t["iterations_max"] <= 3
    assert 0 < t["cpu_time_median_s"] and t["solve_time_p99_s"] <= t["solve_time_max_s"]
    assert t["max_dropped_side_force_N"] < 0.05  # the plan keeps to what the plant takes
    m = res.metrics()
    assert m.max_ee_error_m < 1e-3 and m.max_translation_m < 2e-3
    assert res.violations == ()
    # row 0 hovers on the plan's own hover wrench
    np.testing.assert_allclose(res.U[0, 0], mpc.uav.hover_thrust)


def test_whole_body_mpc_refuses_bad_settings_and_a_missing_uav_side():
    from pinuam.errors import ControllerError
    from pinuam.ocp import WholeBodyMPC
    from pinuam.sim.full_plant import FullPlant

    with pytest.raises(ControllerError, match="must be > 0"):
        WholeBodyMPC("circle", max_iter=0)
    with pytest.raises(ControllerError, match="integrator"):
        WholeBodyMPC("circle", integrator="rk2")
    uam = _uam("hextilt_flying_arm_5")
    mpc = WholeBodyMPC("circle", rate=300.0)
    with pytest.raises(ControllerError, match="not a multiple of dt"):
        pinuam.simulate(uam, "circle", mpc, plant=FullPlant(), uav=mpc.uav, t_max=0.01)
    mpc = WholeBodyMPC("circle")
    with pytest.raises(ControllerError, match=r"uav=mpc.uav"):
        pinuam.simulate(uam, "circle", mpc, plant=FullPlant(), t_max=0.01)


def test_whole_body_mpc_estimates_a_constant_wind():
    """1 N along +x_W: the estimate (RNEA residual, filtered) reaches it; the base holds."""
    from pinuam.ocp import WholeBodyMPC
    from pinuam.sim.disturbances import Wind
    from pinuam.sim.full_plant import FullPlant

    uam = _uam("hextilt_flying_arm_5")
    mpc = WholeBodyMPC("horizontal-line")
    plant = FullPlant(wind=Wind((1.0, 0.0, 0.0)))
    res = pinuam.simulate(uam, "horizontal-line", mpc, plant=plant, uav=mpc.uav, t_max=1.2)
    assert str(res.stop_reason) == "time_cap"
    np.testing.assert_allclose(mpc.W_f_est, [1.0, 0.0, 0.0], atol=0.05)
    assert res.metrics().max_translation_m < 0.02
    # the problem's private model carries it; the UAM's own model keeps its gravity
    np.testing.assert_allclose(uam.model.gravity.linear, [0.0, 0.0, -9.81])
    assert mpc.ocp.model.gravity.linear[0] == pytest.approx(mpc.W_f_log[-1][0] / uam.m_total)


def test_set_disturbance_is_a_uniform_field_on_the_problem_model(planar):
    rs = default_rotors(planar)
    x0 = np.concatenate([planar.configuration(np.zeros(4) + 0.3), np.zeros(planar.model.nv)])
    ocp = WholeBodyOCP(planar, rs, x0, WholeBodyWeights(), 0.02, 1)
    ocp.set_disturbance([planar.m_total * 0.5, 0.0, 0.0])
    x1 = ocp.rollout([ocp.u_hover])[1]
    # one Euler knot from rest: the base moves 0.5 m/s² along x_W for 20 ms
    assert x1[planar.model.nq] == pytest.approx(0.5 * 0.02, rel=1e-6)
    np.testing.assert_allclose(planar.model.gravity.linear, [0.0, 0.0, -9.81])


def test_control_bounds_as_constraints_for_a_constrained_solver(planar):
    """constraints=True: each running knot bounds u by a ConstraintModelResidual."""
    rs = default_rotors(planar)
    x0 = np.concatenate([planar.configuration(np.zeros(4) + 0.3), np.zeros(planar.model.nv)])
    ocp = WholeBodyOCP(planar, rs, x0, WholeBodyWeights(), 0.02, 3, constraints=True)
    m = ocp.problem.runningModels[0]
    assert m.ng == ocp.nu and len(ocp.boxes) == 3
    # (the manager's g_lb/g_ub getters return garbage in Crocoddyl 3.2.1's bindings: read
    # the constraint's own bounds)
    np.testing.assert_allclose(ocp.boxes[0].lb, ocp.u_lb)
    np.testing.assert_allclose(ocp.boxes[0].ub, ocp.u_ub)
    d = m.createData()
    u = ocp.u_hover + 1.0
    m.calc(d, x0, u)
    np.testing.assert_allclose(d.g, u)  # the residual is the control itself
    assert ocp.problem.terminalModel.ng == 0


def test_whole_body_on_a_composed_robot_with_its_rotors_given():
    """A composed UAM (iris + so101) has no known layout: rotors= gives it; without, one line."""
    from pinuam.actuation.rotors import quad_x

    uam = pinuam.UAM.compose("iris", "so101", ((0.0, 0.0, -0.1), (math.pi, 0.0, 0.0)),
                             max_thrust_N=60.0)  # fmt: skip
    with pytest.raises(ParameterError, match="no rotor layout is known; give rotors="):
        whole_body_optimum(uam, "circle", t_max=0.2)
    run = whole_body_optimum(
        uam, "circle", t_max=0.6, rotors=quad_x(0.25, thrust_max=15.0),
        settings=WholeBodySettings(max_iter=30),
    )  # fmt: skip
    assert run.converged and run.cost < run.cost0
    assert run.result.metrics().max_ee_error_m < 1e-3
    assert run.result.violations == ()
