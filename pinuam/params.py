"""Model and controller parameters of the paper (Table 1 and Table 3), and pinuam's bounds.

All quantities are SI: kg, m, kg·m², N/m, N·s/m, N/(m·s), N·m/rad, ...

The bounds (:data:`MAX_DOF`, :data:`MAX_STEPS`, :data:`MAX_RUN_BYTES`,
:data:`MAX_MEMORY_FRACTION`, :data:`MAX_RAYS`, :data:`MAX_JOINT_ANGLE`,
:data:`MAX_MAGNITUDE`) are checked at the
boundary, before any work, each with a one-line :class:`~pinuam.errors.ParameterError`
that names the limit. They are read when checked, so a user who means it raises one
for the process: ``pinuam.params.MAX_DOF = 200``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

from .errors import ParameterError, require_nonnegative, require_positive

__all__ = [
    "DERIVED_INERTIAS",
    "GRAVITY",
    "LINK_RADIUS",
    "MAX_DOF",
    "MAX_JOINT_ANGLE",
    "MAX_MAGNITUDE",
    "MAX_MEMORY_FRACTION",
    "MAX_RAYS",
    "MAX_RUN_BYTES",
    "MAX_STEPS",
    "PAPER_DT",
    "PAPER_GAINS_INERTIA",
    "PAPER_GAINS_MASS",
    "PAPER_K0",
    "HoverGains",
    "PIDGains",
    "PaperParams",
    "available_memory",
    "check_dof",
    "check_joint_angles",
    "check_magnitude",
    "check_rays",
    "check_run_memory",
    "check_steps",
    "has_paper_airframe",
]

#: Standard gravity used throughout [m/s²].
GRAVITY = 9.81

#: Radius of the solid cylinder that gives a link's axial inertia ``m r² / 2`` [m].
LINK_RADIUS = 0.02

#: The principal inertias derived from the others when not given (``None``).
DERIVED_INERTIAS = ("I_uav_xx", "I_uav_zz", "I_link_xx", "I_link_zz")


def _sum_or_none(a: float, b: float) -> float | None:
    """``a + b``, or ``None`` if either is not a number (left to the validation to report)."""
    try:
        return float(a) + float(b)
    except (TypeError, ValueError):
        return None


def _cylinder_axial(mass: float) -> float | None:
    """Axial moment ``m r² / 2`` of a solid cylinder of radius :data:`LINK_RADIUS` [kg·m²]."""
    try:
        return float(mass) * LINK_RADIUS**2 / 2
    except (TypeError, ValueError):
        return None


@dataclass(frozen=True)
class PaperParams:
    """Kinematic and dynamic UAM parameters of Table 1, every field overridable.

    The inertia tensors are not all given in the paper; the choices are
    documented per field. Links are identical (the paper's assumption).

    The principal inertias the paper does not give default to ``None`` and are then
    derived in ``__post_init__`` from the given ones by the rules below, so that
    ``PaperParams(I_uav_yy=0.25)`` has ``I_uav_xx = 0.25`` and ``I_uav_zz = 0.5``.
    A value given explicitly is kept as given. :meth:`with_` re-derives the
    inertias that were derived (unless they are among its changes); the values
    themselves are always plain floats (:meth:`to_dict`).

    Attributes:
        n_dof: Number of arm joints, 2 to :data:`MAX_DOF`.
        m_uav: Mass of the UAV base [kg] (Table 1: 4.2).
        I_uav_yy: UAV moment of inertia about the body y axis [kg·m²] (Table 1: 0.4097).
        I_uav_xx: UAV moment of inertia about body x [kg·m²]; not in the paper: the
            octocopter is taken as symmetric, ``I_xx = I_yy`` unless given.
        I_uav_zz: UAV moment of inertia about body z [kg·m²]; not in the paper: a flat
            frame obeys the perpendicular-axis theorem, ``I_zz = I_xx + I_yy`` unless
            given (0.8194 by default).
        m_link: Mass of one link with its actuator [kg] (Table 1: 0.625).
        I_link_yy: Link moment of inertia about its CoG, joint axis y [kg·m²]
            (Table 1: 2.99e-4).
        I_link_xx: Link transverse moment about x through its CoG [kg·m²]; not in the
            paper: axisymmetric link, equal to ``I_link_yy`` unless given.
        I_link_zz: Link moment about its own axis [kg·m²]; not in the paper: a solid
            cylinder of radius :data:`LINK_RADIUS` = 20 mm, ``m_link r² / 2`` unless
            given (1.25e-4 for the default 0.625 kg).
        l_link: Link length, joint to joint [m] (Table 1: 0.13).
        a_link_cog: Distance from joint i to the CoG of link i [m] (Table 1: 0.117).
        x0: Joint 1 position along the UAV body x axis [m] (Table 1: 0).
        z0: Joint 1 position along the UAV body z axis [m] (Table 1: -0.2).
        joint_limit: Symmetric joint position limit written into the URDF [rad]. The
            paper neglects joint limits; the default 2 pi is never reached (joint 3 of
            the 4-DOF arm passes pi on the null-space circle: pi would be crossed).
        joint_velocity_limit: Joint speed limit written into the URDF [rad/s].
    """

    n_dof: int = 4
    m_uav: float = 4.2
    I_uav_yy: float = 0.4097
    # ``None`` (the default) is replaced by the derived float in __post_init__, so the
    # attributes are typed float for every reader of a constructed PaperParams.
    I_uav_xx: float = None  # type: ignore[assignment]
    I_uav_zz: float = None  # type: ignore[assignment]
    m_link: float = 0.625
    I_link_yy: float = 2.99e-4
    I_link_xx: float = None  # type: ignore[assignment]
    I_link_zz: float = None  # type: ignore[assignment]
    l_link: float = 0.13
    a_link_cog: float = 0.117
    x0: float = 0.0
    z0: float = -0.2
    joint_limit: float = 2 * math.pi
    joint_velocity_limit: float = 10.0

    def __post_init__(self) -> None:
        """Derive the unspecified principal inertias, then validate every field.

        Raises:
            ParameterError: With a one-line message naming the offending field.
        """
        self._derive_inertias()
        check_dof(self.n_dof)
        require_positive("m_uav", self.m_uav, "kg")
        require_positive("m_link", self.m_link, "kg")
        for name in ("I_uav_yy", "I_uav_xx", "I_uav_zz", "I_link_yy", "I_link_xx", "I_link_zz"):
            require_positive(name, getattr(self, name), "kg·m²")
        require_positive("l_link", self.l_link, "m")
        require_nonnegative("a_link_cog", self.a_link_cog)
        if self.a_link_cog > self.l_link:
            raise ParameterError(
                f"a_link_cog ({self.a_link_cog} m) must not exceed l_link ({self.l_link} m)"
            )
        for name in ("x0", "z0"):
            v = getattr(self, name)
            try:
                finite = math.isfinite(float(v))
            except (TypeError, ValueError):
                finite = False
            if not finite:
                raise ParameterError(f"{name} must be a finite number [m], got {v!r}")
        require_positive("joint_limit", self.joint_limit, "rad")
        require_positive("joint_velocity_limit", self.joint_velocity_limit, "rad/s")
        for f in fields(self):
            if f.name != "n_dof":
                check_magnitude(f.name, getattr(self, f.name))
        self._check_triangle_inequality()

    def _derive_inertias(self) -> None:
        """Fill the ``None`` principal inertias by the documented rules (frozen-safe)."""
        derived = tuple(n for n in DERIVED_INERTIAS if getattr(self, n) is None)
        # not a dataclass field: kept out of __eq__, repr, to_dict() and the constructor
        object.__setattr__(self, "_derived", derived)
        if "I_uav_xx" in derived:
            object.__setattr__(self, "I_uav_xx", self.I_uav_yy)
        if "I_uav_zz" in derived:
            object.__setattr__(self, "I_uav_zz", _sum_or_none(self.I_uav_xx, self.I_uav_yy))
        if "I_link_xx" in derived:
            object.__setattr__(self, "I_link_xx", self.I_link_yy)
        if "I_link_zz" in derived:
            object.__setattr__(self, "I_link_zz", _cylinder_axial(self.m_link))

    def _check_triangle_inequality(self) -> None:
        """Raise :class:`ParameterError` unless the principal moments fit a rigid body."""
        for who, names in (
            ("UAV", ("I_uav_xx", "I_uav_yy", "I_uav_zz")),
            ("link", ("I_link_xx", "I_link_yy", "I_link_zz")),
        ):
            a, b, c = (float(getattr(self, n)) for n in names)
            if a + b < c * (1 - 1e-12) or a + c < b * (1 - 1e-12) or b + c < a * (1 - 1e-12):
                rules = [n for n in names if n in self.derived_inertias]
                hint = f" (derived: {', '.join(rules)}; give explicit values)" if rules else ""
                raise ParameterError(
                    f"{who} principal inertias ({a:.6g}, {b:.6g}, {c:.6g}) violate the "
                    f"triangle inequality{hint}"
                )

    @property
    def derived_inertias(self) -> tuple[str, ...]:
        """Names of the principal inertias derived by the documented rules (not given)."""
        return getattr(self, "_derived", ())

    @property
    def m_man(self) -> float:
        """Total arm mass ``n_dof * m_link`` [kg]."""
        return self.n_dof * self.m_link

    @property
    def m_total(self) -> float:
        """Total UAM mass ``m_uav + m_man`` [kg] (the paper's m_T)."""
        return self.m_uav + self.m_man

    @property
    def reach(self) -> float:
        """Arm length from joint 1 to the tip when stretched [m]."""
        return self.n_dof * self.l_link

    def with_(self, **changes: object) -> PaperParams:
        """Return a copy with ``changes`` applied (validated again).

        The principal inertias that were derived are derived again from the new
        values unless ``changes`` sets them, so ``PaperParams().with_(I_uav_yy=0.25)``
        equals ``PaperParams(I_uav_yy=0.25)``; explicitly given ones are kept.

        Args:
            **changes: Field names and their new values.

        Returns:
            The new, validated parameters.
        """
        rederive = {n: None for n in self.derived_inertias if n not in changes}
        return replace(self, **rederive, **changes)  # type: ignore[arg-type]

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields with every inertia resolved (JSON-serialisable).

        Returns:
            ``{field: value}``; ``PaperParams(**p.to_dict()) == p``.
        """
        return asdict(self)


@dataclass(frozen=True)
class PIDGains:
    """Gains of one PID loop: ``u = -kP e - kD ė - kI ∫e dt`` (eq. 4-5)."""

    kP: float
    kD: float
    kI: float

    def __post_init__(self) -> None:
        for name in ("kP", "kD", "kI"):
            check_magnitude(name, require_nonnegative(name, getattr(self, name)))

    def scaled(self, factor: float) -> PIDGains:
        """The three gains times ``factor`` (the same loop on ``factor`` times the inertia)."""
        return PIDGains(self.kP * factor, self.kD * factor, self.kI * factor)

    def bandwidth(self, inertia: float) -> tuple[float, float]:
        r"""Natural frequency [rad/s] and damping ratio of the loop on ``inertia``.

        For ``I e'' = -kP e - kD e' - kI \int e`` (eq. H1 of :class:`HoverGains`):
        ``omega_n = sqrt(kP / I)``, ``zeta = kD / (2 sqrt(kP I))``.

        Args:
            inertia: The mass [kg] or moment of inertia [kg·m²] the loop moves.

        Raises:
            ParameterError: ``inertia`` not positive, or ``kP = 0`` (no natural frequency).
        """
        inertia = require_positive("inertia", inertia)
        if self.kP <= 0:
            raise ParameterError("a loop with kP = 0 has no natural frequency")
        return math.sqrt(self.kP / inertia), self.kD / (2.0 * math.sqrt(self.kP * inertia))

    def to_dict(self) -> dict[str, float]:
        """``{"kP": ..., "kD": ..., "kI": ...}`` as floats (JSON-ready)."""
        return {"kP": float(self.kP), "kD": float(self.kD), "kI": float(self.kI)}


@dataclass(frozen=True)
class HoverGains:
    """UAV hover controller gains (Table 3), plus roll/yaw loops for the 3D UAV.

    Attributes:
        z: Altitude loop, eq. 4 [N/m, N·s/m, N/(m·s)] (Table 3: 37, 18, 8).
        phi: Planar attitude (pitch about body y) loop, eq. 5
            [N·m/rad, N·m·s/rad, N·m/(rad·s)] (Table 3: 40, 3, 35).
        roll: Rotation about body x, 3D only; not in the paper: same as ``phi``.
        yaw: Rotation about body z, 3D only; not in the paper: same as ``phi``.
    """

    z: PIDGains = field(default_factory=lambda: PIDGains(37.0, 18.0, 8.0))
    phi: PIDGains = field(default_factory=lambda: PIDGains(40.0, 3.0, 35.0))
    roll: PIDGains = field(default_factory=lambda: PIDGains(40.0, 3.0, 35.0))
    yaw: PIDGains = field(default_factory=lambda: PIDGains(40.0, 3.0, 35.0))

    @classmethod
    def for_robot(
        cls,
        mass_kg: float,
        B_J_diag: tuple[float, float, float] | np.ndarray,
        reference: HoverGains | None = None,
    ) -> HoverGains:
        r"""``reference`` (Table 3) re-derived for a robot of another mass and inertia.

        Each loop of eq. 4-5 moves one inertia: the altitude loop the mass ``m``, the
        pitch, roll and yaw loops the moments ``J_yy``, ``J_xx``, ``J_zz`` about the
        base origin in B. About hover, with the feed-forward and the trim holding the
        equilibrium,

        .. math::

            I\,\ddot e = -k_P e - k_D \dot e - k_I \int_0^t e\,dt
            \;\Rightarrow\;
            s^3 + \frac{k_D}{I} s^2 + \frac{k_P}{I} s + \frac{k_I}{I} = 0 \qquad (H1)

        so ``omega_n^2 = kP / I``, ``2 zeta omega_n = kD / I`` and the integral's
        corner ``kI / kP``. The robot of Table 3 (the paper's 4-DOF UAM,
        :data:`PAPER_GAINS_MASS` and :data:`PAPER_GAINS_INERTIA`) sets them: altitude
        ``omega_n = 2.35`` rad/s, ``zeta = 0.57``; pitch ``omega_n = 6.69`` rad/s,
        ``zeta = 0.25``. The same poles on inertia ``I'`` need every gain of the loop
        times ``I' / I_ref`` (H2), which is what this returns:

        .. math::

            k' = k\,\frac{m'}{m_{ref}} \ (z), \qquad
            k' = k\,\frac{J'_{ii}}{J_{ref,ii}} \ (\text{roll, pitch, yaw}) \qquad (H2)

        The pitch loop's explicit damping then keeps its ``kD dt / J`` as well (the
        discrete stability margin at the same ``dt``).

        Args:
            mass_kg: Mass of the whole UAM [kg].
            B_J_diag: Its principal rotational inertias about the base origin, in B
                (the CRBA's base block at the start) [kg·m²].
            reference: The gains to carry over (default Table 3).

        Raises:
            ParameterError: a mass or inertia that is not positive and finite.
        """
        ref = reference if reference is not None else cls()
        m = check_magnitude("mass", require_positive("mass", mass_kg, "kg"), "kg")
        J = [float(x) for x in np.asarray(B_J_diag, dtype=float).reshape(-1)]
        if len(J) != 3:
            raise ParameterError(f"B_J_diag must be 3 principal inertias [kg·m²], got {J}")
        Jx, Jy, Jz = (
            check_magnitude("inertia", require_positive("inertia", j, "kg·m²")) for j in J
        )
        Rx, Ry, Rz = PAPER_GAINS_INERTIA
        return cls(
            z=ref.z.scaled(m / PAPER_GAINS_MASS),
            phi=ref.phi.scaled(Jy / Ry),
            roll=ref.roll.scaled(Jx / Rx),
            yaw=ref.yaw.scaled(Jz / Rz),
        )

    def to_dict(self) -> dict[str, dict[str, float]]:
        """``{"z": {...}, "phi": {...}, "roll": {...}, "yaw": {...}}`` (JSON-ready)."""
        return {name: getattr(self, name).to_dict() for name in ("z", "phi", "roll", "yaw")}


#: Total mass of the robot Table 3's gains were tuned on, the paper's 4-DOF UAM of
#: Table 1 (4.2 kg UAV, four 0.625 kg links) [kg].
PAPER_GAINS_MASS = 6.7

#: Principal rotational inertias (x, y, z) of that robot about its base origin, in B,
#: at its start posture (the CRBA's base block; UAV and arm) [kg·m²]. With
#: :data:`PAPER_GAINS_MASS` it turns Table 3 into natural frequencies and damping
#: ratios (:meth:`HoverGains.for_robot`); ``tests/test_params.py`` recomputes it.
PAPER_GAINS_INERTIA = (0.8909, 0.8948, 0.8238)

#: The :class:`PaperParams` fields that make the paper's airframe and links (Table 1):
#: all but the number of links and the URDF's joint limits.
_AIRFRAME_FIELDS = (
    "m_uav", "I_uav_yy", "I_uav_xx", "I_uav_zz", "m_link", "I_link_yy", "I_link_xx",
    "I_link_zz", "l_link", "a_link_cog", "x0", "z0",
)  # fmt: skip


def has_paper_airframe(params: PaperParams | None) -> bool:
    """True for the paper's UAV and links (Table 1), whatever the number of links.

    These robots (``UAM.planar(n)``: the paper's 3- and 4-DOF cases and the same
    airframe with 2 or 5 links) fly Table 3 as published; the 3- and 4-DOF UAMs differ
    by 10 % in mass and 25 % in pitch inertia, and the paper gives both the same gains.
    """
    if params is None:
        return False
    paper = PaperParams()
    return all(getattr(params, f) == getattr(paper, f) for f in _AIRFRAME_FIELDS)


#: Simulation settings of Section 4.1.
PAPER_DT = 2e-3
PAPER_K0 = 2e3


# ----------------------------------------------------------------------------- bounds
#: Most arm joints of a model pinuam builds or simulates (the generated ``planar-Ndof``
#: and ``--dof``, or any model given to ``simulate``). Measured on one core: a 100-joint
#: planar UAM builds in 0.3 s and its first 25 steps take 1.2 s; the cost grows as n³
#: (400 joints: 14 s to build, 91 s for 25 steps; 1,000 ran out of memory).
MAX_DOF = 100

#: Most steps of one run: ``t_max / dt`` control steps, or the full plant's physics
#: steps where those are more (a million: 2,000 s at the paper's 2 ms).
MAX_STEPS = 1_000_000

#: Most bytes the arrays of one run may take at their peak (its rows times the columns
#: :func:`pinuam.sim.setup.run_columns` estimates times 8 bytes): 2 GiB.
MAX_RUN_BYTES = 2 * 2**30

#: Largest share of the memory the system reports available that one run may take.
MAX_MEMORY_FRACTION = 0.5

#: Most rays of one workspace scan (the paper's 720 is 0.5°; 100,000 is 0.0036°).
MAX_RAYS = 100_000

#: Largest ``|q0_i|`` of an initial joint angle [rad]: one turn either way holds every
#: posture, and an angle past it is a unit mistake (degrees) or a garbage value.
MAX_JOINT_ANGLE = 2 * math.pi


#: Largest magnitude of a scalar parameter in SI units (a length, time, speed, mass,
#: inertia, gain or weight): 1e12, room for a deliberately extreme weight (``k0 = 1e12``
#: to make a run diverge). Past it a value is a unit mistake or garbage (a ray's
#: ``ta = 1e300`` overflowed ``ta**2``; ``k0 = 1e300`` ran and "diverged").
MAX_MAGNITUDE = 1e12


def check_magnitude(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a float, or a :class:`ParameterError` beyond ±:data:`MAX_MAGNITUDE`.

    Args:
        name: The parameter, for the message.
        value: A number (already checked finite, or refused here).
        unit: Its SI unit, for the message.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not abs(v) <= MAX_MAGNITUDE:
        suffix = f" {unit}" if unit else ""
        raise ParameterError(
            f"{name} must be a finite number within ±{MAX_MAGNITUDE:g}{suffix} "
            f"(pinuam.params.MAX_MAGNITUDE; a unit mistake?), got {v:g}"
        )
    return v


def check_dof(n_dof: Any, name: str = "n_dof", minimum: int = 2) -> int:
    """``n_dof`` as an int, or a :class:`ParameterError` unless in ``minimum``..:data:`MAX_DOF`.

    Args:
        n_dof: Number of arm joints.
        name: What is counted, for the message.
        minimum: Fewest joints allowed (the generated planar UAM needs 2).
    """
    if isinstance(n_dof, bool) or not isinstance(n_dof, int) or not minimum <= n_dof <= MAX_DOF:
        raise ParameterError(
            f"{name} must be an integer >= {minimum} and <= {MAX_DOF} (pinuam.params.MAX_DOF), "
            f"got {n_dof!r}"
        )
    return int(n_dof)


def check_steps(steps: float, what: str = "T / dt") -> None:
    """Raise :class:`ParameterError` unless ``steps`` is finite and at most :data:`MAX_STEPS`.

    Args:
        steps: Steps of the run, as the float ``T / dt`` (so an overflow is caught too).
        what: How the steps were counted, for the message.
    """
    if not math.isfinite(steps) or steps > MAX_STEPS:
        raise ParameterError(
            f"{what} gives {steps:.3g} steps, over the limit of {MAX_STEPS} "
            "(pinuam.params.MAX_STEPS); use a longer dt or a shorter t_max"
        )


def available_memory() -> int | None:
    """The memory the system reports available [bytes] (Linux ``MemAvailable``), or ``None``."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def check_run_memory(rows: int, columns: int, runs: int = 1) -> None:
    """Raise :class:`ParameterError` when ``rows x columns`` float64 values exceed the cap.

    The cap is :data:`MAX_RUN_BYTES`, and no more than :data:`MAX_MEMORY_FRACTION` of
    :func:`available_memory` where the system tells it. It holds for one run, and for
    the ``runs`` runs of a batch that advance together (their rows summed).
    """
    need = int(rows) * int(columns) * 8
    avail = available_memory()
    cap, limit = MAX_RUN_BYTES, f"{MAX_RUN_BYTES / 2**20:.0f} MiB (pinuam.params.MAX_RUN_BYTES)"
    if avail is not None and MAX_MEMORY_FRACTION * avail < cap:
        cap = int(MAX_MEMORY_FRACTION * avail)
        limit = (
            f"{cap / 2**20:.0f} MiB, {MAX_MEMORY_FRACTION:g} of the memory available "
            "(pinuam.params.MAX_MEMORY_FRACTION)"
        )
    if need > cap:
        who = "the run's arrays" if runs == 1 else f"the arrays of a batch of {runs} runs"
        fewer = "" if runs == 1 else " or fewer runs"
        raise ParameterError(
            f"{who} ({rows} rows x {columns} columns) need {need / 2**20:.0f} MiB, over the "
            f"limit of {limit}; use a longer dt or a shorter t_max{fewer}"
        )


def check_rays(rays: Any) -> int:
    """``rays`` as an int, or a :class:`ParameterError` unless it is in 1..:data:`MAX_RAYS`."""
    if isinstance(rays, bool) or not isinstance(rays, int) or not 1 <= rays <= MAX_RAYS:
        raise ParameterError(
            f"rays must be a positive integer, at most {MAX_RAYS} (pinuam.params.MAX_RAYS), "
            f"got {rays!r}"
        )
    return int(rays)


def check_joint_angles(q: Any, n: int, name: str = "q0", limits: Any = None) -> np.ndarray:
    """``q`` as a float array of ``n`` finite angles within :data:`MAX_JOINT_ANGLE` [rad].

    Args:
        q: The angles.
        n: How many there must be.
        name: What they are, for the message.
        limits: Joint position limits (each joint's finite ``|lower|``, ``|upper|``) that
            widen the bound of that joint where they reach past it [rad].

    Raises:
        ParameterError: not numbers, the wrong count, non-finite or absurd values.
    """
    try:
        arr = np.asarray(q, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be {n} joint angles [rad], got {q!r}") from None
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must hold {n} finite joint angles [rad], got {q!r}")
    bound = np.full(n, MAX_JOINT_ANGLE)
    for lim in () if limits is None else limits:
        a = np.abs(np.asarray(lim, dtype=float).reshape(-1))
        bound = np.maximum(bound, np.where(np.isfinite(a), a, 0.0))
    over = np.abs(arr) > bound
    if np.any(over):
        i = int(np.argmax(over))
        raise ParameterError(
            f"{name}[{i}] = {arr[i]:.6g} rad is beyond ±{bound[i]:.6g} rad "
            "(pinuam.params.MAX_JOINT_ANGLE, one turn either way, or the joint's limits; "
            "degrees given?)"
        )
    return arr
