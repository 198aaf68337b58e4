r"""Disturbances and uncertainty of the full plant, all seeded and reproducible.

* :class:`Wind`: a force on the base: a constant mean plus gusts. The gusts are a
  first-order Gauss-Markov (Ornstein-Uhlenbeck) process per inertial axis, the simplest
  coloured-noise model with a correlation time, used here instead of the Dryden spectra
  (MIL-F-8785C), whose first-order form it matches for the longitudinal component:

  .. math:: g_{k+1} = g_k\,e^{-\Delta/\tau_g} + \sigma_g \sqrt{1 - e^{-2\Delta/\tau_g}}\;n_k,
            \qquad n_k \sim \mathcal N(0, I)

  (stationary standard deviation ``sigma_g``, correlation time ``tau_g``) on a fixed
  grid ``Delta`` = :data:`GUST_GRID`, held in between, so that a seed gives the same gust
  history for any physics step. The force acts at the UAV CoG, in W.
* :class:`SensorNoise`: white Gaussian noise on the state the controllers see (the IK,
  the UAV controller), never on the state the physics integrates.
* :class:`ModelMismatch`: the plant's bodies differ from the model the controllers use:
  masses, rotational inertias and CoG offsets scaled by factors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import ParameterError

__all__ = [
    "GUST_GRID",
    "NOISE_PRESETS",
    "WIND_PRESETS",
    "ModelMismatch",
    "SensorNoise",
    "Wind",
    "WindProcess",
    "perturbed_model",
]

#: Time step of the gust process [s]: gusts are held over it (10 ms, well below any gust
#: correlation time of interest), so their history does not depend on the physics step.
GUST_GRID = 0.01

#: Named winds: mean force along +x_W [N], gust standard deviation [N], correlation [s].
WIND_PRESETS: dict[str, tuple[float, float, float]] = {
    "none": (0.0, 0.0, 1.0),
    "breeze": (1.0, 0.3, 2.0),
    "gusty": (2.0, 1.0, 1.0),
    "storm": (5.0, 2.5, 0.5),
}

#: Named noise levels (position [m], attitude [rad], velocity [m/s], rate [rad/s], joint
#: [rad], joint rate [rad/s]): ``low`` is a good motion-capture system and 12-bit
#: encoders, ``high`` five times that.
NOISE_PRESETS: dict[str, tuple[float, float, float, float, float, float]] = {
    "none": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "low": (1e-3, 1e-3, 5e-3, 5e-3, 1.5e-3, 5e-3),
    "high": (5e-3, 5e-3, 2.5e-2, 2.5e-2, 7.5e-3, 2.5e-2),
}


def _nonneg(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ParameterError(f"{name} must be non-negative and finite, got {value!r}")
    return v


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"{name} must be positive and finite, got {value!r}")
    return v


@dataclass(frozen=True)
class Wind:
    """Wind as a force on the UAV: constant plus gusts (module docstring).

    Attributes:
        W_f_mean: Mean force in W (3) [N].
        gust_std: Stationary standard deviation of the gust force per axis [N].
        gust_tau: Correlation time of the gusts [s].
        seed: Seed of the gust process.
    """

    W_f_mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_std: float = 0.0
    gust_tau: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        """Validate the parameters."""
        f = tuple(float(x) for x in self.W_f_mean)
        if len(f) != 3 or not all(math.isfinite(x) for x in f):
            raise ParameterError(f"W_f_mean must be 3 finite forces [N], got {self.W_f_mean!r}")
        object.__setattr__(self, "W_f_mean", f)
        object.__setattr__(self, "gust_std", _nonneg("gust_std", self.gust_std))
        object.__setattr__(self, "gust_tau", _positive("gust_tau", self.gust_tau))

    @classmethod
    def preset(cls, name: str, seed: int = 0) -> Wind:
        """A named wind (:data:`WIND_PRESETS`): mean force along +x_W, gusts on every axis.

        Raises:
            ParameterError: an unknown name.
        """
        try:
            mean, std, tau = WIND_PRESETS[str(name).strip().lower()]
        except KeyError:
            raise ParameterError(
                f"unknown wind {name!r}; choose one of: {', '.join(WIND_PRESETS)}"
            ) from None
        return cls((mean, 0.0, 0.0), std, tau, seed)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready parameters."""
        return {
            "W_f_mean_N": list(self.W_f_mean),
            "gust_std_N": self.gust_std,
            "gust_tau_s": self.gust_tau,
            "seed": self.seed,
        }


