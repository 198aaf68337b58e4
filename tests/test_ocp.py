import json

import numpy as np
import pytest

pytest.importorskip("crocoddyl")

import pinuam  # noqa: E402
from pinuam.cli import main  # noqa: E402
from pinuam.ocp import PlanarPaperStep, SolverSettings, redundancy_plan, state_from_result  # noqa: E402
from pinuam.sim.setup import build_uav  # noqa: E402


@pytest.fixture(scope="module")
def uam():
    return pinuam.UAM.planar(4)


def test_planar_step_is_the_paper_plant(uam):
    res = pinuam.simulate(uam, "circle", "nullspace", t_max=1.0)
    uav = build_uav(uam, uam.configuration(res.q[0]), planar=True, trim=None, gains=None, uav=None)
    step = PlanarPaperStep(uam, uav)
    Y = state_from_result(res, res.t, z_ref=uav.z_ref)
    y, n = Y[0], uam.n_dof
    for k in range(1, len(res.t)):
        y = step.step(y, (res.qd[k] - y[6 + n : 6 + 2 * n]) / res.dt, res.dt)
    np.testing.assert_allclose(y, Y[-1], atol=1e-11)


def test_ee_jacobian(uam):
    res = pinuam.simulate(uam, "circle", "nullspace", t_max=0.5)
    uav = build_uav(uam, uam.configuration(res.q[0]), planar=True, trim=None, gains=None, uav=None)
    step = PlanarPaperStep(uam, uav)
    y = state_from_result(res, res.t[-1:], z_ref=uav.z_ref)[0] + 0.1
    p, D = step.ee(y)
    eps = 1e-7
    fd = np.array([(step.ee(y + eps * np.eye(len(y))[i])[0] - p) / eps for i in range(D.shape[1])])
    np.testing.assert_allclose(D, fd.T, atol=1e-6)


def test_redundancy_plan_beats_the_null_space(uam):
    run = redundancy_plan(uam, "horizontal-line", t_max=3.0, settings=SolverSettings(max_iter=8))
    m, w = run.result.metrics(), run.warm.metrics()
    assert run.result.meta.controller == "redundancy-plan"
    assert run.status == ("converged" if run.converged else "not converged")
    d = run.describe()
    assert d["status"] == run.status and "best plan FDDP found" in d["what"]
    # the null space's share of the plan's reduction, from the pseudoinverse's run
    pinv = pinuam.simulate(uam, "horizontal-line", "pseudoinverse", t_max=3.0)
    share = run.reduction_share(run.warm, pinv)
    p = pinv.metrics().max_translation_m
    assert share == pytest.approx((p - w.max_translation_m) / (p - m.max_translation_m))
    assert 0.0 < share < 1.0
    assert str(m.stop_reason) == "time_cap"
    assert run.cost < run.cost0
    assert m.max_translation_m <= w.max_translation_m
    assert m.max_ee_error_m <= 1e-3
    assert run.result.B_w_arm.shape == run.warm.B_w_arm.shape


def test_cli_optimal_json(tmp_path, capsys):
    out = tmp_path / "run.npz"
    rc = main(
        ["optimal", "--dof", "3", "--trajectory", "circle", "--t-max", "1", "--max-iter", "3",
         "--json", "--output", str(out)]
    )  # fmt: skip
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["problem"] == "redundancy" and d["iterations"] <= 3
    assert d["status"] in ("converged", "not converged")
    assert pinuam.Result.load(out).meta.controller == "redundancy-plan"


def test_cli_optimal_says_not_converged_at_the_cap(capsys):
    rc = main(["optimal", "--dof", "3", "--trajectory", "horizontal-line", "--t-max", "1",
               "--max-iter", "1"])  # fmt: skip
    assert rc == 0
    out = capsys.readouterr().out
    assert "best plan FDDP found (NOT CONVERGED: the last iterate)" in out
    assert "1 iterations (cap 1), not converged" in out
    assert "bound" not in out


def test_redundancy_bound_is_a_deprecated_alias(uam):
    from pinuam.ocp import redundancy_bound

    with pytest.warns(DeprecationWarning, match="not a bound; call pinuam.ocp.redundancy_plan"):
        run = redundancy_bound(uam, "circle", t_max=0.2, settings=SolverSettings(max_iter=1))
    assert run.result.meta.controller == "redundancy-plan"


def test_default_iteration_cap_is_the_one_that_converges_the_paper_cases():
    """250 iterations: the 6 trajectory/DOF pairs converged in at most 208 (docs/optimal.md)."""
    assert SolverSettings().max_iter == 250


