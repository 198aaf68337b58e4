"""Seeded URDF fuzzing: every mutated URDF loads as the robot it declares, or is refused.

The generated planar UAMs, example-robot-data's hextilt and Borinot and a composed
Iris + SO-101 are mutated (bad masses, inertias, origins, limits, axes, missing tags,
a ``world`` root, binary bytes, truncated XML; and harmless rewrites). Each mutant is
loaded with :meth:`pinuam.UAM.from_urdf` and must either

* raise a one-line :class:`~pinuam.errors.PinuamError` (a ``ModelError``), naming the
  link or joint when the mutation targets one, or
* load as the robot the URDF declares: total mass, CoM, rotational inertia and every
  link's placement at ``q = 0`` computed here from the XML (an oracle independent of
  pinuam and Pinocchio), and the joint limits as written. A harmless rewrite must load
  as the *original* robot, joint-space inertia at a bent posture included.

Nothing else is allowed: no other exception, no silently different robot, no hang
(``faulthandler`` ends the run after 120 s).
"""

from __future__ import annotations

import copy
import faulthandler
import math
import random
import re
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pinuam import UAM
from pinuam.capture import captured_stderr
from pinuam.cli import main
from pinuam.errors import ModelError, PinuamError
from pinuam.urdf import planar_uam_urdf

REPO = Path(__file__).resolve().parents[1]
SEED = 20
REFUSE, SAME, EITHER = "refuse", "same", "either"
BAD_NUMBERS = ("nan", "NaN", "inf", "-inf", "abc", "", "1.0.0", "1_0", "0x1", "1e400", "1,5")


@dataclass(frozen=True)
class Case:
    """One mutant: its bytes, what must happen, and a name the error must contain."""

    base: str
    what: str
    data: bytes
    expect: str
    needle: str | None = None


@dataclass(frozen=True)
class Base:
    """A valid URDF to mutate and its end-effector frame."""

    name: str
    text: str
    ee: str


# ---------------------------------------------------------------------- the oracle
def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: ``R = Rz(y) Ry(p) Rx(r)``."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _pose(el: ET.Element | None) -> np.ndarray:
    """The 4x4 transform of an ``<origin>`` (identity when absent)."""
    T = np.eye(4)
    if el is not None:
        T[:3, :3] = _rpy(*(float(x) for x in el.get("rpy", "0 0 0").split()))
        T[:3, 3] = [float(x) for x in el.get("xyz", "0 0 0").split()]
    return T


def declared(text: str) -> dict:
    """What the URDF says, computed from its XML alone at ``q = 0``, root at the origin.

    Returns:
        ``placements`` (link -> 4x4), ``mass``, ``com``, ``inertia`` (about the CoM, root
        axes) and ``limits`` (movable joint -> (lower, upper)).
    """
    robot = ET.fromstring(text)
    joints = robot.findall("joint")
    child_of = {j.find("child").get("link"): j for j in joints}
    links = {el.get("name"): el for el in robot.findall("link")}
    placements: dict[str, np.ndarray] = {}

    def place(name: str) -> np.ndarray:
        if name not in placements:
            j = child_of.get(name)
            T = (
                np.eye(4)
                if j is None
                else place(j.find("parent").get("link")) @ _pose(j.find("origin"))
            )
            placements[name] = T
        return placements[name]

    mass, first, I_O = 0.0, np.zeros(3), np.zeros((3, 3))
    for name, link in links.items():
        T = place(name)
        inertial = link.find("inertial")
        if inertial is None:
            continue
        m = float(inertial.find("mass").get("value"))
        Ti = T @ _pose(inertial.find("origin"))
        g = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        I = np.array(
            [
                [g["ixx"], g["ixy"], g["ixz"]],
                [g["ixy"], g["iyy"], g["iyz"]],
                [g["ixz"], g["iyz"], g["izz"]],
            ]
        )
        c, R = Ti[:3, 3], Ti[:3, :3]
        mass += m
        first += m * c
        I_O += R @ I @ R.T + m * (c @ c * np.eye(3) - np.outer(c, c))
    com = first / mass
    limits = {}
    for j in joints:
        if j.get("type") in ("revolute", "prismatic"):
            lim = j.find("limit")
            limits[j.get("name")] = (float(lim.get("lower", "0")), float(lim.get("upper", "0")))
    return {
        "placements": placements,
        "mass": mass,
        "com": com,
        "inertia": I_O - mass * (com @ com * np.eye(3) - np.outer(com, com)),
        "limits": limits,
    }


