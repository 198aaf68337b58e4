"""The compiled loop (pinuam.sim.fast) against the Python reference loop.

The Python loop is the reference: the compiled loop must give the same run within a
tolerance (relative to each array's largest entry; never bit for bit) on the 12 paper
cases, on early-stopping workspace rays, on the eq. 17 variants, with EE feedback, with
eq. 15's finite-difference gradient, on a 3-D robot and on the full plant (with wind,
sensor noise, a model mismatch, saturated servos and rotors); batches must give each
run's single result; unsupported configurations fall back (auto) or are refused with one
line (compiled).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

import pinuam
from pinuam.errors import ParameterError
from pinuam.paper import CASES
from pinuam.sim import Engine, SimOptions, StopCriteria, fast
from pinuam.sim.plant import PaperPlant
from pinuam.trajectories import Ray

pytestmark = pytest.mark.skipif(not fast.available(), reason=str(fast.unavailable_reason()))

FIELDS = ("t", "W_p_B", "W_quat_B", "B_nu_B", "B_a_B", "q", "qd", "W_p_EE", "U", "B_p_G", "B_w_arm")
#: The two loops form their products differently (numpy's BLAS, Eigen), so their last bits
#: differ, and the paper's base x, an open-loop double integrator, accumulates them: the
#: states of a paper-plant run agree to about 2e-13 of their largest entry (at least 1).
TOL = 1e-11
#: The full plant takes n_sub ABA physics steps per control step: more roundings, which
#: the same base accumulates (about 3e-12 measured).
FULL_TOL = 1e-10
#: An acceleration (and a wrench or torque computed from one) is a difference of rates over
#: one step (dt = 2e-3, h = 1e-3): the rates' last bits divided by dt.
OVER_DT = 1e3
DERIVED = frozenset({"B_a_B", "B_w_arm", "a", "joint_torque", "joint_torque_cmd"})


def assert_close(name: str, x: np.ndarray, y: np.ndarray, tol: float) -> None:
    """``x`` and ``y`` within ``tol`` of ``x``'s largest entry (at least 1), or OVER_DT times
    that for an acceleration."""
    assert x.shape == y.shape, name
    if not x.size:
        return
    scale = max(1.0, float(np.max(np.abs(x))))
    bound = tol * scale * (OVER_DT if name in DERIVED else 1.0)
    err = float(np.max(np.abs(x - y)))
    assert err <= bound, f"{name}: {err:.3g} (bound {bound:.3g})"


def assert_same_run(a: pinuam.Result, b: pinuam.Result, tol: float = TOL) -> None:
    """Same stop, same rows, every recorded array within ``tol`` (:func:`assert_close`)."""
    assert str(a.stop_reason) == str(b.stop_reason)
    assert a.n_steps == b.n_steps
    for name in FIELDS:
        assert_close(name, getattr(a, name), getattr(b, name), tol)
    assert [v.kind for v in a.violations] == [v.kind for v in b.violations]
    assert set(a.extras) == set(b.extras)
    for name in a.extras:
        assert_close(name, a.extras[name], b.extras[name], tol)


@pytest.fixture(scope="module")
def models() -> dict[int, pinuam.UAM]:
    return {d: pinuam.UAM.planar(d) for d in (3, 4)}


@pytest.mark.parametrize("case", CASES, ids=[c.label() for c in CASES])
def test_paper_cases_equal_the_python_loop(case, models) -> None:
    uam = models[case.dof]
    ref = pinuam.simulate(uam, case.trajectory, case.controller, engine="python")
    got = pinuam.simulate(uam, case.trajectory, case.controller, engine="compiled")
    assert ref.meta.engine == "python" and got.meta.engine == "compiled"
    assert_same_run(ref, got)


def test_recorded_joint_torques_are_the_inverse_dynamics(models) -> None:
    """The paper plant's recorded torques equal the reconstruction from the result."""
    from pinuam.violations import step_generalized_forces

    for engine in ("python", "compiled"):
        res = pinuam.simulate(models[4], "circle", "nullspace", engine=engine)
        tau = step_generalized_forces(models[4], res)
        assert np.max(np.abs(res.extras["joint_torque"] - tau[:, 6:])) < 1e-10
        assert (
            np.max(np.abs(tau[:, :6] - np.column_stack([np.zeros((len(res.t), 2)), res.U]))) < 1e-9
        )