def test_whole_body_respects_bounds_and_tracks(uam):
    from pinuam.ocp import WholeBodySettings, whole_body_optimum

    run = whole_body_optimum(
        uam, "horizontal-line", t_max=1.0, settings=WholeBodySettings(max_iter=20)
    )
    ocp = run.ocp
    assert run.us.shape == (len(run.t) - 1, len(run.rotors) + uam.n_dof)
    assert np.all(run.us >= ocp.u_lb - 1e-9) and np.all(run.us <= ocp.u_ub + 1e-9)
    T, tau = run.result.extras["rotor_thrust"], run.result.extras["joint_torque"]
    assert np.all(T >= run.rotors.thrust_min - 1e-9) and np.all(T <= run.rotors.thrust_max + 1e-9)
    assert np.all(np.abs(tau) <= uam.model.effortLimit[6:] + 1e-9)
    m = run.result.metrics()
    assert run.cost < run.cost0
    assert m.max_ee_error_m < 2e-3 and m.max_translation_m < 5e-3
    assert run.result.meta.dt == 0.02 and run.result.violations == ()
    # the rotor wrench keeps the UAM in its plane
    U = run.result.U
    np.testing.assert_allclose(U[:, [1, 3]], 0.0, atol=1e-9)


def test_mpc_in_simulate(uam):
    from pinuam.errors import ControllerError
    from pinuam.ocp import MPCController

    mpc = MPCController("horizontal-line", horizon=0.3, knot_dt=0.05, rate=20.0, max_iter=2)
    res = pinuam.simulate(uam, "horizontal-line", mpc, t_max=1.0)
    assert str(res.stop_reason) == "time_cap" and res.meta.controller == "mpc"
    assert res.metrics().max_ee_error_m < 1e-3
    assert mpc.timing()["solves"] == 20
    with pytest.raises(ControllerError):
        pinuam.simulate(uam, "horizontal-line", MPCController("circle", rate=7.0), t_max=0.1)


def test_mpc_recovers_the_pid_integrators(uam):
    from pinuam.ocp import MPCController

    mpc = MPCController("horizontal-line")
    seen = []

    class Spy(MPCController):
        def joint_velocity(self, kin, B_v_task):
            seen.append(self.measured_state(kin)[-2:]) if kin.k > 1 else None
            return super().joint_velocity(kin, B_v_task)

    spy = Spy("horizontal-line", rate=10.0)
    res = pinuam.simulate(uam, "horizontal-line", spy, t_max=0.2)
    uav = build_uav(uam, uam.configuration(res.q[0]), planar=True, trim=None, gains=None, uav=None)
    Y = state_from_result(res, res.t, z_ref=uav.z_ref)
    np.testing.assert_allclose(np.array(seen), Y[1 : len(seen) + 1, -2:], atol=1e-10)
    assert mpc.timing() == {"solves": 0}


def test_cli_optimal_whole_body_json(capsys):
    rc = main(["optimal", "--problem", "whole-body", "--t-max", "0.4", "--max-iter", "5", "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["problem"] == "whole-body" and d["iterations"] <= 5


def test_cli_optimal_whole_body_on_a_robot(capsys):
    rc = main(["optimal", "--problem", "whole-body", "--robot", "borinot_flying_arm_2",
               "--trajectory", "circle", "--t-max", "0.3", "--max-iter", "10"])  # fmt: skip
    assert rc == 0
    assert "whole-body optimum, borinot_flying_arm_2, circle:" in capsys.readouterr().out
    assert main(["optimal", "--robot", "borinot_flying_arm_2"]) != 0
    err = capsys.readouterr().err
    assert "error: --robot needs --problem whole-body" in err and err.count("\n") == 1


def test_solver_settings_are_validated_before_any_work():
    from pinuam.errors import ParameterError
    from pinuam.ocp.redundancy import SolverSettings
    from pinuam.ocp.whole_body import WholeBodySettings

    for cls in (SolverSettings, WholeBodySettings):
        with pytest.raises(ParameterError, match="knot_dt must be positive"):
            cls(knot_dt=0.0)
        with pytest.raises(ParameterError, match="max_iter must be a whole number"):
            cls(max_iter=0)


def test_crocoddyl_computes_with_the_pinocchio_that_runs():
    """libcrocoddyl links an unversioned libpinocchio: the pair must agree (issue 21)."""
    from pinuam.extras import CROCODDYL_TOL, crocoddyl_status

    st = crocoddyl_status()
    assert st["available"] is True
    assert st["ok"], f"crocoddyl {st['crocoddyl']} vs Pinocchio {st['pinocchio']}: {st}"
    assert st["aba_error"] <= CROCODDYL_TOL


def test_a_crocoddyl_on_another_pinocchio_is_refused_in_one_line(monkeypatch, capsys):
    from pinuam import extras
    from pinuam.cli import main

    bad = {"available": True, "crocoddyl": "3.2.1", "pinocchio": "4.1.0", "aba_error": 14.7}
    monkeypatch.setattr(extras, "crocoddyl_status", lambda: {**bad, "ok": False})
    with pytest.raises(extras.MissingExtra, match="disagrees with Pinocchio 4.1.0 by 14.7"):
        extras.require_crocoddyl()
    from pinuam.commands import info

    monkeypatch.setattr(info, "crocoddyl_status", lambda: {**bad, "ok": False})
    assert main(["info", "--dof", "3"]) == 0
    out = capsys.readouterr().out
    assert "Crocoddyl 3.2.1 on Pinocchio 4.1.0: WRONG" in out and "pin 4.0.x" in out