def assert_is_declared(uam: UAM, text: str) -> None:
    """``uam`` is the robot ``text`` declares (masses, inertias, placements, limits)."""
    want = declared(text)
    model, data = uam.model, uam.data
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    total = pin.Inertia.Zero()
    for i in range(1, model.njoints):
        total += data.oMi[i].act(model.inertias[i])
    scale = max(want["mass"], 1e-9)
    assert total.mass == pytest.approx(want["mass"], rel=1e-9), "total mass"
    np.testing.assert_allclose(total.lever, want["com"], atol=1e-9, err_msg="CoM")
    tol = 1e-9 * max(np.abs(want["inertia"]).max(), 1e-12 * scale)
    np.testing.assert_allclose(total.inertia, want["inertia"], atol=tol, err_msg="inertia")
    for link, T in want["placements"].items():
        M = data.oMf[model.getFrameId(link, pin.FrameType.BODY)]
        np.testing.assert_allclose(M.homogeneous, T, atol=1e-9, err_msg=f"placement of {link}")
    for joint, (lo, up) in want["limits"].items():
        iq = model.joints[model.getJointId(joint)].idx_q
        assert (model.lowerPositionLimit[iq], model.upperPositionLimit[iq]) == pytest.approx(
            (lo, up)
        )


def _bent(uam: UAM) -> np.ndarray:
    """A fixed bent posture (no random draw: the same for the original and a mutant)."""
    return uam.configuration(0.3 * np.cos(np.arange(uam.n_dof) + 1.0))


# ---------------------------------------------------------------------- the bases
def _bases() -> list[Base]:
    """The URDFs mutated: generated, committed, example-robot-data and composed."""
    bases = [
        Base("planar2", planar_uam_urdf(n_dof=2), "ee"),
        Base("planar3-committed", (REPO / "urdf" / "uam_planar_3dof.urdf").read_text(), "ee"),
    ]
    try:
        from pinuam.compose import compose_parts
        from pinuam.robots import ROBOTS, robot_urdf_path

        for name in ("hextilt_flying_arm_5", "borinot_flying_arm_2"):
            bases.append(Base(name, robot_urdf_path(name).read_text(), ROBOTS[name].ee_frame))
        parts = compose_parts("iris", "so101", ((0, 0, -0.1), (math.pi, 0, 0)))
        bases.append(Base("iris+so101", parts.text, parts.ee_frame))
    except (ModelError, FileNotFoundError):  # example-robot-data not installed
        pass
    return bases


BASES = _bases()


# ---------------------------------------------------------------------- mutations
def _tostring(robot: ET.Element) -> bytes:
    return ET.tostring(robot, encoding="utf-8")


def _bomb(raw: bytes) -> bytes:
    """``raw`` with a robot name of 10^9 characters through nested entities (a billion laughs)."""
    ents = '<!ENTITY a0 "lol">' + "".join(
        f'<!ENTITY a{i} "{f"&a{i - 1};" * 10}">' for i in range(1, 10)
    )
    body = raw.split(b"?>", 1)[-1].replace(b'<robot name="', b'<robot name="&a9;', 1)
    return f'<?xml version="1.0"?><!DOCTYPE robot [{ents}]>'.encode() + body


