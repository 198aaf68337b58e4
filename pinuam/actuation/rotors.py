r"""Rotors of a multirotor: geometry, thrust limits, motor response and allocation matrix.

Every rotor i produces a thrust :math:`T_i \ge 0` [N] along its unit axis
:math:`{}^B a_i` (in the base frame B) at the point :math:`{}^B p_i`, and a reaction
(drag) torque :math:`s_i k_i T_i\,{}^B a_i` about that axis, with the spin sign
:math:`s_i = \pm 1` and the torque/thrust ratio :math:`k_i` [m]. The wrench on the
base at the base-frame origin, in B, is linear in the thrusts,

.. math::

    {}^B w = \begin{bmatrix} f \\ \tau \end{bmatrix} = A\,T, \qquad
    A_{:,i} = \begin{bmatrix} a_i \\ p_i \times a_i + s_i k_i a_i \end{bmatrix},

the allocation matrix of eagle-mpc (``PepMS/eagle-mpc``, ``src/multicopter-base-params.cpp``,
``MultiCopterBaseParams::autoSetup``: ``tau_f = [R e3; t x R e3 + spin cm/cf R e3]``).

Motor model (RotorS, Furrer et al. 2016, "RotorS — A Modular Gazebo MAV Simulator
Framework", Robot Operating System (ROS), Springer, ``gazebo_motor_model``): a
quadratic thrust :math:`T = k_f \omega^2` and a first-order response with separate
time constants for spinning up (1/80 s) and down (1/40 s). RotorS filters the
rotor *speed*; :func:`motor_step` applies the same first-order lag to the thrust
(to first order around an operating point the two agree, and the thrust is what
the allocator commands).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from pinuam.errors import ParameterError

if TYPE_CHECKING:
    from ..model import UAM

__all__ = [
    "default_rotors",
    "ROBOT_ROTORS",
    "ROTORS_K_TORQUE",
    "ROTORS_TAU_DOWN",
    "ROTORS_TAU_UP",
    "MotorState",
    "Rotor",
    "RotorSet",
    "for_robot",
    "hexa",
    "motor_step",
    "octo",
    "paper_default",
    "quad_plus",
    "quad_x",
]

#: RotorS motor rise time constant ``timeConstantUp`` = 1/80 s (Furrer et al. 2016).
ROTORS_TAU_UP = 1.0 / 80.0
#: RotorS motor fall time constant ``timeConstantDown`` = 1/40 s (Furrer et al. 2016).
ROTORS_TAU_DOWN = 1.0 / 40.0
#: Torque/thrust ratio 0.016 m: the RotorS Gazebo plugin's ``momentConstant``, as quoted
#: by eagle-mpc (``PepMS/eagle-mpc``, ``yaml/hextilt/platform/hextilt.yaml``:
#: ``cm = 1.6e-2*cf``).
ROTORS_K_TORQUE = 0.016

Array = NDArray[np.float64]


def _finite(name: str, value: Any) -> float:
    """``value`` as a finite float, else :class:`ParameterError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return v


def _vec3(name: str, value: ArrayLike) -> Array:
    """``value`` as a read-only finite 3-vector, else :class:`ParameterError`."""
    try:
        v = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a 3-vector of numbers, got {value!r}") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ParameterError(f"{name} must be a finite 3-vector, got {value!r}")
    v.setflags(write=False)
    return v


@dataclass(frozen=True, eq=False)
class Rotor:
    r"""One rotor: where it pushes, how hard, and how fast its motor responds.

    Attributes:
        position_B: Rotor hub position in the base frame B [m], shape (3,).
        axis_B: Unit thrust axis in B (a given non-zero vector is normalised).
        spin: +1 or -1; the reaction torque on the base is
            :math:`s\,k_\tau\,T\,{}^B a` (eagle-mpc's ``spin_direction`` convention).
        k_torque: Torque/thrust ratio :math:`k_\tau = c_m / c_f` [m] (>= 0).
        thrust_min: Lowest thrust [N] (>= 0, idle speed).
        thrust_max: Highest thrust [N] (>= ``thrust_min``).
        tau_up: Time constant of rising thrust [s] (> 0; RotorS: 1/80).
        tau_down: Time constant of falling thrust [s] (> 0; RotorS: 1/40).
        kf: Optional thrust coefficient :math:`k_f` [N/(rad/s)²] of :math:`T = k_f\omega^2`.

    Raises:
        ParameterError: a zero-length axis, ``spin`` not +-1, negative ``thrust_min`` or
            ``k_torque``, ``thrust_min > thrust_max``, non-positive time constants or ``kf``.
    """

    position_B: Array
    axis_B: Array
    spin: int
    k_torque: float = ROTORS_K_TORQUE
    thrust_min: float = 0.0
    thrust_max: float = 10.0
    tau_up: float = ROTORS_TAU_UP
    tau_down: float = ROTORS_TAU_DOWN
    kf: float | None = field(default=None)

    def __post_init__(self) -> None:
        """Validate and normalise the fields (see the class docstring)."""
        s = object.__setattr__
        s(self, "position_B", _vec3("position_B", self.position_B))
        axis = _vec3("axis_B", self.axis_B)
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise ParameterError(f"axis_B must be a non-zero vector, got {axis.tolist()}")
        axis = axis / norm
        axis.setflags(write=False)
        s(self, "axis_B", axis)
        if self.spin not in (1, -1) or isinstance(self.spin, bool):
            raise ParameterError(f"spin must be +1 or -1, got {self.spin!r}")
        s(self, "spin", int(self.spin))
        k = _finite("k_torque", self.k_torque)
        if k < 0:
            raise ParameterError(f"k_torque must be >= 0 m (the sign is in spin), got {k}")
        s(self, "k_torque", k)
        tmin = _finite("thrust_min", self.thrust_min)
        tmax = _finite("thrust_max", self.thrust_max)
        if tmin < 0:
            raise ParameterError(f"thrust_min must be >= 0 N, got {tmin}")
        if tmin > tmax:
            raise ParameterError(f"thrust_min = {tmin} N must be <= thrust_max = {tmax} N")
        s(self, "thrust_min", tmin)
        s(self, "thrust_max", tmax)
        for name in ("tau_up", "tau_down"):
            v = _finite(name, getattr(self, name))
            if v <= 0:
                raise ParameterError(f"{name} must be > 0 s, got {v}")
            s(self, name, v)
        if self.kf is not None:
            kf = _finite("kf", self.kf)
            if kf <= 0:
                raise ParameterError(f"kf must be > 0 N/(rad/s)^2, got {kf}")
            s(self, "kf", kf)

    def column(self) -> Array:
        r"""This rotor's allocation column :math:`[a;\ p \times a + s k_\tau a]`, shape (6,)."""
        a = self.axis_B
        return np.concatenate([a, np.cross(self.position_B, a) + self.spin * self.k_torque * a])

    def thrust_of(self, speed: ArrayLike) -> Array:
        r"""Thrust :math:`T = k_f \omega^2` [N] of a rotor speed [rad/s] (RotorS model).

        Raises:
            ParameterError: the rotor has no ``kf``.
        """
        kf = self._kf()
        w = np.asarray(speed, dtype=float)
        return kf * w * w

    def speed_of(self, thrust: ArrayLike) -> Array:
        r"""Rotor speed :math:`\omega = \sqrt{T / k_f}` [rad/s] of a thrust [N] (>= 0).

        Raises:
            ParameterError: the rotor has no ``kf``, or a thrust is negative.
        """
        kf = self._kf()
        t = np.asarray(thrust, dtype=float)
        if np.any(t < 0):
            raise ParameterError(f"thrust must be >= 0 N to have a speed, got {t.tolist()}")
        return np.sqrt(t / kf)

    def _kf(self) -> float:
        """``kf``, or :class:`ParameterError` if unset."""
        if self.kf is None:
            raise ParameterError("this rotor has no kf (thrust coefficient); give kf > 0")
        return self.kf

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict with the public keys (``kf`` only when set)."""
        d: dict[str, Any] = {
            "position_B": self.position_B.tolist(),
            "axis_B": self.axis_B.tolist(),
            "spin": self.spin,
            "k_torque": self.k_torque,
            "thrust_min": self.thrust_min,
            "thrust_max": self.thrust_max,
            "tau_up": self.tau_up,
            "tau_down": self.tau_down,
        }
        if self.kf is not None:
            d["kf"] = self.kf
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Rotor:
        """The rotor of :meth:`to_dict`.

        Raises:
            ParameterError: a key is missing or a value is invalid.
        """
        keys = ("position_B", "axis_B", "spin", "k_torque", "thrust_min", "thrust_max")
        missing = [k for k in (*keys, "tau_up", "tau_down") if k not in d]
        if missing:
            raise ParameterError(f"rotor dict lacks {', '.join(missing)}; got keys {sorted(d)}")
        return cls(**{k: d[k] for k in (*keys, "tau_up", "tau_down")}, kf=d.get("kf"))

    def __eq__(self, other: object) -> bool:
        """Equal when all fields are equal."""
        return isinstance(other, Rotor) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class RotorSet:
    """The rotors of one multirotor.

    Attributes:
        rotors: The rotors, in allocation-column order.
        source: Where the layout comes from (for ``pinuam info`` and result files).
    """

    rotors: tuple[Rotor, ...]
    source: str = ""

    def __post_init__(self) -> None:
        """Check that there is at least one rotor."""
        rotors = tuple(self.rotors)
        if not rotors or not all(isinstance(r, Rotor) for r in rotors):
            raise ParameterError(f"a RotorSet needs one or more Rotor, got {self.rotors!r}")
        object.__setattr__(self, "rotors", rotors)

    def __len__(self) -> int:
        """Number of rotors."""
        return len(self.rotors)

    def allocation_matrix(self) -> Array:
        r"""The (6, r) map from thrusts to the base wrench at the B origin, in B.

        Column i is :math:`[a_i;\ p_i \times a_i + s_i k_i a_i]` (module docstring).
        """
        return np.column_stack([r.column() for r in self.rotors])

    @property
    def thrust_min(self) -> Array:
        """Lower thrust limits [N], shape (r,)."""
        return np.array([r.thrust_min for r in self.rotors])

    @property
    def thrust_max(self) -> Array:
        """Upper thrust limits [N], shape (r,)."""
        return np.array([r.thrust_max for r in self.rotors])

    @property
    def tau_up(self) -> Array:
        """Rise time constants [s], shape (r,)."""
        return np.array([r.tau_up for r in self.rotors])

    @property
    def tau_down(self) -> Array:
        """Fall time constants [s], shape (r,)."""
        return np.array([r.tau_down for r in self.rotors])

    def max_vertical_thrust(self) -> float:
        r"""Largest thrust along :math:`z_B` [N]: :math:`\sum_i T_{max,i} \max(a_{z,i}, 0)`.

        An upper bound that ignores the torque balance; for the symmetric layouts here
        (alternating spins, tilts that cancel) all rotors at full thrust give zero torque.
        """
        az = np.array([r.axis_B[2] for r in self.rotors])
        return float(np.sum(self.thrust_max * np.clip(az, 0.0, None)))

    def check_hover(self, mass_kg: float, gravity: float = 9.81) -> float:
        """Check that the rotors can hover ``mass_kg``; return the thrust-to-weight ratio.

        Raises:
            ParameterError: :meth:`max_vertical_thrust` is below the weight ``m g``.
        """
        weight = _finite("mass_kg", mass_kg) * _finite("gravity", gravity)
        if weight <= 0:
            raise ParameterError(f"mass_kg * gravity must be > 0, got {mass_kg} * {gravity}")
        available = self.max_vertical_thrust()
        ratio = available / weight
        if ratio < 1.0:
            raise ParameterError(
                f"the {len(self)} rotors give at most {available:.2f} N of vertical thrust, "
                f"{weight - available:.2f} N short of the {weight:.2f} N hover thrust of "
                f"{mass_kg:g} kg (thrust-to-weight {ratio:.2f}, needs >= 1)"
            )
        return ratio

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: ``{"source": ..., "rotors": [Rotor.to_dict(), ...]}``."""
        return {"source": self.source, "rotors": [r.to_dict() for r in self.rotors]}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RotorSet:
        """The set of :meth:`to_dict`.

        Raises:
            ParameterError: no ``rotors`` list, or an invalid rotor.
        """
        rotors = d.get("rotors") if isinstance(d, dict) else None
        if not isinstance(rotors, list):
            raise ParameterError(f"a rotor-set dict needs a 'rotors' list, got {d!r}")
        return cls(tuple(Rotor.from_dict(r) for r in rotors), str(d.get("source", "")))


# ---------------------------------------------------------------------------- layouts
def _ring(
    n: int,
    arm_length: float,
    phase: float,
    *,
    thrust_min: float,
    thrust_max: float,
    k_torque: float,
    tau_up: float,
    tau_down: float,
    height: float,
    kf: float | None,
    source: str,
) -> RotorSet:
    """``n`` vertical rotors on a circle of radius ``arm_length``, spins alternating.

    Rotor i is at angle ``phase + 2 pi i / n`` from x_B (counter-clockwise about z_B),
    ``height`` above the B origin, with spin ``+1`` for even i and ``-1`` for odd i so that
    the yaw torques cancel at equal thrusts (n even).
    """
    if n % 2:
        raise ParameterError(f"a ring needs an even number of rotors for yaw balance, got {n}")
    if not _finite("arm_length", arm_length) > 0:
        raise ParameterError(f"arm_length must be > 0 m, got {arm_length}")
    rotors = []
    for i in range(n):
        ang = phase + 2.0 * math.pi * i / n
        rotors.append(
            Rotor(
                position_B=np.array(
                    [arm_length * math.cos(ang), arm_length * math.sin(ang), height]
                ),
                axis_B=np.array([0.0, 0.0, 1.0]),
                spin=1 if i % 2 == 0 else -1,
                k_torque=k_torque,
                thrust_min=thrust_min,
                thrust_max=thrust_max,
                tau_up=tau_up,
                tau_down=tau_down,
                kf=kf,
            )
        )
    return RotorSet(tuple(rotors), source)


def quad_x(
    arm_length: float,
    thrust_max: float = 10.0,
    thrust_min: float = 0.0,
    k_torque: float = ROTORS_K_TORQUE,
    tau_up: float = ROTORS_TAU_UP,
    tau_down: float = ROTORS_TAU_DOWN,
    height: float = 0.0,
    kf: float | None = None,
) -> RotorSet:
    """Quadrotor in X: rotors at 45, 135, 225, 315 deg from x_B, spins +1, -1, +1, -1.

    Args:
        arm_length: Hub distance from the B origin [m] (half the motor-to-motor diagonal).
        thrust_max: Per-rotor maximum thrust [N].
        thrust_min: Per-rotor minimum thrust [N].
        k_torque: Torque/thrust ratio [m] (default RotorS 0.016).
        tau_up: Rise time constant [s] (default RotorS 1/80).
        tau_down: Fall time constant [s] (default RotorS 1/40).
        height: Rotor plane height above the B origin along z_B [m].
        kf: Optional thrust coefficient [N/(rad/s)²].
    """
    return _ring(4, arm_length, math.pi / 4, **_kw(locals()), source="quad_x")


def quad_plus(
    arm_length: float,
    thrust_max: float = 10.0,
    thrust_min: float = 0.0,
    k_torque: float = ROTORS_K_TORQUE,
    tau_up: float = ROTORS_TAU_UP,
    tau_down: float = ROTORS_TAU_DOWN,
    height: float = 0.0,
    kf: float | None = None,
) -> RotorSet:
    """Quadrotor in +: rotors on +x, +y, -x, -y, spins +1, -1, +1, -1 (pitch from the x pair).

    Args: as :func:`quad_x`.
    """
    return _ring(4, arm_length, 0.0, **_kw(locals()), source="quad_plus")


def hexa(
    arm_length: float,
    thrust_max: float = 10.0,
    thrust_min: float = 0.0,
    k_torque: float = ROTORS_K_TORQUE,
    tau_up: float = ROTORS_TAU_UP,
    tau_down: float = ROTORS_TAU_DOWN,
    height: float = 0.0,
    kf: float | None = None,
    x_config: bool = True,
) -> RotorSet:
    """Flat hexarotor: six rotors every 60 deg (from 30 deg if ``x_config``, else 0).

    Args: as :func:`quad_x`, plus ``x_config`` (no rotor on the x_B axis).
    """
    kw = _kw(locals())
    return _ring(6, arm_length, math.pi / 6 if x_config else 0.0, **kw, source="hexa")


def octo(
    arm_length: float,
    thrust_max: float = 10.0,
    thrust_min: float = 0.0,
    k_torque: float = ROTORS_K_TORQUE,
    tau_up: float = ROTORS_TAU_UP,
    tau_down: float = ROTORS_TAU_DOWN,
    height: float = 0.0,
    kf: float | None = None,
    x_config: bool = True,
) -> RotorSet:
    """Flat octorotor: eight rotors every 45 deg (from 22.5 deg if ``x_config``, else 0).

    Args: as :func:`hexa`.
    """
    kw = _kw(locals())
    return _ring(8, arm_length, math.pi / 8 if x_config else 0.0, **kw, source="octo")


def _kw(args: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments of a layout function that :func:`_ring` takes."""
    names = ("thrust_min", "thrust_max", "k_torque", "tau_up", "tau_down", "height", "kf")
    return {k: args[k] for k in names}


#: The paper UAM's thrust-to-weight ratio assumed by :func:`paper_default`.
PAPER_THRUST_TO_WEIGHT = 2.0
#: Arm length of :func:`paper_default` [m].
PAPER_ARM_LENGTH = 0.325


def paper_default(m_total: float = 6.7, gravity: float = 9.81) -> RotorSet:
    r"""The rotors assumed for the paper's planar UAV (4.2 kg UAV, 6.7 kg UAM).

    The paper gives no rotor data; this is a documented assumption:

    * Layout: quad X (:func:`quad_x`) in the rotor plane through the UAV CoG (``height``
      0): pitch about y_B comes from the front/back pairs, which keeps the planar (x-z,
      pitch about y) model's actuation symmetric.
    * Arm length 0.325 m: a 650 mm motor-to-motor wheelbase, the usual frame class for
      a 4-5 kg multirotor carrying a payload.
    * Thrust limits: 0 N to :math:`2\, m_{total}\, g / 4` = 32.86 N per rotor, i.e. a
      thrust-to-weight ratio of 2:1 of the whole 6.7 kg UAM (the common sizing rule that
      leaves half the thrust for control authority).
    * :math:`k_\tau` = 0.016 m and time constants 1/80 s up, 1/40 s down: the RotorS
      defaults (Furrer et al. 2016).

    Args:
        m_total: UAM mass the thrust limit is sized for [kg].
        gravity: Gravity [m/s²].
    """
    t_max = PAPER_THRUST_TO_WEIGHT * _finite("m_total", m_total) * gravity / 4.0
    rs = quad_x(PAPER_ARM_LENGTH, thrust_max=t_max)
    return RotorSet(rs.rotors, f"paper_default (quad X, T/W {PAPER_THRUST_TO_WEIGHT:g})")


#: Motor time constant of the IRI multicopters [s] (``PepMS/hidro_robots``
#: ``robots/common/xacro/multicopter.xacro``, ``timeConstantUp``/``Down``).
HIDRO_TAU = 0.005


def _hextilt() -> RotorSet:
    r"""The tilted hexarotor of ``hextilt_flying_arm_5``.

    Every number is from eagle-mpc, ``PepMS/eagle-mpc``, ``yaml/hextilt/platform/hextilt.yaml``
    (the platform file that ``yaml/hextilt_flying_arm_5/trajectories/push_slide.yaml``
    follows): rotor ``translation`` [m] and ``orientation`` quaternions (x, y, z, w; the
    thrust axis is the rotated :math:`e_z`, tilted 36.2 deg), ``spin_direction``,
    ``max_thrust`` 10.3437818 N (1100 rad/s), ``min_thrust`` 0.0854858 N (100 rad/s),
    ``cf`` 8.54858e-6 N/(rad/s)² and ``cm`` 1.3677728e-7, so
    :math:`k_\tau = c_m / c_f` = 0.016 m. The file has no motor time constants: the
    RotorS defaults 1/80 s and 1/40 s are used (``docs/real_plant.md`` shows the runs
    from 5 ms, the value of the same laboratory's Borinot, to these).
    """
    cf, cm = 8.54858e-06, 1.3677728e-7
    data = (
        ((0.3907966465836527, 0.0299377136375720, -0.0427554860579147),
         (0.2995615231515963, 0.0831219092134935, 0.0262082373043233, 0.9500877698156101), -1),
        ((0.2213251438331876, 0.3234709668364263, -0.0427554860579147),
         (-0.3009888436523893, -0.0777950765858490, 0.4523468856138499, 0.8359042631373822), 1),
        ((-0.2213251438331875, 0.3234709668364264, -0.0427554860579147),
         (0.0777950765858490, 0.3009888436523893, 0.8359042631373822, 0.4523468856138501), -1),
        ((-0.3907966465836527, 0.0299377136375721, -0.0427554860579147),
         (-0.0831219092134935, -0.2995615231515963, 0.9500877698156101, 0.0262082373043234), 1),
        ((-0.1694715027504653, -0.3534086804739983, -0.0427554860579147),
         (-0.2217664465657472, 0.2178669344388960, 0.8096960258330590, -0.4977408842017598), -1),
        ((0.1694715027504649, -0.3534086804739985, -0.0427554860579147),
         (-0.2178669344388958, 0.2217664465657473, -0.4977408842017603, 0.8096960258330587), 1),
    )  # fmt: skip
    rotors = []
    for p, (x, y, z, w), spin in data:
        axis = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()[:, 2]
        rotors.append(
            Rotor(
                np.array(p),
                axis,
                spin,
                cm / cf,
                0.0854858,
                10.3437818,
                ROTORS_TAU_UP,
                ROTORS_TAU_DOWN,
                cf,
            )
        )
    return RotorSet(tuple(rotors), "PepMS/eagle-mpc yaml/hextilt/platform/hextilt.yaml")


def _borinot() -> RotorSet:
    r"""The rotors of ``borinot_flying_arm_2``: a flat hexarotor (not a quadrotor).

    example-robot-data's ``borinot_description/README.md`` names the upstream
    ``PepMS/hidro_robots`` (``robots/borinot_flying_arm_2``), whose xacro files give the
    rotors (eagle-mpc has no Borinot platform file):

    * positions [m]: ``robots/borinot/xacro/definition.urdf.xacro``, six rotors on a
      0.185 m circle at z = 0.05 m, (0, -0.185), (0, 0.185), (0.1602, 0.0925),
      (-0.1602, -0.0925), (0.1602, -0.0925), (-0.1602, 0.0925), axes along z_B
      (the Borinot hardware guide, ``hidro-iri/Borinot`` ``hardware/airframe.md``, also
      describes six motor cases, a "Hexarotor X");
    * spins -1, 1, -1, 1, 1, -1: ``turningDirection`` in
      ``robots/borinot/xacro/description.urdf.xacro`` (eagle's torque convention);
    * :math:`k_\tau` = 0.016894178436859097 m (``momentConstant``), :math:`k_f` =
      3.847e-6 N/(rad/s)² (``motorConstant``), time constants 0.005 s up and down
      (``timeConstantUp``/``Down``) and 2236 rad/s (``maxRotVelocity``): all in
      ``robots/common/xacro/multicopter.xacro`` (RotorS motor plugin);
      ``thrust_max`` = 3.847e-6 * 2236² = 19.234 N;
    * ``thrust_min`` = kf * 100² = 0.03847 N: the armed idle speed 100 rad/s
      (``zero_position_armed``, ``definition.urdf.xacro``).
    """
    kf, k_tau, w_max, w_idle, tau = 3.847e-6, 0.016894178436859097, 2236.0, 100.0, HIDRO_TAU
    xy = (
        (0.0, -0.185), (0.0, 0.185), (0.1602146997, 0.0925),
        (-0.1602146997, -0.0925), (0.1602146997, -0.0925), (-0.1602146997, 0.0925),
    )  # fmt: skip
    spins = (-1, 1, -1, 1, 1, -1)
    rotors = tuple(
        Rotor(
            np.array([x, y, 0.05]),
            np.array([0.0, 0.0, 1.0]),
            s,
            k_tau,
            kf * w_idle**2,
            kf * w_max**2,
            tau,
            tau,
            kf,
        )
        for (x, y), s in zip(xy, spins, strict=True)
    )
    return RotorSet(rotors, "PepMS/hidro_robots robots/borinot/xacro/*.xacro")


#: The example-robot-data multirotors whose rotors :func:`for_robot` knows.
ROBOT_ROTORS = {"hextilt_flying_arm_5": _hextilt, "borinot_flying_arm_2": _borinot}


def for_robot(name: str) -> RotorSet:
    """The rotor layout of an example-robot-data aerial manipulator.

    Their URDFs have no rotor links; the layouts come from cited public sources
    (see ``_hextilt`` and ``_borinot`` in this module for every number).

    Raises:
        ParameterError: an unknown robot name.
    """
    try:
        return ROBOT_ROTORS[name]()
    except KeyError:
        raise ParameterError(
            f"no rotor layout for robot {name!r}; known: {', '.join(sorted(ROBOT_ROTORS))}"
        ) from None


# ---------------------------------------------------------------------------- motors
def motor_step(
    thrust: ArrayLike,
    thrust_cmd: ArrayLike,
    dt: float,
    tau_up: ArrayLike,
    tau_down: ArrayLike,
    thrust_min: ArrayLike,
    thrust_max: ArrayLike,
) -> Array:
    r"""Advance the motors' first-order thrust response by ``dt`` (vectorised over rotors).

    The command is first clipped, :math:`\bar T_c = \mathrm{clip}(T_c, T_{min}, T_{max})`;
    then :math:`\dot T = (\bar T_c - T)/\tau` with :math:`\tau = \tau_{up}` where
    :math:`\bar T_c > T` and :math:`\tau_{down}` otherwise (RotorS, Furrer et al. 2016)
    is solved exactly for a command held over the step:

    .. math:: T(t + \Delta t) = \bar T_c + (T(t) - \bar T_c)\, e^{-\Delta t / \tau}.

    The direction cannot change within a step (the response is monotone towards
    :math:`\bar T_c`), so the solution is exact for any ``dt``.

    Args:
        thrust: Current thrusts [N], shape (r,).
        thrust_cmd: Commanded thrusts [N], shape (r,).
        dt: Step [s] (>= 0).
        tau_up: Rise time constants [s] (scalar or (r,)).
        tau_down: Fall time constants [s] (scalar or (r,)).
        thrust_min: Lower limits [N] (scalar or (r,)).
        thrust_max: Upper limits [N] (scalar or (r,)).

    Returns:
        The thrusts after ``dt`` [N], shape (r,).

    Raises:
        ParameterError: negative or non-finite ``dt``.
    """
    dt = _finite("dt", dt)
    if dt < 0:
        raise ParameterError(f"dt must be >= 0 s, got {dt}")
    t = np.asarray(thrust, dtype=float)
    cmd = np.clip(np.asarray(thrust_cmd, dtype=float), thrust_min, thrust_max)
    tau = np.where(cmd > t, tau_up, tau_down)
    return np.asarray(cmd + (t - cmd) * np.exp(-dt / tau), dtype=float)


@dataclass(frozen=True)
class MotorState:
    """The rotor thrusts of a plant, advanced by :meth:`step` (a thin :func:`motor_step` wrapper).

    Attributes:
        thrust: Current thrusts [N], shape (r,).
    """

    thrust: Array

    @classmethod
    def hover(cls, rotors: RotorSet, thrust: float | Sequence[float]) -> MotorState:
        """A state at the given thrust(s), clipped to the rotor limits."""
        t = np.broadcast_to(np.asarray(thrust, dtype=float), (len(rotors),))
        return cls(np.clip(t, rotors.thrust_min, rotors.thrust_max))

    def step(self, rotors: RotorSet, thrust_cmd: ArrayLike, dt: float) -> MotorState:
        """The state after ``dt`` [s] under ``thrust_cmd`` [N] (see :func:`motor_step`)."""
        new = motor_step(
            self.thrust,
            thrust_cmd,
            dt,
            rotors.tau_up,
            rotors.tau_down,
            rotors.thrust_min,
            rotors.thrust_max,
        )
        return MotorState(new)


_DEFAULT_ROTORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def default_rotors(uam: UAM) -> RotorSet | None:
    """The rotor set a model flies with, or ``None`` where none is known.

    Its robot's layout (:func:`for_robot`), or the paper's quad X for a generated planar
    UAM (:func:`paper_default`). Built once per model (a :class:`RotorSet` is frozen).
    """
    if uam in _DEFAULT_ROTORS:
        return _DEFAULT_ROTORS[uam]
    rotors = _DEFAULT_ROTORS[uam] = _default_rotors(uam)
    return rotors


def _default_rotors(uam: UAM) -> RotorSet | None:
    from ..robots import spec_of

    spec = spec_of(uam)
    if spec is not None and spec.name in ROBOT_ROTORS:
        return for_robot(spec.name)
    if uam.params is not None:
        return paper_default(uam.m_total, uam.gravity)
    return None