def test_auto_takes_the_compiled_loop(models) -> None:
    res = pinuam.simulate(models[3], "circle", "nullspace", t_max=0.2)
    assert res.meta.engine == "compiled"
    assert pinuam.RunMeta.from_dict(res.meta.to_dict()).engine == "compiled"


@pytest.mark.parametrize("angle", [0.0, 1.0, 2.5, 4.0, 5.5])
@pytest.mark.parametrize("controller", ["pseudoinverse", "nullspace"])
def test_early_stops_equal(angle, controller, models) -> None:
    """Workspace rays stop on joint speed, UAV translation or EE error at the same row."""
    opts = SimOptions(t_max=6.0, stop=StopCriteria.workspace())
    ray = Ray(direction=angle)
    ref = pinuam.simulate(models[4], ray, controller, options=opts.with_(engine="python"))
    got = pinuam.simulate(models[4], ray, controller, options=opts.with_(engine="compiled"))
    assert_same_run(ref, got)


@pytest.mark.parametrize("eq17", ["full", "no-omega", "no-rotation", "no-base"])
@pytest.mark.parametrize("ee_gain", [0.0, 5.0])
def test_eq17_variants_and_feedback_equal(eq17, ee_gain, models) -> None:
    kw = {"t_max": 3.0, "eq17": eq17, "ee_gain": ee_gain}
    ref = pinuam.simulate(models[3], "circle", "nullspace", engine="python", **kw)
    got = pinuam.simulate(models[3], "circle", "nullspace", engine="compiled", **kw)
    assert_same_run(ref, got)


def test_finite_difference_gradient_equal(models) -> None:
    """Eq. 15's forward differences re-evaluate the CoG n times per step, in both loops.

    A forward difference of step epsilon = 1e-6 divides a last-bit difference of w by
    epsilon, every step: the two loops agree to about 2e-10 here, against 2e-13 with the
    analytic gradient.
    """
    kw = {"t_max": 3.0, "gradient": "finite-difference"}
    ref = pinuam.simulate(models[4], "tilted-line", "nullspace", engine="python", **kw)
    got = pinuam.simulate(models[4], "tilted-line", "nullspace", engine="compiled", **kw)
    assert_same_run(ref, got, tol=1e-8)


def test_k0_and_stop_thresholds_equal(models) -> None:
    stop = StopCriteria(max_joint_speed=0.5, max_tilt=0.2)
    kw = {"t_max": 5.0, "k0": 5e3, "stop": stop}
    ref = pinuam.simulate(models[4], "circle", "nullspace", engine="python", **kw)
    got = pinuam.simulate(models[4], "circle", "nullspace", engine="compiled", **kw)
    assert_same_run(ref, got)


def test_three_d_robot_equal() -> None:
    """The hextilt: RZ joints, 3-row task (the 3 x 3 adjugate), 3-D PID, CoG on x and y."""
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    for controller in ("pseudoinverse", "nullspace"):
        ref = pinuam.simulate(uam, "circle", controller, engine="python", t_max=2.0)
        got = pinuam.simulate(uam, "circle", controller, engine="compiled", t_max=2.0)
        assert_same_run(ref, got)


def test_unaligned_joints_equal() -> None:
    uam = pinuam.UAM.from_example_robot_data("borinot_flying_arm_2")
    ref = pinuam.simulate(uam, "circle", "pseudoinverse", engine="python", t_max=3.0)
    got = pinuam.simulate(uam, "circle", "pseudoinverse", engine="compiled", t_max=3.0)
    assert_same_run(ref, got)


def test_batch_equals_single_runs(models) -> None:
    """Runs of different lengths advance in lockstep; those that stop drop out."""
    opts = SimOptions(t_max=4.0, stop=StopCriteria.workspace())
    rays = [Ray(direction=a) for a in np.linspace(0.0, 2 * math.pi, 9)[:-1]]
    batch = pinuam.simulate_batch(models[3], rays, "nullspace", options=opts)
    assert len({r.n_steps for r in batch}) > 1  # some dropped out early
    for ray, got in zip(rays, batch, strict=True):
        ref = pinuam.simulate(models[3], ray, "nullspace", options=opts.with_(engine="python"))
        assert_same_run(ref, got)
        assert got.meta.engine == "compiled"