class Mutator:
    """Mutations of one base URDF, drawn with a seeded generator."""

    def __init__(self, base: Base, rng: random.Random) -> None:
        self.base, self.rng = base, rng
        self.robot = ET.fromstring(base.text)

    def case(
        self, what: str, robot: ET.Element | bytes, expect: str, needle: str | None = None
    ) -> Case:
        data = robot if isinstance(robot, bytes) else _tostring(robot)
        return Case(self.base.name, what, data, expect, needle)

    def copy(self) -> ET.Element:
        return copy.deepcopy(self.robot)

    def pick(self, items: list, k: int) -> list:
        return self.rng.sample(items, min(k, len(items)))

    def massive_links(self) -> list[str]:
        """The links with a mass and a non-zero inertia tensor (not point masses)."""
        names = []
        for el in self.robot.findall("link"):
            mass, tensor = el.find("inertial/mass"), el.find("inertial/inertia")
            if mass is None or float(mass.get("value")) <= 0:
                continue
            if any(float(v) for v in tensor.attrib.values()):
                names.append(str(el.get("name")))
        return names

    def movable_joints(self) -> list[str]:
        return [
            str(j.get("name"))
            for j in self.robot.findall("joint")
            if j.get("type") in ("revolute", "prismatic") and j.find("limit") is not None
        ]

    def link(self, robot: ET.Element, name: str) -> ET.Element:
        return next(el for el in robot.findall("link") if el.get("name") == name)

    def joint(self, robot: ET.Element, name: str) -> ET.Element:
        return next(el for el in robot.findall("joint") if el.get("name") == name)

    # -------------------------------------------------------------- links
    def link_cases(self, name: str) -> Iterator[Case]:
        rng = self.rng
        for bad in rng.sample(BAD_NUMBERS, 3) + ["-0.5"]:
            r = self.copy()
            self.link(r, name).find("inertial/mass").set("value", bad)
            yield self.case(f"mass {bad!r}", r, REFUSE, name)
        for key in rng.sample(["ixx", "iyy", "izz", "ixy", "ixz", "iyz"], 2):
            r = self.copy()
            self.link(r, name).find("inertial/inertia").set(key, rng.choice(BAD_NUMBERS))
            yield self.case(f"inertia {key} garbage", r, REFUSE, name)
        r = self.copy()
        t = self.link(r, name).find("inertial/inertia")
        t.set("iyy", repr(-abs(float(t.get("iyy"))) - 1e-3))
        yield self.case("negative moment", r, REFUSE, name)
        r = self.copy()
        t = self.link(r, name).find("inertial/inertia")
        ixx, iyy = float(t.get("ixx")), float(t.get("iyy"))
        t.set("ixy", repr(2.0 * math.sqrt(abs(ixx * iyy)) + 1e-3))
        yield self.case("non-PD off-diagonal", r, REFUSE, name)
        r = self.copy()
        t = self.link(r, name).find("inertial/inertia")
        a = (
            abs(float(t.get("ixx"))) + abs(float(t.get("iyy"))) + abs(float(t.get("izz")))
        ) / 3 + 1e-6
        for key, value in (
            ("ixx", a),
            ("iyy", a),
            ("izz", 3 * a),
            ("ixy", 0),
            ("ixz", 0),
            ("iyz", 0),
        ):
            t.set(key, repr(float(value)))
        yield self.case("triangle inequality broken", r, REFUSE, name)
        r = self.copy()
        self.link(r, name).find("inertial/mass").set("value", "0")
        yield self.case("mass 0 with inertia", r, REFUSE, name)
        for attr in ("xyz", "rpy"):
            r = self.copy()
            inertial = self.link(r, name).find("inertial")
            origin = inertial.find("origin")
            if origin is None:
                origin = ET.SubElement(inertial, "origin")
            values = ["0", "0", "0"]
            values[rng.randrange(3)] = rng.choice(BAD_NUMBERS[:5])
            origin.set(attr, " ".join(values) if rng.random() < 0.8 else "0 0")
            yield self.case(f"inertial origin {attr} bad", r, REFUSE, name)
        for tag in ("mass", "inertia"):
            r = self.copy()
            inertial = self.link(r, name).find("inertial")
            inertial.remove(inertial.find(tag))
            yield self.case(f"no <{tag}>", r, REFUSE, name)
        yield from self.harmless_link(name)

    def harmless_link(self, name: str) -> Iterator[Case]:
        r = self.copy()
        m = self.link(r, name).find("inertial/mass")
        m.set("value", f"+{float(m.get('value')):.17e}")
        yield self.case("mass as +x.xxe-yy", r, SAME)
        r = self.copy()
        t = self.link(r, name).find("inertial/inertia")
        items = list(t.attrib.items())
        t.attrib.clear()
        for k, v in reversed(items):
            t.set(k, v)
        yield self.case("inertia attributes reordered", r, SAME)
        r = self.copy()
        t = self.link(r, name).find("inertial/inertia")
        t.set("izz", f" {t.get('izz')} ")  # urdfdom refuses spaces around a number
        yield self.case("inertia izz padded", r, REFUSE, name)
        r = self.copy()
        m = self.link(r, name).find("inertial/mass")
        m.set("value", repr(float(m.get("value")) * self.rng.uniform(0.5, 2.0)))
        yield self.case("mass scaled", r, EITHER)

    # -------------------------------------------------------------- joints
    def joint_cases(self, name: str) -> Iterator[Case]:
        rng = self.rng

        def limit(r: ET.Element) -> ET.Element:
            return self.joint(r, name).find("limit")

        r = self.copy()
        lim = limit(r)
        lo, up = lim.get("lower", "0"), lim.get("upper", "0")
        lim.set("lower", up)
        lim.set("upper", lo)
        yield self.case("limits swapped", r, REFUSE, name)
        r = self.copy()
        limit(r).set("upper", limit(r).get("lower", "0"))
        yield self.case("lower = upper", r, REFUSE, name)
        r = self.copy()
        for key in ("lower", "upper"):
            limit(r).attrib.pop(key, None)
        yield self.case("no lower nor upper", r, REFUSE, name)
        for key, bad in (("velocity", "-1"), ("effort", rng.choice(BAD_NUMBERS)), ("lower", "nan")):
            r = self.copy()
            limit(r).set(key, bad)
            yield self.case(f"limit {key} {bad!r}", r, REFUSE, name)
        for attr in ("xyz", "rpy"):
            r = self.copy()
            j = self.joint(r, name)
            origin = j.find("origin")
            if origin is None:
                origin = ET.SubElement(j, "origin")
            values = ["0", "0", "0"]
            values[rng.randrange(3)] = rng.choice(BAD_NUMBERS[:5])
            origin.set(attr, " ".join(values) if rng.random() < 0.8 else "1 2 3 4")
            yield self.case(f"joint origin {attr} bad", r, REFUSE, name)
        for bad in ("0 0 0", f"0 {rng.choice(BAD_NUMBERS[:5])} 1"):
            r = self.copy()
            j = self.joint(r, name)
            axis = j.find("axis") if j.find("axis") is not None else ET.SubElement(j, "axis")
            axis.set("xyz", bad)
            yield self.case(f"axis {bad!r}", r, REFUSE, name)
        r = self.copy()
        self.joint(r, name).set("type", rng.choice(["revolut", "hinge", ""]))
        yield self.case("joint type garbage", r, REFUSE, name)
        for tag in ("limit", "child", "parent"):
            r = self.copy()
            j = self.joint(r, name)
            j.remove(j.find(tag))
            yield self.case(f"joint without <{tag}>", r, REFUSE)
        r = self.copy()
        j = self.joint(r, name)
        axis = (
            j.find("axis") if j.find("axis") is not None else ET.SubElement(j, "axis", xyz="1 0 0")
        )
        axis.set("xyz", " ".join(repr(2.5 * float(x)) for x in axis.get("xyz").split()))
        yield self.case("axis scaled by 2.5 (normalised)", r, SAME)

    # -------------------------------------------------------------- the whole file
    def root_cases(self) -> Iterator[Case]:
        children = {j.find("child").get("link") for j in self.robot.findall("joint")}
        root = next(
            str(el.get("name"))
            for el in self.robot.findall("link")
            if el.get("name") not in children
        )
        for new in ("world", "World"):
            text = self.base.text.replace(f'"{root}"', f'"{new}"')
            yield self.case(f"root renamed {new}", text.encode(), REFUSE, new)
        r = self.copy()
        ET.SubElement(r, "link", name="world")
        j = ET.SubElement(r, "joint", name="world_to_base", type="fixed")
        ET.SubElement(j, "parent", link="world")
        ET.SubElement(j, "child", link=root)
        yield self.case("fixed to a world link", r, REFUSE, "world")

    def file_cases(self) -> Iterator[Case]:
        rng, raw = self.rng, self.base.text.encode()
        end = raw.rindex(b"</robot>")
        for _ in range(5):
            yield self.case("truncated", raw[: rng.randrange(1, end)], REFUSE)
        yield self.case("empty", b"", REFUSE)
        yield self.case("binary", bytes(rng.randrange(256) for _ in range(512)), REFUSE)
        yield self.case("PNG header", b"\x89PNG\r\n\x1a\n" + raw[:200], REFUSE)
        at = rng.randrange(len(raw) // 4, len(raw) // 2)
        yield self.case("0xff byte", raw[:at] + b"\xff\xfe" + raw[at:], REFUSE)
        yield self.case("latin-1 name", raw.replace(b'name="', b'name="\xe9', 1), REFUSE)
        yield self.case("NUL byte", raw[:at] + b"\x00" + raw[at:], REFUSE)
        yield self.case("entity-expansion bomb", _bomb(raw), REFUSE)
        yield self.case("not a robot", b"<sdf>" + raw.split(b"?>", 1)[-1] + b"</sdf>", REFUSE)
        r = self.copy()
        r.insert(0, ET.Comment(" a comment "))
        ET.SubElement(r, "gazebo", reference="x").append(ET.Element("link", name="not_a_link"))
        tr = ET.SubElement(r, "transmission", name="t")
        ET.SubElement(tr, "joint", name="some_joint")
        yield self.case("comment, gazebo and transmission blocks", r, SAME)
        massless = [el for el in r.findall("link") if el.find("inertial") is None]
        if massless:
            r = self.copy()
            inertial = ET.SubElement(self.link(r, str(massless[0].get("name"))), "inertial")
            ET.SubElement(inertial, "mass", value="0")
            ET.SubElement(
                inertial, "inertia", {k: "0" for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            )
            yield self.case("explicit massless inertial", r, SAME)
        yield from self.number_flips(6)

    def number_flips(self, k: int) -> Iterator[Case]:
        """One character of a numeric attribute replaced: refused, or loads as declared."""
        numeric = []
        for i, el in enumerate(self.robot.iter()):
            for key, value in el.attrib.items():
                try:
                    [float(x) for x in value.split()]
                except ValueError:
                    continue
                if value.strip():
                    numeric.append((i, key))
        for i, key in self.pick(numeric, k):
            r = self.copy()
            el = list(r.iter())[i]
            value = el.get(key)
            at = self.rng.randrange(len(value))
            el.set(key, value[:at] + self.rng.choice("0123456789.-+eEx ") + value[at + 1 :])
            yield self.case(f"{el.tag} {key} {value!r} -> {el.get(key)!r}", r, EITHER)

    def cases(self) -> Iterator[Case]:
        for name in self.pick(self.massive_links(), 3):
            yield from self.link_cases(name)
        for name in self.pick(self.movable_joints(), 2):
            yield from self.joint_cases(name)
        yield from self.root_cases()
        yield from self.file_cases()


def all_cases() -> list[Case]:
    rng = random.Random(SEED)
    return [c for base in BASES for c in Mutator(base, rng).cases()]


# ---------------------------------------------------------------------- the checks
@pytest.fixture()
def watchdog() -> Iterator[None]:
    """End the run with every thread's traceback if a load hangs."""
    faulthandler.dump_traceback_later(120, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()


def _load(case: Case, base: Base, path: Path) -> UAM | PinuamError:
    path.write_bytes(case.data)
    try:
        return UAM.from_urdf(path, base.ee)
    except PinuamError as exc:
        return exc


def test_every_mutant_is_refused_in_one_line_or_loads_as_declared(tmp_path, watchdog):
    cases = all_cases()
    assert len(cases) >= 300
    assert {c.expect for c in cases} == {REFUSE, SAME, EITHER}
    bases = {b.name: b for b in BASES}
    originals = {b.name: UAM.from_urdf(_write(tmp_path / "orig.urdf", b.text), b.ee) for b in BASES}
    slowest = 0.0
    for n, case in enumerate(cases):
        where = f"{case.base}: {case.what}"
        t0 = time.perf_counter()
        out = _load(case, bases[case.base], tmp_path / f"m{n}.urdf")
        slowest = max(slowest, time.perf_counter() - t0)
        if isinstance(out, PinuamError):
            msg = str(out)
            assert case.expect != SAME, f"{where}: a harmless rewrite was refused: {msg}"
            assert msg and "\n" not in msg and "\r" not in msg, f"{where}: {msg!r}"
            if case.needle is not None:
                assert case.needle in msg, (
                    f"{where}: the error does not name {case.needle!r}: {msg}"
                )
            continue
        assert case.expect != REFUSE, f"{where}: loaded {out!r} instead of a ModelError"
        assert_is_declared(out, case.data.decode())
        if case.expect == SAME:
            orig = originals[case.base]
            assert_is_declared(out, bases[case.base].text)
            q = _bent(orig)
            M0 = pin.crba(orig.model, orig.data, q)
            np.testing.assert_allclose(
                pin.crba(out.model, out.data, q), M0, atol=1e-12 * np.abs(M0).max()
            )
    assert slowest < 2.0, f"a load took {slowest:.2f} s"


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_the_mutants_are_seeded(tmp_path):
    first, second = all_cases(), all_cases()
    assert [c.data for c in first] == [c.data for c in second]


def test_the_oracle_sees_a_dropped_inertial():
    """The oracle is not blind: the issue's silently massless link differs from the URDF."""
    text = BASES[0].text
    with captured_stderr():  # urdfdom's message about the NaN
        model = pin.buildModelFromXML(
            text.replace('value="0.625"', 'value="nan"', 1), pin.JointModelFreeFlyer()
        )
    uam = UAM(model, text, "ee")  # what pinuam used to run: link_1 without its 0.625 kg
    with pytest.raises(AssertionError, match="total mass"):
        assert_is_declared(uam, text)


CLI_CASES = [
    ("mass nan", lambda t: t.replace('value="0.625"', 'value="nan"', 1), "link 'link_1'"),
    ("mass garbage", lambda t: t.replace('value="0.625"', 'value="0.6x"', 1), "link 'link_1'"),
    ("inertia not PD", lambda t: t.replace('ixy="0.0"', 'ixy="5.0"', 1), "not positive-definite"),
    (
        "limits swapped",
        lambda t: re.sub(r'lower="(.*?)" upper="(.*?)"', r'lower="\2" upper="\1"', t),
        "joint",
    ),
    ("world root", lambda t: t.replace('"uav"', '"world"'), "'world'"),
    ("truncated", lambda t: t[: len(t) // 2], "cannot load URDF"),
    ("binary", lambda t: "\udcff" + t, "not UTF-8"),
]


@pytest.mark.parametrize("what, mutate, needle", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_cli_info_refuses_in_one_line_with_exit_2(what, mutate, needle, tmp_path, capsys):
    path = tmp_path / "bad.urdf"
    path.write_bytes(mutate(planar_uam_urdf(n_dof=3)).encode("utf-8", "surrogateescape"))
    assert main(["info", "--urdf", str(path), "--ee", "ee"]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert cap.err.count("\n") == 1 and cap.err.endswith("\n"), cap.err
    assert cap.err.startswith("pinuam info: error: cannot load URDF"), cap.err
    assert needle in cap.err, cap.err
