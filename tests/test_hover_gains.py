"""Controllers that fit the robot (issue 19): the hover PID's default gains and which UAV
controller flies a run.

* The paper's airframe keeps Table 3 as published; another robot keeps it while it can
  hold the robot, else flies Table 3 re-derived for its mass and inertia (same natural
  frequency and damping per loop). A 43 g copy of the 3-DOF UAM on the full plant is
  the robot Table 3 cannot hold: its rotors saturate and its joints spin up.
* ``gains=`` sets the PID, so it is refused where the SE(3) controller flies unless
  ``uav="hover-pid"`` asks for the PID; the controller flown and its gains are recorded
  in ``meta.controller_spec["uav"]``.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam.errors import ControllerError, ParameterError
from pinuam.params import (
    PAPER_GAINS_INERTIA,
    PAPER_GAINS_MASS,
    HoverGains,
    PaperParams,
    PIDGains,
    has_paper_airframe,
)
from pinuam.result import Result
from pinuam.sim.setup import default_gains, gains_fault, initial_posture
from pinuam.trajectories import Waypoints
from pinuam.violations import ViolationKind

STILL = Waypoints([[0.0, 0.0], [0.0, 0.0]], durations=(2.0,), ta=0.5)
TABLE3 = HoverGains()
SMALL_MASS = 0.043  # kg


def _small_uam() -> pinuam.UAM:
    """The paper's 3-DOF UAM with every mass and inertia scaled to 43 g (same geometry)."""
    p = PaperParams(n_dof=3)
    s = SMALL_MASS / p.m_total
    return pinuam.UAM.planar(
        params=p.with_(
            m_uav=p.m_uav * s, I_uav_yy=p.I_uav_yy * s, m_link=p.m_link * s,
            I_link_yy=p.I_link_yy * s,
        )
    )  # fmt: skip


@pytest.fixture(scope="module")
def small():
    return _small_uam()


@pytest.fixture(scope="module")
def hextilt():
    return pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")


def _start_inertia(uam: pinuam.UAM) -> np.ndarray:
    q = uam.configuration(initial_posture(uam, None, uam.is_planar, (0, 2)))
    return np.diag(pin.crba(uam.model, uam.model.createData(), q)[3:6, 3:6])


# ------------------------------------------------------------------ the re-derivation
def test_the_reference_inertia_is_the_paper_4dof_at_its_start():
    uam = pinuam.UAM.planar(4)
    assert uam.m_total == pytest.approx(PAPER_GAINS_MASS, rel=1e-12)
    np.testing.assert_allclose(_start_inertia(uam), PAPER_GAINS_INERTIA, rtol=2e-4)


def test_re_derived_gains_keep_each_loops_frequency_and_damping():
    m, J = 0.5, (2e-3, 3e-3, 5e-3)
    g = HoverGains.for_robot(m, J)
    pairs = [
        (g.z, m, TABLE3.z, PAPER_GAINS_MASS),
        (g.roll, J[0], TABLE3.roll, PAPER_GAINS_INERTIA[0]),
        (g.phi, J[1], TABLE3.phi, PAPER_GAINS_INERTIA[1]),
        (g.yaw, J[2], TABLE3.yaw, PAPER_GAINS_INERTIA[2]),
    ]
    for loop, inertia, ref, ref_inertia in pairs:
        np.testing.assert_allclose(loop.bandwidth(inertia), ref.bandwidth(ref_inertia), rtol=1e-12)
        assert loop.kI / loop.kP == pytest.approx(ref.kI / ref.kP, rel=1e-12)
    # the reference robot gets Table 3 back
    back = HoverGains.for_robot(PAPER_GAINS_MASS, PAPER_GAINS_INERTIA)
    for name in ("z", "phi", "roll", "yaw"):
        np.testing.assert_allclose(
            list(back.to_dict()[name].values()), list(TABLE3.to_dict()[name].values()), rtol=1e-12
        )


def test_table3_as_bandwidths():
    assert TABLE3.z.bandwidth(PAPER_GAINS_MASS) == pytest.approx((2.35, 0.572), abs=5e-3)
    assert TABLE3.phi.bandwidth(PAPER_GAINS_INERTIA[1]) == pytest.approx((6.69, 0.251), abs=5e-3)


@pytest.mark.parametrize(
    "mass, J, word",
    [(0.0, (1, 1, 1), "mass"), (1.0, (1, -1, 1), "inertia"), (1.0, (1, 1), "3 principal")],
)
def test_re_derivation_refuses_a_bad_robot(mass, J, word):
    with pytest.raises(ParameterError, match=word):
        HoverGains.for_robot(mass, J)