def test_batch_mixes_engines(models) -> None:
    """A batch run on the Python engine gives the same results as the compiled batch."""
    opts = SimOptions(t_max=1.0)
    names = ["horizontal-line", "circle"]
    py = pinuam.simulate_batch(models[4], names, "nullspace", options=opts.with_(engine="python"))
    c = pinuam.simulate_batch(models[4], names, "nullspace", options=opts)
    for a, b in zip(py, c, strict=True):
        assert a.meta.engine == "python" and b.meta.engine == "compiled"
        assert_same_run(a, b)


class _OwnPlant(PaperPlant):
    """A user's plant: the compiled loop has no callback for plants yet."""


def test_compiled_refuses_what_it_cannot_run(models) -> None:
    with pytest.raises(ParameterError, match="cannot run this: .*no plant _OwnPlant"):
        pinuam.simulate(models[3], "circle", plant=_OwnPlant(), engine="compiled")


def test_auto_falls_back_for_what_it_cannot_run(models) -> None:
    res = pinuam.simulate(models[3], "circle", "nullspace", plant=_OwnPlant(), t_max=0.1)
    assert res.meta.engine == "python"


def test_unknown_engine_is_one_line() -> None:
    with pytest.raises(ParameterError, match="unknown engine 'fastest'; choose one of: auto"):
        SimOptions(engine="fastest")
    assert SimOptions(engine="compiled").engine is Engine.COMPILED


def test_a_core_for_another_pinocchio_falls_back_with_one_line(models, monkeypatch, caplog) -> None:
    """The ABI guard: a core built with other Pinocchio headers is not used (one line)."""
    monkeypatch.setattr(fast.pin, "__version__", "9.9.9")
    monkeypatch.setattr(fast, "_warned", False)
    with caplog.at_level(logging.WARNING, logger="pinuam.sim.fast"):
        a = pinuam.simulate(models[3], "circle", "nullspace", t_max=0.1)
        b = pinuam.simulate(models[3], "circle", "nullspace", t_max=0.1)
    assert a.meta.engine == b.meta.engine == "python"
    lines = [r.getMessage() for r in caplog.records if r.name == "pinuam.sim.fast"]
    assert len(lines) == 1 and "Pinocchio 9.9.9 runs" in lines[0] and "\n" not in lines[0]
    with pytest.raises(ParameterError, match="reinstall pinuam to rebuild it"):
        pinuam.simulate(models[3], "circle", "nullspace", t_max=0.1, engine="compiled")


def test_self_check_catches_a_wrong_model(models) -> None:
    """The compiled model is checked against Pinocchio's when it is built."""
    uam = models[3]
    args = list(fast._export(uam))
    args[4] = [m * 1.01 for m in args[4]]  # masses off by 1 %
    from pinuam import _fastloop  # type: ignore[attr-defined]

    loop = _fastloop.Loop(
        *args, int(uam.arm_root_joint), np.zeros(3), [0, 2], 1, 2e3, [0], False, 1e-6, 0, 0.0, 1e-10
    )
    with pytest.raises(ParameterError, match="differs from Pinocchio's"):
        fast._self_check(loop, uam, uam.configuration(np.full(3, 0.3)))


def test_bad_arrays_are_refused(models) -> None:
    from pinuam import _fastloop  # type: ignore[attr-defined]

    uam = models[3]
    from pinuam.control.ik import NullSpace

    loop = fast.compiled_loop(uam, (0, 2), NullSpace(), pinuam.Eq17Variant.FULL, 0.0, 2e-3)
    r = _fastloop.Run()
    r.n_steps = 10
    r.Q = np.zeros((3, uam.model.nq))  # too few rows
    with pytest.raises(ValueError, match="Q must be a C-contiguous float64 array of"):
        loop.run_batch([r])


# ---------------------------------------------------------------------- the full plant
EXTRAS = (
    "rotor_thrust",
    "rotor_thrust_cmd",
    "rotor_thrust_setpoint",
    "joint_torque",
    "joint_torque_cmd",
    "joint_rate_cmd",
    "B_f_ext",
    "a",
    "joint_servo_torque",
    "joint_stop_torque",
    "joint_friction_torque",
)


