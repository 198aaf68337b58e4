"""The aerial manipulator model: a Pinocchio model with a free-flyer root.

Conventions (used everywhere in pinuam):

* ``q`` (size ``nq``) is Pinocchio's configuration: ``[W_p_B (3), quaternion
  xyzw (4), q_arm (n)]`` — the base position and orientation in the inertial
  (world) frame W, then the arm joint angles [rad].
* ``v`` (size ``nv``) is Pinocchio's velocity: ``[B_v_B (3), B_omega_B (3),
  qd_arm (n)]``. The free-flyer part is the base twist in the LOCAL base
  frame B (body axes), *not* the paper's inertial ``x_b`` rates.
* The base frame B has its origin at the base body's origin, which for the
  generated planar UAM is the UAV CoG (z up, x right, y along the joint axes).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .capture import captured_stderr, first_message
from .compose import Mount, compose_parts, mass_budget
from .enums import StrEnum
from .errors import ModelError, ParameterError
from .params import GRAVITY, PaperParams
from .robots import package_dirs, robot_spec, robot_urdf_path
from .urdf import planar_uam_urdf
from .validation import check_robot, parse_urdf, read_urdf_text

__all__ = ["UAM", "ModelKind", "ModelSpec"]


class ModelKind(StrEnum):
    """Where a UAM model comes from."""

    GENERATED = "generated"  #: the planar UAM of Table 1 (:meth:`UAM.planar`)
    EXAMPLE_ROBOT_DATA = "example-robot-data"  #: a robot shipped by example-robot-data
    URDF = "urdf"  #: any URDF text


@dataclass(frozen=True)
class ModelSpec:
    """What a :class:`UAM` is rebuilt from (worker processes, viewers, saved results).

    Pinocchio's models do not pickle; a spec does, and round-trips through JSON.

    Attributes:
        kind: The source (:class:`ModelKind`).
        name: Display name of the model.
        ee_frame: End-effector frame.
        params: Table 1 parameters of a generated planar UAM.
        robot: example-robot-data name.
        urdf_text: URDF text of a model loaded from a file (``None`` for the others,
            which rebuild from ``params`` or ``robot``).
        is_planar: The model moves in the body xz plane only.
        package_dirs: Folders that resolve ``package://`` mesh URIs.
        source: Human-readable provenance (a path, ``example-robot-data:NAME``).
    """

    kind: ModelKind
    name: str
    ee_frame: str
    params: PaperParams | None = None
    robot: str | None = None
    urdf_text: str | None = field(default=None, repr=False)
    is_planar: bool = False
    package_dirs: tuple[str, ...] = ()
    source: str = ""

    def build(self) -> UAM:
        """The UAM this spec describes.

        Raises:
            ModelError: the spec is incomplete for its kind, or its URDF does not load.
        """
        if self.kind is ModelKind.GENERATED:
            if self.params is None:
                raise ModelError(f"{self.name}: a generated model spec needs its params")
            return UAM.planar(self.params.n_dof, self.params)
        if self.kind is ModelKind.EXAMPLE_ROBOT_DATA:
            return UAM.from_example_robot_data(str(self.robot), self.ee_frame)
        if not self.urdf_text:
            raise ModelError(f"{self.name}: a URDF model spec needs its URDF text")
        model = _build_model(self.urdf_text, self.name)
        model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
        return UAM(
            model,
            self.urdf_text,
            self.ee_frame,
            name=self.name,
            planar=self.is_planar,
            package_dirs=list(self.package_dirs),
            source=self.source,
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (:meth:`from_dict` reads it back)."""
        return {
            "kind": str(self.kind),
            "name": self.name,
            "ee_frame": self.ee_frame,
            "params": self.params.to_dict() if self.params is not None else None,
            "robot": self.robot,
            "urdf_text": self.urdf_text,
            "is_planar": self.is_planar,
            "package_dirs": list(self.package_dirs),
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ModelSpec:
        """The spec of :meth:`to_dict`.

        Raises:
            ModelError: unknown kind or missing keys.
        """
        try:
            params = d.get("params")
            return cls(
                kind=ModelKind(d["kind"]),
                name=str(d["name"]),
                ee_frame=str(d["ee_frame"]),
                params=PaperParams(**params) if params else None,
                robot=d.get("robot"),
                urdf_text=d.get("urdf_text"),
                is_planar=bool(d.get("is_planar", False)),
                package_dirs=tuple(d.get("package_dirs") or ()),
                source=str(d.get("source", "")),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelError(f"not a model spec ({type(exc).__name__}: {exc})") from None

    def key(self) -> str:
        """A stable digest of the spec (a cache key)."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


class UAM:
    """An unmanned aerial manipulator: a floating base (the UAV) carrying a serial arm.

    Build one with :meth:`planar`, :meth:`from_urdf` or
    :meth:`from_example_robot_data`; the constructor itself takes an already
    loaded Pinocchio model.

    Attributes:
        model: Pinocchio model, root joint ``JointModelFreeFlyer`` (joint id 1).
        data: A Pinocchio data for ``model`` (not thread-safe: one per thread).
        urdf_text: The URDF XML the model was built from (ships to worker processes).
        name: Human-readable name.
        ee_frame: Name of the end-effector frame.
        ee_frame_id: Its Pinocchio frame id.
        arm_joint_ids: Pinocchio joint ids of the arm chain, base to tip.
        arm_root_joint: The first arm joint (its subtree is the arm).
        n_dof: Number of arm joints.
        params: The :class:`PaperParams` for a generated planar UAM, else ``None``.
        is_planar: True when the model moves in the body xz plane only (generated UAMs).

    Args:
        model: Pinocchio model with a ``JointModelFreeFlyer`` root and one serial arm of
            1-DoF joints.
        urdf_text: The URDF XML of ``model``.
        ee_frame: Name of the end-effector frame.
        name: Display name.
        params: The :class:`PaperParams` of a generated planar UAM.
        planar: The model moves in the body xz plane only.
        package_dirs: Folders that resolve ``package://`` mesh URIs.
        source: Human-readable provenance (a path, ``example-robot-data:NAME``).

    Raises:
        ModelError: ``model`` is not a UAM (root joint, EE frame, arm chain, masses).
    """

    #: Pinocchio joint id of the free-flyer root (the UAV base).
    BASE_JOINT_ID = 1

    def __init__(
        self,
        model: pin.Model,
        urdf_text: str,
        ee_frame: str,
        *,
        name: str = "uam",
        params: PaperParams | None = None,
        planar: bool = False,
        package_dirs: list[str] | None = None,
        source: str = "",
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.urdf_text = urdf_text
        self.name = name
        self.params = params
        self.is_planar = bool(planar)
        self.package_dirs = list(package_dirs or [])
        self.source = source
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ModelError(f"{name}: the root joint must be a JointModelFreeFlyer")
        if not model.existFrame(ee_frame):
            names = [f.name for f in model.frames if f.type != pin.FrameType.JOINT]
            raise ModelError(f"{name}: no frame named {ee_frame!r}; frames: {', '.join(names[1:])}")
        self.ee_frame = ee_frame
        self.ee_frame_id = model.getFrameId(ee_frame)
        chain = _arm_chain(model, self.ee_frame_id, name, ee_frame, self.BASE_JOINT_ID)
        self.arm_joint_ids = tuple(chain)
        self.arm_root_joint = chain[0]
        self.n_dof = len(chain)
        self.arm_q_index = np.array([model.joints[j].idx_q for j in chain])
        self.arm_v_index = np.array([model.joints[j].idx_v for j in chain])
        # contiguity lets the hot loop slice instead of fancy-index
        if not np.array_equal(self.arm_v_index, np.arange(6, 6 + self.n_dof)):
            raise ModelError(f"{name}: arm joints must be the only joints after the base")
        _check_body_masses(model, name)
        #: Name of the URDF link that is the base body (the UAV).
        self.base_link = next(
            f.name
            for f in model.frames
            if f.type == pin.FrameType.BODY and f.parentJoint == self.BASE_JOINT_ID
        )
        self.base_frame_id = model.getFrameId(self.base_link)
        if self.m_base <= 0:
            raise ModelError(f"{name}: the base body has no mass ({self.m_base} kg)")
        if self.m_man <= 0:
            raise ModelError(f"{name}: the arm has no mass; the CoG objective is undefined")
        #: CoG of the base body (UAV with everything rigidly fixed to it) in B [m].
        self.B_p_CoGbase = np.array(model.inertias[self.BASE_JOINT_ID].lever, dtype=float)
        self.gravity = float(np.linalg.norm(model.gravity.linear))
        self._set_joint_limits()

    # masses are read from ``model`` on every access: an edit of its inertias is never stale
    @property
    def m_base(self) -> float:
        """Mass of the base body (the UAV with what is rigidly fixed to it) [kg]."""
        return float(self.model.inertias[self.BASE_JOINT_ID].mass)

    @property
    def m_man(self) -> float:
        """Mass of the arm, the sum of its links' masses [kg] (the paper's m_man)."""
        inertias = self.model.inertias
        return float(sum(inertias[j].mass for j in self.arm_joint_ids))

    @property
    def m_total(self) -> float:
        """Total mass ``m_base + m_man`` [kg] (the paper's m_T)."""
        return self.m_base + self.m_man

    def _set_joint_limits(self) -> None:
        """Read the arm's joint position and speed limits from the model (inf where absent)."""
        model = self.model
        lower = model.lowerPositionLimit[self.arm_q_index]
        upper = model.upperPositionLimit[self.arm_q_index]
        #: Joint position limits [rad] from the URDF (+-inf where absent).
        self.q_lower = np.where(np.isfinite(lower) & (lower > -1e10), lower, -np.inf)
        self.q_upper = np.where(np.isfinite(upper) & (upper < 1e10), upper, np.inf)
        vmax = model.velocityLimit[self.arm_v_index]
        #: Joint speed limits [rad/s] from the URDF (inf where absent).
        self.qd_limit = np.where(np.isfinite(vmax) & (vmax > 0) & (vmax < 1e10), vmax, np.inf)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def planar(cls, n_dof: int | None = None, params: PaperParams | None = None) -> UAM:
        """The generated planar UAM of Table 1 with ``n_dof`` arm joints.

        Args:
            n_dof: Number of arm joints (>= 2); default ``params.n_dof``, else 4.
            params: Parameters; defaults to Table 1.

        Raises:
            ParameterError: ``n_dof`` and ``params.n_dof`` are both given and differ.
        """
        if params is None:
            p = PaperParams() if n_dof is None else PaperParams(n_dof=n_dof)
        elif n_dof is not None and n_dof != params.n_dof:
            raise ParameterError(
                f"n_dof = {n_dof} conflicts with params.n_dof = {params.n_dof}; give one of them"
            )
        else:
            p = params
        text = planar_uam_urdf(p)
        model = _build_model(text, f"planar {p.n_dof}-DOF UAM")
        model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
        return cls(
            model,
            text,
            "ee",
            name=f"planar-{p.n_dof}dof",
            params=p,
            planar=True,
            source="generated",
        )

    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike[str],
        ee_frame: str,
        *,
        package_dirs: list[str] | None = None,
        name: str | None = None,
        planar: bool = False,
    ) -> UAM:
        """Load any URDF with a free-flyer root; its root link becomes the UAV base.

        Args:
            path: URDF file.
            ee_frame: Name of the end-effector frame (a link or joint name).
            package_dirs: Folders that resolve ``package://`` mesh URIs.
            name: Display name; defaults to the file stem.
            planar: Declare that the arm moves in the base xz plane (2D task).

        Raises:
            FileNotFoundError: ``path`` does not exist.
            ModelError: the URDF cannot be parsed or is not a UAM (see :class:`UAM`).
        """
        path = Path(path)
        text = read_urdf_text(path)
        model = _build_model(text, str(path))
        model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
        return cls(
            model,
            text,
            ee_frame,
            name=name or path.stem,
            planar=planar,
            package_dirs=package_dirs or [str(path.parent)],
            source=str(path),
        )

    @classmethod
    def from_example_robot_data(cls, name: str, ee_frame: str | None = None) -> UAM:
        """One of the aerial manipulators shipped by example-robot-data.

        Args:
            name: ``"hextilt_flying_arm_5"`` or ``"borinot_flying_arm_2"``.
            ee_frame: Overrides the robot's default end-effector frame.

        Raises:
            ModelError: unknown robot name.
        """
        spec = robot_spec(name)
        path = robot_urdf_path(name)
        text = read_urdf_text(path)
        model = _build_model(text, str(path))
        model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
        return cls(
            model,
            text,
            ee_frame or spec.ee_frame,
            name=name,
            planar=False,
            package_dirs=package_dirs(),
            source=f"example-robot-data:{name}",
        )

    @classmethod
    def compose(
        cls,
        base: str | os.PathLike[str],
        arm: str | os.PathLike[str],
        mount: Mount,
        *,
        ee_frame: str | None = None,
        name: str | None = None,
        max_thrust_N: float | None = None,
    ) -> UAM:
        """A UAM made of a multirotor ``base`` and an ``arm`` fixed under it at ``mount``.

        Example: ``UAM.compose("iris", "so101", ((0, 0, -0.1), (math.pi, 0, 0)))`` hangs
        the SO-101 0.1 m below the Iris, its z axis pointing down. The two URDFs are
        merged into one (:func:`pinuam.compose.compose_parts`; the arm's names prefixed,
        its joints off the base-to-EE chain locked): the same model as Pinocchio's
        ``appendModel`` gives (a test checks it), with URDF text to rebuild from.

        Args:
            base: A name of :data:`pinuam.compose.BASES` or a URDF path (its root link
                is the UAV body).
            arm: A name of :data:`pinuam.compose.ARMS` or a URDF path.
            mount: Arm root placement in the base frame B: a ``pin.SE3`` or
                ``(xyz [m], rpy [rad])``.
            ee_frame: End-effector frame of the arm (un-prefixed); default the arm's.
            name: Display name; default ``"{base}+{arm}"``.
            max_thrust_N: The rotors' total thrust [N]: checked by
                :func:`pinuam.compose.mass_budget` (thrust-to-weight at least 1.5).

        Raises:
            ModelError: an unknown part, a URDF without one root, a bad mount or EE frame.
            ParameterError: the rotors cannot lift the UAM with the margin.
        """
        parts = compose_parts(base, arm, mount, ee_frame=ee_frame, name=name)
        model = _build_model(parts.text, parts.name)
        model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
        uam = cls(model, parts.text, parts.ee_frame, name=parts.name,
                  package_dirs=parts.package_dirs, source=parts.source)  # fmt: skip
        if max_thrust_N is not None:
            mass_budget(uam, max_thrust_N, uam.gravity)
        return uam

    @classmethod
    def from_spec(cls, spec: ModelSpec | dict[str, Any]) -> UAM:
        """Rebuild a UAM from its :class:`ModelSpec` (or that spec's :meth:`~ModelSpec.to_dict`)."""
        if isinstance(spec, dict):
            spec = ModelSpec.from_dict(spec)
        return spec.build()

    def spec(self) -> ModelSpec:
        """The :class:`ModelSpec` from which :meth:`from_spec` rebuilds this UAM."""
        if self.params is not None:
            kind, robot, text = ModelKind.GENERATED, None, None
        elif self.source.startswith("example-robot-data:"):
            kind, robot, text = ModelKind.EXAMPLE_ROBOT_DATA, self.source.split(":", 1)[1], None
        else:
            kind, robot, text = ModelKind.URDF, None, self.urdf_text
        return ModelSpec(
            kind=kind,
            name=self.name,
            ee_frame=self.ee_frame,
            params=self.params,
            robot=robot,
            urdf_text=text,
            is_planar=self.is_planar,
            package_dirs=tuple(self.package_dirs),
            source=self.source,
        )

    # ------------------------------------------------------------------ geometry
    @cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry (meshes resolved through :attr:`package_dirs`)."""
        with captured_stderr() as err:
            try:
                return pin.buildGeomFromUrdfString(
                    self.model, self.urdf_text, pin.GeometryType.VISUAL,
                    package_dirs=self.package_dirs,
                )  # fmt: skip
            except (RuntimeError, ValueError) as exc:
                reason = _first_line(exc)
        raise ModelError(
            f"{self.name}: cannot load the visual geometry: {first_message(err.text) or reason}"
        )

    # ------------------------------------------------------------------ configurations
    def configuration(
        self,
        q_arm: np.ndarray | Sequence[float],
        W_p_B: np.ndarray | Sequence[float] = (0.0, 0.0, 0.0),
        W_R_B: np.ndarray | None = None,
    ) -> np.ndarray:
        """Full Pinocchio configuration from the base pose (world) and arm angles [rad]."""
        q_arm = np.asarray(q_arm, dtype=float).reshape(-1)
        if q_arm.size != self.n_dof:
            raise ModelError(f"{self.name}: expected {self.n_dof} joint angles, got {q_arm.size}")
        q = pin.neutral(self.model)
        q[:3] = W_p_B
        if W_R_B is not None:
            q[3:7] = pin.Quaternion(np.asarray(W_R_B, float)).coeffs()
        q[7:] = q_arm
        return q

    def velocity(
        self,
        qd_arm: np.ndarray | Sequence[float],
        B_v_B: np.ndarray | Sequence[float] = (0.0, 0.0, 0.0),
        B_omega_B: np.ndarray | Sequence[float] = (0.0, 0.0, 0.0),
    ) -> np.ndarray:
        """Full Pinocchio velocity from the base twist (LOCAL frame B) and joint rates."""
        v = np.zeros(self.model.nv)
        v[:3] = B_v_B
        v[3:6] = B_omega_B
        v[6:] = np.asarray(qd_arm, dtype=float).reshape(-1)
        return v

    def __repr__(self) -> str:
        """A one-line description: name, DOF, masses and source."""
        return (
            f"UAM({self.name!r}, n_dof={self.n_dof}, m_total={self.m_total:.3f} kg, "
            f"planar={self.is_planar}, source={self.source!r})"
        )

    def summary(self) -> str:
        """Multi-line description printed by ``pinuam info``."""
        m = self.model
        lines = [
            f"UAM {self.name}  (source: {self.source})",
            f"  nq = {m.nq}, nv = {m.nv}, arm DOF n = {self.n_dof}, planar = {self.is_planar}",
            f"  base body: link {self.base_link!r} on joint {m.names[1]!r} (free flyer)",
            f"  arm joints: {', '.join(m.names[j] for j in self.arm_joint_ids)}",
            f"  end effector frame: {self.ee_frame}",
            f"  m_base = {self.m_base:.4f} kg, m_man = {self.m_man:.4f} kg, "
            f"m_T = {self.m_total:.4f} kg",
            f"  base CoG in B: {np.array2string(self.B_p_CoGbase, precision=4)} m",
        ]
        return "\n".join(lines)


def _arm_chain(
    model: pin.Model, ee_frame_id: int, name: str, ee_frame: str, base: int
) -> list[int]:
    """The joint ids from the base joint ``base`` (excluded) to the EE frame, base to tip.

    Raises:
        ModelError: the frame is not on a single serial chain of 1-DoF joints from the base.
    """
    chain = []
    j = model.frames[ee_frame_id].parentJoint
    while j > base:
        chain.append(j)
        j = model.parents[j]
    if j != base:
        raise ModelError(f"{name}: frame {ee_frame!r} is not attached to the base")
    chain.reverse()
    if not chain:
        raise ModelError(
            f"{name}: frame {ee_frame!r} is on the base body; the arm has no joint between "
            "the base and the end effector (arm not attached to the base)"
        )
    others = set(range(2, model.njoints)) - set(chain)
    if others:
        raise ModelError(
            f"{name}: joints {sorted(model.names[i] for i in others)} are not on the chain "
            f"from the base to {ee_frame!r}; pinuam needs a single serial arm"
        )
    for jid in chain:
        jm = model.joints[jid]
        if jm.nq != 1 or jm.nv != 1:
            raise ModelError(
                f"{name}: arm joint {model.names[jid]!r} ({jm.shortname()}) is not a "
                "1-DoF revolute/prismatic joint"
            )
    return chain


def _check_body_masses(model: pin.Model, name: str) -> None:
    """Check every body's mass (finite, >= 0 [kg]), CoM and inertia, and the base body's.

    The base body (the UAV with everything fixed to it, as Pinocchio lumps it) must
    have a positive-definite inertia: its rotation is a free flyer's.

    Raises:
        ModelError: a body with a negative or non-finite mass, a non-finite CoM or
            inertia, or a base body whose inertia is singular.
    """
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        if not np.isfinite(inertia.mass) or inertia.mass < 0:
            raise ModelError(f"{name}: body of joint {model.names[i]!r} has mass {inertia.mass} kg")
        if not (np.all(np.isfinite(inertia.lever)) and np.all(np.isfinite(inertia.inertia))):
            raise ModelError(f"{name}: body of joint {model.names[i]!r} has a non-finite inertia")
    moments = np.linalg.eigvalsh(np.asarray(model.inertias[1].inertia))
    if model.inertias[1].mass > 0 and not moments[0] > 0:
        raise ModelError(
            f"{name}: the base body's inertia is not positive-definite (principal moments "
            f"{', '.join(f'{m:.6g}' for m in moments)} kg m^2); a free flyer needs one"
        )


def _first_line(exc: BaseException) -> str:
    """The first line of ``exc``'s message, or its type name."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _build_model(urdf_text: str, label: str) -> pin.Model:
    """Validate URDF text, then parse it with a free-flyer root; parser errors are ModelErrors.

    :func:`pinuam.validation.check_robot` reads the XML first (masses, inertias,
    origins, limits, the root link), so a value urdfdom would drop is still seen.
    Text that is not well-formed XML goes to urdfdom all the same, whose message
    (``XML_ERROR_PARSING`` ...) is the reason given.

    Raises:
        ModelError: the URDF breaks a rule of :mod:`pinuam.validation`, or urdfdom
            reports an error.
    """
    try:
        robot = parse_urdf(urdf_text, label)
    except ModelError:
        _parse_with_urdfdom(urdf_text, label)  # raises urdfdom's own reason
        raise  # urdfdom accepted what the XML standard refuses: refuse it still
    check_robot(robot, label)
    return _parse_with_urdfdom(urdf_text, label)


def _parse_with_urdfdom(urdf_text: str, label: str) -> pin.Model:
    """Pinocchio's model of URDF text with a free-flyer root.

    urdfdom writes its parser messages on fd 2; they are captured (nothing reaches
    the terminal), and an ``Error:`` among them fails the load even when Pinocchio
    returns a model (urdfdom skips an element it cannot read and carries on): the
    first message is the reason given.

    Raises:
        ModelError: Pinocchio raises, or urdfdom reports an error.
    """
    failure = ""
    with captured_stderr() as err:
        try:
            model = pin.buildModelFromXML(urdf_text, pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as exc:
            failure = _first_line(exc)
    errors = [line for line in err.text.splitlines() if line.strip().startswith("Error")]
    parser = first_message("\n".join(errors))
    if failure or parser:
        raise ModelError(
            f"cannot load URDF {label}: {parser or first_message(err.text) or failure}"
        )
    return model
