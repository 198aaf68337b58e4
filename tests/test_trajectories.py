"""Trajectories: eq. 21-22 trapezoids, the paper's three paths, rays, waypoints."""

from __future__ import annotations

import numpy as np
import pytest

from pinuam import ParameterError, TrajectoryError
from pinuam.trajectories import (
    PAPER_STAGES,
    PAPER_TA,
    Circle,
    Ray,
    Waypoints,
    get_trajectory,
    horizontal_line,
    trapezoid,
)

t = np.linspace(0.0, 15.0, 15001)


def integrate(v, dt):
    return np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1])) * dt])


def test_trapezoid_covers_the_distance_with_derived_peak_speed():
    s, v = trapezoid(t, 0.1, 3.95, 0.79)
    assert s[-1] == pytest.approx(0.1)
    # v_max from displacement and duration (the paper's a_max = 0.4 is a typo for ~0.04)
    assert v.max() == pytest.approx(0.1 / (3.95 - 0.79))
    assert v.max() / 0.79 == pytest.approx(0.040, abs=1e-3)
    np.testing.assert_allclose(integrate(v, t[1] - t[0]), s, atol=1e-8)


@pytest.mark.parametrize("name", ["horizontal-line", "tilted-line", "circle"])
def test_paper_trajectories_are_consistent(name):
    tr = get_trajectory(name)
    assert tr.duration == pytest.approx(15.0)
    p, v = tr.sample(t)
    np.testing.assert_allclose(p[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(p[-1], 0.0, atol=1e-12)  # all three return to the start
    np.testing.assert_allclose(v[[0, -1]], 0.0, atol=1e-12)  # at rest at both ends
    for i in range(3):  # velocity is the derivative of position
        np.testing.assert_allclose(integrate(v[:, i], t[1] - t[0]), p[:, i], atol=1e-7)
    assert np.all(p[:, 1] == 0)  # in the xz plane


def test_horizontal_and_tilted_line_geometry():
    p, _ = horizontal_line().sample(t)
    assert p[:, 0].max() == pytest.approx(0.1) and p[:, 0].min() == pytest.approx(-0.1)
    assert np.all(p[:, 2] == 0)
    stage_ends = np.cumsum(PAPER_STAGES)
    p_end, _ = get_trajectory("tilted-line").sample(stage_ends)
    np.testing.assert_allclose(p_end[:, [0, 2]], [[0.1, -0.02], [-0.1, 0.02], [0, 0]], atol=1e-12)
    assert horizontal_line().ta == PAPER_TA


def test_circle_geometry_starts_at_the_bottom_and_goes_right():
    c = Circle()
    p, v = c.sample(t)
    centre = np.array([0.0, 0.0, 0.07])
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), 0.07, atol=1e-12)
    assert v[100, 0] > 0 and abs(v[100, 2]) < v[100, 0]  # first to the right
    assert p[:, 2].max() == pytest.approx(0.14)
    mid, _ = c.sample(np.array([7.5]))
    np.testing.assert_allclose(mid[0], [0, 0, 0.14], atol=1e-12)  # 2 stages: top at half time


def test_ray_accelerates_then_cruises():
    r = Ray(direction=np.pi / 2, ta=0.5, speed=0.04)
    p, v = r.sample(np.array([0.0, 0.25, 0.5, 10.0]))
    np.testing.assert_allclose(v[:, 2], [0, 0.02, 0.04, 0.04])
    assert p[-1, 2] == pytest.approx(0.5 * 0.04 * 0.5 + 0.04 * 9.5)
    assert r.duration == np.inf


def test_waypoints_2d_and_3d():
    w = Waypoints(np.array([[0.05, 0.0], [0.05, 0.05]]), (2.0, 2.0), ta=0.5)
    p, _ = w.sample(np.array([4.0]))
    np.testing.assert_allclose(p[0], [0.05, 0, 0.05])
    w3 = Waypoints(np.array([[0, 0, 0], [0.1, 0.1, 0.0]]), (3.0,), ta=0.5)
    assert w3.sample(np.array([3.0]))[0][0, 1] == pytest.approx(0.1)


@pytest.mark.parametrize(
    "make, word",
    [
        (lambda: get_trajectory("spiral"), "unknown trajectory"),
        (lambda: Waypoints(np.zeros((3, 3)) + 1, (1.0,)), "durations"),
        (lambda: Waypoints(np.array([[0.1, 0, 0]]), (1.0,), ta=0.6), "twice"),
        (lambda: Waypoints(np.array([[np.nan, 0, 0]]), (3.0,)), "finite"),
        (lambda: Circle(diameter=-1), "diameter"),
        (lambda: Ray(direction=[0, 0, 0]), "non-zero"),
        (lambda: Ray(direction=np.nan), "finite"),
        (lambda: Ray(direction=np.inf), "finite"),
        (lambda: Ray(direction="up"), "finite"),
        (lambda: Ray(direction=[np.nan, 0, 1]), "finite"),
        (lambda: Ray(direction=[1e308, 1e308, 0]), "finite"),
        (lambda: Ray(direction=[1, 0, 0, 0]), "3-vector"),
        (lambda: Ray(ta=1e300), "MAX_MAGNITUDE"),  # overflowed ta**2 in sample()
        (lambda: Ray(speed=1e300), "MAX_MAGNITUDE"),
        (lambda: Circle(diameter=1e300), "MAX_MAGNITUDE"),
        (lambda: Waypoints(np.array([[1e300, 0.0]]), (3.0,)), "MAX_MAGNITUDE"),
        (lambda: Waypoints(np.array([[0.1, 0.0]]), (3e12,)), "MAX_MAGNITUDE"),
    ],
)
def test_bad_trajectories(make, word):
    exc = {"diameter": ValueError, "MAX_MAGNITUDE": ParameterError}.get(word, TrajectoryError)
    with pytest.raises(exc, match=word) as info:
        make()
    assert "\n" not in str(info.value)


def test_a_ray_direction_is_a_unit_vector_in_w():
    assert np.allclose(Ray(direction=0.0).unit, [1, 0, 0])
    assert np.allclose(Ray(direction=[0, 2]).unit, [0, 0, 1])  # x, z
    assert np.allclose(Ray(direction=[0, 3, 4]).unit, [0, 0.6, 0.8])


def test_a_ray_with_a_non_finite_angle_never_reaches_the_loop(uam3):
    from pinuam import simulate

    with pytest.raises(TrajectoryError, match="finite"):
        simulate(uam3, Ray(direction=float("nan")), t_max=0.1)