def _full_pair(uam, trajectory, make_plant, **kw):
    ref = pinuam.simulate(uam, trajectory, plant=make_plant(), engine="python", **kw)
    got = pinuam.simulate(uam, trajectory, plant=make_plant(), engine="compiled", **kw)
    return ref, got


def assert_same_full_run(ref, got, tol: float = FULL_TOL) -> None:
    assert_same_run(ref, got, tol)
    assert set(EXTRAS) <= set(ref.extras)


@pytest.mark.parametrize("controller", ["pseudoinverse", "nullspace"])
@pytest.mark.parametrize("trajectory", ["horizontal-line", "circle"])
def test_full_plant_equals_the_python_loop(controller, trajectory, models) -> None:
    from pinuam.sim.full_plant import FullPlant

    ref, got = _full_pair(models[4], trajectory, FullPlant, controller=controller)
    assert got.meta.engine == "compiled" and got.meta.plant == "full"
    assert_same_full_run(ref, got)


@pytest.mark.parametrize(("ff", "friction"), [(True, 1.0), (False, 1.0), (True, 2.0)])
def test_full_plant_servo_friction_feed_forward_equal(ff, friction) -> None:
    """The hextilt (URDF damping and friction on every joint), with and without the
    servos' friction feed-forward (pinuam.actuation.servos), and with the plant's friction
    twice what the servos know."""
    from pinuam.sim.disturbances import ModelMismatch
    from pinuam.sim.full_plant import FullPlant

    hextilt = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    mis = ModelMismatch(friction=friction)
    runs = [pinuam.simulate(hextilt, "horizontal-line", "pseudoinverse", t_max=1.5, engine=e,
                            plant=FullPlant(servo_friction_ff=ff, mismatch=mis))
            for e in ("python", "compiled")]  # fmt: skip
    assert runs[1].meta.engine == "compiled"
    assert_same_full_run(*runs)
    assert runs[0].meta.plant_spec["servo_friction_ff"]["enabled"] is ff


def test_full_plant_disturbances_equal(models) -> None:
    """Gusty wind (drawn per physics step), seeded sensor noise and a heavier arm."""
    from pinuam.sim.disturbances import ModelMismatch, SensorNoise, Wind
    from pinuam.sim.full_plant import FullPlant

    def make():
        return FullPlant(
            wind=Wind((0.5, 0.0, 0.0), gust_std=0.5, gust_tau=0.5, seed=4),
            noise=SensorNoise.preset("low", seed=3),
            mismatch=ModelMismatch(mass=1.1, cog=1.05),
        )

    # 3.4 s: from t = 3.5 s the arm passes near a singularity (cond(J J^T) above 1e4 at
    # row 1750; with the former LOCAL-twist integrator the gusts then saturated the
    # rotors); the IK's rates multiply the loops' last-bit differences (numpy's and
    # Eigen's products) by the condition number there, and the two runs part by
    # millimetres. Up to it they agree within FULL_TOL, row by row; the saturated
    # allocation is compared by the next test.
    ref, got = _full_pair(models[4], "circle", make, controller="nullspace", t_max=3.4)
    from pinuam.control.objectives import step_kinematics

    cond = [
        np.linalg.cond(J @ J.T)
        for J in (step_kinematics(models[4], q, task_axes=(0, 2)).B_J_task for q in ref.q)
    ]
    assert max(cond) < 1e3  # a regular run: no near-singular passage
    assert np.abs(ref.extras["joint_rate_cmd"]).max() > 1.0  # the gusts move the arm
    assert_same_full_run(ref, got)
    m_ref, m_got = ref.metrics(), got.metrics()
    for name in ("max_translation_m", "max_rotation_rad", "max_ee_error_m"):
        assert getattr(m_got, name) == pytest.approx(getattr(m_ref, name), rel=1e-9), name
    assert np.abs(ref.W_p_B[-1] - ref.W_p_B[0]).max() > 0.1  # the wind did carry it


