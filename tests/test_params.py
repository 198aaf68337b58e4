"""PaperParams: unspecified principal inertias follow the documented rules."""

from __future__ import annotations

import json
import pickle

import pytest

from pinuam import PaperParams, ParameterError
from pinuam.params import LINK_RADIUS


def test_defaults_are_table_1_exactly():
    p = PaperParams()
    assert (p.I_uav_xx, p.I_uav_yy, p.I_uav_zz) == (0.4097, 0.4097, 0.8194)
    assert (p.I_link_xx, p.I_link_yy, p.I_link_zz) == (2.99e-4, 2.99e-4, 1.25e-4)
    assert all(isinstance(getattr(p, n), float) for n in p.derived_inertias)


def test_uav_inertias_follow_the_given_yy():
    p = PaperParams(I_uav_yy=0.25)  # used to fail the triangle inequality
    assert p.I_uav_xx == 0.25 and p.I_uav_zz == 0.5


def test_uav_explicit_values_are_respected():
    p = PaperParams(I_uav_yy=0.25, I_uav_xx=0.3)
    assert p.I_uav_xx == 0.3 and p.I_uav_zz == pytest.approx(0.55)  # I_zz = I_xx + I_yy
    p = PaperParams(I_uav_yy=0.25, I_uav_xx=0.2, I_uav_zz=0.4)
    assert (p.I_uav_xx, p.I_uav_yy, p.I_uav_zz) == (0.2, 0.25, 0.4)
    assert p.derived_inertias == ("I_link_xx", "I_link_zz")


def test_link_inertias_follow_the_given_values():
    p = PaperParams(I_link_yy=4e-4)
    assert p.I_link_xx == 4e-4 and p.I_link_zz == 1.25e-4
    # the axial moment is a solid cylinder of radius 20 mm: m r^2 / 2
    p = PaperParams(m_link=1.0)
    assert p.I_link_zz == pytest.approx(1.0 * LINK_RADIUS**2 / 2) == pytest.approx(2e-4)
    p = PaperParams(I_link_yy=4e-4, I_link_xx=3e-4, I_link_zz=2e-4)
    assert (p.I_link_xx, p.I_link_yy, p.I_link_zz) == (3e-4, 4e-4, 2e-4)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"I_uav_xx": 0.1, "I_uav_yy": 0.1, "I_uav_zz": 0.5}, "UAV principal inertias"),
        ({"I_uav_zz": 5.0}, "derived: I_uav_xx"),
        ({"I_link_xx": 1e-4, "I_link_yy": 1e-4, "I_link_zz": 5e-4}, "link principal inertias"),
        ({"I_link_yy": 1e-5}, "derived: I_link_xx, I_link_zz"),
        ({"I_uav_yy": -0.1}, "I_uav_yy"),  # named as given, not as the derived I_uav_xx
        ({"I_link_xx": "heavy"}, "I_link_xx"),
    ],
)
def test_a_bad_triple_raises_a_one_line_error(kwargs, word):
    with pytest.raises(ParameterError) as exc:
        PaperParams(**kwargs)
    msg = str(exc.value)
    assert word in msg and "\n" not in msg
    if "principal" in word:
        assert "triangle inequality" in msg


@pytest.mark.parametrize(
    "p",
    [PaperParams(), PaperParams(I_uav_yy=0.25), PaperParams(n_dof=3, I_link_xx=3e-4, m_link=0.9)],
)
def test_to_dict_and_with_round_trip(p):
    d = p.to_dict()
    assert all(isinstance(v, (int, float)) for v in d.values())
    assert PaperParams(**json.loads(json.dumps(d))) == p
    assert p.with_() == p
    assert pickle.loads(pickle.dumps(p)) == p


def test_with_rederives_only_what_was_derived():
    assert PaperParams().with_(I_uav_yy=0.25) == PaperParams(I_uav_yy=0.25)
    assert PaperParams().with_(m_link=1.0).I_link_zz == pytest.approx(2e-4)
    kept = PaperParams(I_uav_xx=0.3).with_(I_uav_yy=0.25)
    assert kept.I_uav_xx == 0.3 and kept.I_uav_zz == pytest.approx(0.55)
    # a derived value can be pinned by with_ too
    assert PaperParams(I_uav_yy=0.25).with_(I_uav_zz=0.45).I_uav_zz == 0.45


def test_params_stay_frozen():
    p = PaperParams(I_uav_yy=0.25)
    with pytest.raises(AttributeError):
        p.I_uav_xx = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs",
    [{"m_uav": 1e300}, {"l_link": 2e12, "a_link_cog": 0.1}, {"x0": -1e13}, {"I_uav_yy": 1e13}],
)
def test_absurd_magnitudes_are_refused(kwargs):
    with pytest.raises(ParameterError, match="MAX_MAGNITUDE") as info:
        PaperParams(**kwargs)
    assert "\n" not in str(info.value) and next(iter(kwargs)) in str(info.value)


def test_absurd_gains_are_refused():
    from pinuam import PIDGains

    assert PIDGains(1e6, 0.0, 0.0).kP == 1e6
    with pytest.raises(ParameterError, match="kD.*MAX_MAGNITUDE"):
        PIDGains(1.0, 1e300, 0.0)


def test_the_magnitude_bound_is_read_when_checked(monkeypatch):
    from pinuam import params

    monkeypatch.setattr(params, "MAX_MAGNITUDE", 4.0)
    with pytest.raises(ParameterError, match="m_uav"):
        PaperParams()  # 4.2 kg
    monkeypatch.setattr(params, "MAX_MAGNITUDE", 1e12)
    assert PaperParams().m_uav == 4.2