def test_bandwidth_of_a_loop_without_stiffness_is_refused():
    with pytest.raises(ParameterError, match="kP = 0"):
        PIDGains(0.0, 1.0, 0.0).bandwidth(1.0)


# ------------------------------------------------------------------ which gains a run flies
def test_the_paper_airframe_keeps_table3():
    for n in (2, 3, 4, 5):
        assert has_paper_airframe(PaperParams(n_dof=n))
    assert not has_paper_airframe(PaperParams(m_link=0.6))
    assert not has_paper_airframe(None)


@pytest.mark.parametrize("n", [3, 4])
def test_paper_runs_record_table3(n):
    r = pinuam.simulate(pinuam.UAM.planar(n), "circle", t_max=0.02)
    uav = r.meta.controller_spec["uav"]
    assert uav["uav"] == "hover-pid" and uav["gains_from"] == "table 3" and uav["planar"]
    assert uav["gains"] == {"z": TABLE3.z.to_dict(), "phi": TABLE3.phi.to_dict()}


def test_gains_fault_names_the_loop_and_the_bound():
    J = np.array([5e-3, 5e-3, 6e-3])
    assert gains_fault(TABLE3, SMALL_MASS, J, 2e-3, None, planar=True) is None
    why = gains_fault(TABLE3, SMALL_MASS, J, 2e-3, rotor_tau=0.0125, planar=True)
    assert why is not None and "z loop" in why and "1 / (4 tau_up) = 20 rad/s" in why
    why = gains_fault(TABLE3, 1.0, np.array([1e-3, 1e-3, 1e-3]), 2e-3, None, planar=True)
    assert why is not None and "pitch loop's kD dt" in why and "unstable" in why


def test_a_real_robot_keeps_table3_where_it_holds(hextilt):
    """The hextilt on the paper plant: Table 3 holds it (and bandwidth scaling would not)."""
    q = hextilt.configuration(initial_posture(hextilt, None, False, (0, 1, 2)))
    gains, note = default_gains(hextilt, q, dt=5e-4)
    assert gains == TABLE3 and note == "table 3"


def test_a_43_g_uam_flies_on_the_full_plant_with_the_default_gains(small):
    """Table 3 as published saturates its rotors and spins its joints up; the default holds."""
    assert small.m_total == pytest.approx(SMALL_MASS)
    run = dict(plant="full", t_max=1.2)  # the line starts at 0.5 s
    absolute = pinuam.simulate(small, "horizontal-line", gains=TABLE3, **run)
    kinds = {v.kind for v in absolute.violations}
    assert ViolationKind.ROTOR_SATURATION in kinds and ViolationKind.JOINT_SPEED in kinds
    assert np.abs(absolute.W_p_B[:, 2] - absolute.W_p_B[0, 2]).max() > 0.1  # m

    r = pinuam.simulate(small, "horizontal-line", **run)
    assert r.stop_reason == "time_cap" and r.violations == ()
    assert np.abs(r.qd).max() < 1.0  # rad/s
    assert np.abs(r.W_p_B[:, 2] - r.W_p_B[0, 2]).max() < 1e-2  # m
    thrust = r.extras["rotor_thrust"]
    assert thrust.max() < 0.75 * 0.25 * 2 * SMALL_MASS * 9.81  # far from T/W = 2
    uav = r.meta.controller_spec["uav"]
    assert uav["uav"] == "hover-pid" and uav["gains_from"].startswith("table 3 re-derived")
    assert "natural frequency" in uav["gains_from"]
    assert uav["gains"]["z"]["kP"] == pytest.approx(37.0 * SMALL_MASS / PAPER_GAINS_MASS)
    assert uav["gains"]["phi"]["kD"] == pytest.approx(
        3.0 * _start_inertia(small)[1] / PAPER_GAINS_INERTIA[1]
    )


def test_the_43_g_uam_keeps_table3_on_the_ideal_paper_plant(small):
    r = pinuam.simulate(small, "horizontal-line", t_max=1.2)
    assert r.meta.controller_spec["uav"]["gains_from"] == "table 3"
    assert r.violations == () and np.abs(r.qd).max() < 1.0


# ------------------------------------------------------------------ which controller flies
def test_gains_beside_the_se3_controller_are_refused(hextilt):
    with pytest.raises(ParameterError, match="gains= sets the hover PID") as e:
        pinuam.simulate(hextilt, STILL, plant="full", gains=HoverGains(), t_max=0.01)
    assert "\n" not in str(e.value) and "uav='hover-pid'" in str(e.value)