def test_full_plant_saturation_equal(models) -> None:
    """Saturated servos (torque and rate clipping) and rotors (the Python allocator)."""
    import dataclasses

    from pinuam.actuation.rotors import RotorSet, paper_default
    from pinuam.sim.full_plant import FullPlant

    uam = models[4]
    rs = paper_default(uam.m_total, uam.gravity)
    tight = 1.03 * uam.m_total * uam.gravity / len(rs)  # 3 % above hover: saturates
    weak = RotorSet(tuple(dataclasses.replace(r, thrust_max=tight) for r in rs.rotors))
    for make in (
        lambda: FullPlant(effort_limit=0.02),
        lambda: FullPlant(velocity_limit=0.05),
        lambda: FullPlant(rotors=weak),
    ):
        ref, got = _full_pair(uam, "circle", make, controller="nullspace", t_max=2.0)
        assert_same_full_run(ref, got)


def test_full_plant_early_stop_equal(models) -> None:
    from pinuam.sim.full_plant import FullPlant

    opts = SimOptions(t_max=6.0, stop=StopCriteria.workspace())
    for angle in (0.5, 3.0):
        ray = Ray(direction=angle)
        ref = pinuam.simulate(
            models[3], ray, plant=FullPlant(), options=opts.with_(engine="python")
        )
        got = pinuam.simulate(models[3], ray, plant=FullPlant(), options=opts)
        assert got.meta.engine == "compiled"
        assert_same_full_run(ref, got)


def test_a_model_edited_after_a_run_gets_a_new_compiled_loop() -> None:
    import pinocchio as pin

    uam = pinuam.UAM.planar(3)
    pinuam.simulate(uam, "circle", "nullspace", t_max=0.5)  # builds and caches the loop
    Y = uam.model.inertias[3]
    uam.model.inertias[3] = pin.Inertia(1.5 * Y.mass, Y.lever, Y.inertia)
    ref = pinuam.simulate(uam, "circle", "nullspace", t_max=0.5, engine="python")
    got = pinuam.simulate(uam, "circle", "nullspace", t_max=0.5, engine="compiled")
    assert_same_run(ref, got)


def test_the_compiled_cache_is_bounded_per_model() -> None:
    """A model edited again and again keeps at most CACHE_PER_MODEL loops (issue 20)."""
    import pinocchio as pin

    uam = pinuam.UAM.planar(3)
    Y = uam.model.inertias[3]
    for i in range(fast.CACHE_PER_MODEL + 8):
        uam.model.inertias[3] = pin.Inertia((1.0 + 0.01 * i) * Y.mass, Y.lever, Y.inertia)
        pinuam.simulate(uam, "circle", "nullspace", t_max=0.02, engine="compiled")
    assert len(fast._LOOPS[uam]) == fast.CACHE_PER_MODEL
    # the newest stays: the same model again reuses its loop
    before = dict(fast._LOOPS[uam])
    pinuam.simulate(uam, "circle", "nullspace", t_max=0.02, engine="compiled")
    assert dict(fast._LOOPS[uam]) == before


# ---------------------------------------------------------------------- review findings
def test_threads_sharing_one_model_get_their_own_results() -> None:
    """Dask runs tasks in threads: one compiled loop serves them one at a time."""
    from concurrent.futures import ThreadPoolExecutor

    uam = pinuam.UAM.planar(4)
    trajs = ["circle", "horizontal-line", "tilted-line", "circle"] * 2

    def run(t, engine="compiled"):
        return pinuam.simulate(uam, t, "nullspace", t_max=2.0, engine=engine)

    refs = [run(t, "python") for t in trajs]
    with ThreadPoolExecutor(4) as ex:
        got = list(ex.map(run, trajs))
    for a, b in zip(refs, got, strict=True):
        assert_same_run(a, b)