class WindProcess:
    """The wind force of one run, advanced step by step (seeded).

    The gusts are drawn on a fixed time grid (:data:`GUST_GRID`, held in between), not per
    physics step: a seed gives the same gust history whatever the physics step is.
    """

    def __init__(self, wind: Wind, h: float) -> None:
        """Start the process at its mean (no gust yet) for steps of ``h`` [s]."""
        self.mean = np.array(wind.W_f_mean)
        self.rng = np.random.default_rng(wind.seed)
        self.decay = math.exp(-GUST_GRID / wind.gust_tau)
        self.kick = wind.gust_std * math.sqrt(1.0 - self.decay**2)
        self.gust = np.zeros(3)
        self.h, self.t, self.t_next = float(h), 0.0, 0.0
        self.active = bool(np.any(self.mean) or wind.gust_std > 0)

    def current(self) -> np.ndarray:
        """The force of the current step, in W (3) [N] (no new gust drawn)."""
        return self.mean + self.gust

    def step(self) -> np.ndarray:
        """The force over the next step of ``h``, in W (3) [N]."""
        if self.kick:
            while self.t >= self.t_next - 1e-12:  # the grid points this step reaches
                self.gust = self.gust * self.decay + self.kick * self.rng.standard_normal(3)
                self.t_next += GUST_GRID
        self.t += self.h
        return self.mean + self.gust


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the noise on the state the controllers see (SI units).

    Attributes:
        position: Base position, per W axis [m].
        attitude: Base attitude, a random rotation vector per B axis [rad].
        velocity: Base linear velocity, per B axis [m/s].
        rate: Base angular velocity, per B axis [rad/s].
        joint: Joint angles [rad].
        joint_rate: Joint rates [rad/s].
        seed: Seed.
    """

    position: float = 0.0
    attitude: float = 0.0
    velocity: float = 0.0
    rate: float = 0.0
    joint: float = 0.0
    joint_rate: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        """Validate: every level non-negative and finite."""
        for name in ("position", "attitude", "velocity", "rate", "joint", "joint_rate"):
            object.__setattr__(self, name, _nonneg(f"noise {name}", getattr(self, name)))

    @property
    def active(self) -> bool:
        """True when any level is non-zero."""
        levels = (self.position, self.attitude, self.velocity, self.rate, self.joint)
        return any(levels) or bool(self.joint_rate)

    @classmethod
    def preset(cls, name: str, seed: int = 0) -> SensorNoise:
        """A named noise level (:data:`NOISE_PRESETS`).

        Raises:
            ParameterError: an unknown name.
        """
        try:
            levels = NOISE_PRESETS[str(name).strip().lower()]
        except KeyError:
            raise ParameterError(
                f"unknown noise {name!r}; choose one of: {', '.join(NOISE_PRESETS)}"
            ) from None
        return cls(*levels, seed=seed)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready levels."""
        return {
            "position_m": self.position,
            "attitude_rad": self.attitude,
            "velocity_mps": self.velocity,
            "rate_radps": self.rate,
            "joint_rad": self.joint,
            "joint_rate_radps": self.joint_rate,
            "seed": self.seed,
        }


@dataclass(frozen=True)
class ModelMismatch:
    """How the plant's bodies differ from the controllers' model, as factors (1 = none).

    Attributes:
        mass: Factor on every body's mass.
        inertia: Factor on every body's rotational inertia about its CoG.
        cog: Factor on every body's CoG offset from its joint.
        friction: Factor on every joint's URDF damping and Coulomb friction (the plant's;
            the servos' friction feed-forward keeps the controllers' model's).
    """

    mass: float = 1.0
    inertia: float = 1.0
    cog: float = 1.0
    friction: float = 1.0

    def __post_init__(self) -> None:
        """Validate: positive finite factors (a zero mass is not a body)."""
        for name in ("mass", "inertia", "cog", "friction"):
            object.__setattr__(self, name, _positive(f"mismatch {name}", getattr(self, name)))

    @property
    def active(self) -> bool:
        """True when any factor differs from 1."""
        return (self.mass, self.inertia, self.cog, self.friction) != (1.0, 1.0, 1.0, 1.0)

    @classmethod
    def parse(cls, text: str) -> ModelMismatch:
        """``"mass=1.1,inertia=0.9,cog=1.2,friction=2"`` (any subset) as a mismatch.

        Raises:
            ParameterError: an unknown key or a bad number.
        """
        kw: dict[str, float] = {}
        for item in filter(None, (s.strip() for s in str(text).split(","))):
            key, _, value = item.partition("=")
            if key.strip() not in ("mass", "inertia", "cog", "friction"):
                raise ParameterError(
                    f"unknown mismatch {key.strip()!r} in {text!r}; "
                    "use mass=, inertia=, cog=, friction="
                )
            try:
                kw[key.strip()] = float(value)
            except ValueError:
                raise ParameterError(f"bad mismatch factor {value!r} in {text!r}") from None
        return cls(**kw)

    def to_dict(self) -> dict[str, float]:
        """JSON-ready factors."""
        return {"mass": self.mass, "inertia": self.inertia, "cog": self.cog,
                "friction": self.friction}  # fmt: skip


def perturbed_model(model: pin.Model, mismatch: ModelMismatch) -> pin.Model:
    """A copy of ``model`` whose bodies carry the ``mismatch`` factors (the plant's truth)."""
    out = pin.Model(model)
    for i in range(1, out.njoints):
        Y = out.inertias[i]
        out.inertias[i] = pin.Inertia(
            Y.mass * mismatch.mass,
            np.asarray(Y.lever) * mismatch.cog,
            np.asarray(Y.inertia) * mismatch.inertia,
        )
    out.damping = np.asarray(model.damping) * mismatch.friction
    out.friction = np.asarray(model.friction) * mismatch.friction
    return out