def test_the_pid_replaces_se3_only_when_asked_and_says_so(hextilt):
    se3 = pinuam.simulate(hextilt, STILL, plant="full", t_max=0.01)
    assert se3.meta.controller_spec["uav"]["uav"] == "se3"
    assert len(se3.meta.controller_spec["uav"]["gains"]["k_R"]) == 3
    gains = HoverGains.for_robot(hextilt.m_total, (0.02, 0.02, 0.004))
    pid = pinuam.simulate(hextilt, STILL, plant="full", gains=gains, uav="hover-pid", t_max=0.01)
    uav = pid.meta.controller_spec["uav"]
    assert uav["uav"] == "hover-pid" and not uav["planar"]
    assert uav["gains_from"] == "given; uav='hover-pid' replaces the plant's SE(3) controller"
    assert uav["gains"]["yaw"] == gains.yaw.to_dict()
    explicit = pinuam.simulate(hextilt, STILL, plant="full", uav="se3", t_max=0.01)
    assert explicit.meta.controller_spec["uav"] == se3.meta.controller_spec["uav"]


@pytest.mark.parametrize(
    "plant, uav, word",
    [
        ("paper", "se3", "only the full plant flies a 3D robot with the SE.3. controller"),
        ("full", "pid-ish", "one of: hover-pid, se3; got 'pid-ish'"),
        ("full", 3, "got a int"),
    ],
)
def test_a_bad_uav_choice_is_refused(hextilt, plant, uav, word):
    with pytest.raises(ControllerError, match=word):
        pinuam.simulate(hextilt, STILL, plant=plant, uav=uav, t_max=0.01)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "pinuam", *args], capture_output=True,
                          text=True, timeout=120)  # fmt: skip


def test_the_cli_records_the_uav_controller_and_has_no_silent_swap(tmp_path):
    out = tmp_path / "run.npz"
    p = _cli("simulate", "--robot", "hextilt_flying_arm_5", "--plant", "full", "--t-max",
             "0.01", "--json", "--output", str(out))  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["stop_reason"] == "time_cap"
    assert Result.load(out).meta.controller_spec["uav"]["uav"] == "se3"
    # no CLI option sets the PID's gains, so none can swap the SE(3) controller for it
    p = _cli("simulate", "--robot", "hextilt_flying_arm_5", "--plant", "full", "--gains", "1")
    assert p.returncode == 2 and p.stderr.strip().splitlines()[-1].endswith("--gains 1")


def test_a_hover_controller_refuses_gains_that_are_not_hover_gains():
    from pinuam.control import HoverController

    with pytest.raises(ParameterError, match="gains must be a HoverGains, got dict"):
        HoverController(1.0, 9.81, {"z": (37, 18, 8)})  # type: ignore[arg-type]


def test_a_user_uav_controller_is_recorded(uam3):
    from pinuam.control import HoverController, UAVController

    class Mine(HoverController):
        pass

    r = pinuam.simulate(uam3, STILL, uav=Mine(uam3.m_total, 9.81), t_max=0.02)
    uav = r.meta.controller_spec["uav"]
    assert uav["uav"] == "hover-pid" and uav["gains_from"] == "table 3"
    assert r.meta.controller_spec["controller"] == "nullspace"

    class Thrust(UAVController):
        hover_thrust = uam3.m_total * 9.81

        def command(self, q, v_l, R_l, dt):
            return self.hover_thrust, 0.0, 0.0, 0.0

    r = pinuam.simulate(uam3, STILL, uav=Thrust(), t_max=0.02, engine="python")
    assert r.meta.controller_spec["uav"] == {"uav": "Thrust"}


def test_a_batch_asks_for_the_pid_by_name(hextilt):
    from pinuam.sim.loop import RunSpec, simulate_runs

    gains = HoverGains.for_robot(hextilt.m_total, (0.02, 0.02, 0.004))
    opts = pinuam.SimOptions(t_max=0.01)
    with pytest.raises(ParameterError, match="gains= sets the hover PID"):
        simulate_runs(hextilt, [RunSpec(trajectory=STILL, plant="full", gains=gains, options=opts)])
    spec = RunSpec(trajectory=STILL, plant="full", gains=gains, uav="hover-pid", options=opts)
    (r,) = simulate_runs(hextilt, [spec])
    assert r.meta.controller_spec["uav"]["gains"]["phi"] == gains.phi.to_dict()
    with pytest.raises(ParameterError, match="RunSpec.uav must be"):
        RunSpec(uav=object())  # type: ignore[arg-type]