def test_batch_plants_are_made_per_run(models) -> None:
    from pinuam.sim import PaperPlant, RunSpec
    from pinuam.sim.full_plant import FullPlant

    with pytest.raises(ParameterError, match="RunSpec.plant must be 'paper', 'full' or a function"):
        RunSpec(plant=PaperPlant())
    with pytest.raises(ParameterError, match="RunSpec.plant must be"):
        pinuam.simulate_batch(models[4], ["circle"], plant=FullPlant())  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="made a int, not a Plant"):
        pinuam.simulate_runs(models[4], [RunSpec(plant=lambda: 3)])  # type: ignore[arg-type,return-value]
    opts = SimOptions(t_max=1.0)
    names = ["circle", "horizontal-line"]
    batch = pinuam.simulate_batch(models[4], names, "nullspace", options=opts, plant=FullPlant)
    for name, got in zip(names, batch, strict=True):
        ref = pinuam.simulate(
            models[4], name, "nullspace", plant="full", t_max=1.0, engine="python"
        )
        assert got.meta.plant == "full"
        assert_same_full_run(ref, got)


def test_armature_is_part_of_the_compiled_model() -> None:
    uam = pinuam.UAM.planar(3)
    uam.model.armature[6:] = 0.01
    for plant in ("paper", "full"):
        ref = pinuam.simulate(uam, "circle", "nullspace", t_max=1.0, plant=plant, engine="python")
        got = pinuam.simulate(uam, "circle", "nullspace", t_max=1.0, plant=plant, engine="compiled")
        if plant == "full":  # assert_same_full_run says why
            assert_same_run(ref, got, FULL_TOL)
        else:
            assert_same_run(ref, got)


def test_a_stop_raised_by_a_plant_callback_is_a_stop_reason(models, monkeypatch) -> None:
    """A StopSimulation from the wind (a Python callback of the compiled loop) stops both."""
    from pinuam.errors import StopSimulation
    from pinuam.sim.disturbances import Wind, WindProcess
    from pinuam.sim.full_plant import FullPlant

    original = WindProcess.step
    calls = {"n": 0}

    def step(self):
        calls["n"] += 1
        if calls["n"] == 40:
            raise StopSimulation("the wind says stop", pinuam.StopReason.DIVERGED)
        return original(self)

    monkeypatch.setattr(WindProcess, "step", step)
    out = []
    for engine in ("python", "compiled"):
        calls["n"] = 0
        plant = FullPlant(wind=Wind((0.5, 0.0, 0.0), gust_std=0.3, seed=1))
        out.append(pinuam.simulate(models[4], "circle", plant=plant, t_max=1.0, engine=engine))
    assert out[0].stop_reason == "diverged" and out[0].n_steps < 30
    assert_same_full_run(*out)


@pytest.mark.parametrize("eq17", ["full", "no-omega", "no-rotation", "no-base"])
def test_eq17_variants_with_feedback_on_four_joints_equal(eq17, models) -> None:
    kw = {"t_max": 3.0, "eq17": eq17, "ee_gain": 5.0}
    ref = pinuam.simulate(models[4], "circle", "nullspace", engine="python", **kw)
    got = pinuam.simulate(models[4], "circle", "nullspace", engine="compiled", **kw)
    assert_same_run(ref, got)


def test_one_axis_task_equal(models) -> None:
    kw = {"t_max": 3.0, "task_axes": (0,)}
    ref = pinuam.simulate(models[3], "circle", "nullspace", engine="python", **kw)
    got = pinuam.simulate(models[3], "circle", "nullspace", engine="compiled", **kw)
    assert_same_run(ref, got)


def test_a_full_plant_run_stopped_at_row_0_is_a_result(models) -> None:
    from pinuam.sim.disturbances import SensorNoise
    from pinuam.sim.full_plant import FullPlant

    opts = SimOptions(t_max=2.0, stop=StopCriteria.workspace())
    out = []
    for engine in ("python", "compiled"):
        plant = FullPlant(noise=SensorNoise.preset("high", seed=2))
        out.append(pinuam.simulate(models[4], Ray(direction=1.0), plant=plant,
                                   options=opts.with_(engine=engine)))  # fmt: skip
    assert out[0].n_steps == 0 and out[0].stop_reason == "ee_error"
    assert_same_full_run(*out)


def test_headers_of_another_pinocchio_fall_back(models, monkeypatch) -> None:
    monkeypatch.setattr(fast.pin, "__version__", "0.0.1")
    assert pinuam.simulate(models[3], "circle", t_max=0.1).meta.engine == "python"
    with pytest.raises(ParameterError, match="built with Pinocchio .* headers and Pinocchio 0.0.1"):
        pinuam.simulate(models[3], "circle", t_max=0.1, engine="compiled")
