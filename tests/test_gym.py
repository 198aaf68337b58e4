import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from pinuam.gym import (  # noqa: E402
    ENV_ID,
    UAMTrackingEnv,
    make_vector_env,
    nullspace_policy,
    random_policy,
)

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_check_env():
    check_env(
        UAMTrackingEnv(4, "horizontal-line", t_max=0.5, init_noise=0.01), skip_render_check=True
    )


@pytest.mark.parametrize("action", [np.zeros(3), np.zeros((1, 4)), 0.0, [0.1] * 5, ["a"] * 4])
def test_an_action_of_the_wrong_shape_is_a_one_line_parameter_error(action):
    from pinuam.errors import ParameterError

    env = UAMTrackingEnv(4, "horizontal-line", t_max=0.2)
    env.reset(seed=0)
    with pytest.raises(ParameterError, match=r"action must .*shape \(4,\)") as info:
        env.step(action)
    assert "\n" not in str(info.value)
    assert env.run.k == 0  # refused before any step
    env.step(np.zeros(4, np.float32))
    assert env.run.k == env.frame_skip


def test_seeded_resets_repeat():
    env = UAMTrackingEnv(3, "circle", t_max=0.2, init_noise=0.02)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_options_and_registry():
    env = gym.make(ENV_ID, robot="planar-3", trajectory="horizontal-line", t_max=0.2)
    obs, info = env.reset(seed=0, options={"trajectory": "circle"})
    assert env.unwrapped.run.traj.name == "circle"
    assert obs.shape == env.observation_space.shape
    assert info["ee_error_m"] == pytest.approx(0.0, abs=1e-12)


def test_episode_truncates_at_the_end_and_nullspace_beats_random():
    def ret(policy_of):
        env = UAMTrackingEnv(4, "horizontal-line", t_max=2.0)
        pol = policy_of(env)
        obs, _ = env.reset(seed=0)
        env.action_space.seed(0)
        total, done = 0.0, False
        while not done:
            obs, r, term, trunc, info = env.step(pol(obs))
            total += r
            done = term or trunc
        return total, trunc, info

    ns, ns_trunc, info = ret(nullspace_policy)
    rnd, _, _ = ret(random_policy)
    assert ns_trunc and info["t"] == pytest.approx(2.0)
    assert info["ee_error_m"] < 1e-3
    assert ns > rnd


def test_vector_env():
    venv = make_vector_env(2, robot=4, t_max=0.1)
    obs, _ = venv.reset(seed=1)
    assert obs.shape == (2, venv.single_observation_space.shape[0])
    obs, r, term, trunc, _ = venv.step(venv.action_space.sample())
    assert r.shape == (2,) and not term.any()
    venv.close()


def test_example_rollout(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["gym_rollout.py", "--t-max", "2"])
    ns = runpy.run_path(str(ROOT / "examples" / "gym_rollout.py"), run_name="not_main")
    out = ns["main"](["--t-max", "2"])
    assert out["nullspace"]["return"] > out["random"]["return"]
    assert '"policy": "nullspace"' in capsys.readouterr().out
