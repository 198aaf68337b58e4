"""The result of one simulation: time series, metrics and the ``.npz`` schema.

Rows are samples ``k = 0..N`` at ``t_k = k dt``; row 0 is the initial hover
state. Row ``k`` holds the state reached at the end of loop step ``k`` and the
quantities computed during that step (``qd_k``, base acceleration, controls).

``.npz`` schema (:meth:`Result.save`), one row per time step:

===============  =========  ==================================================
key              shape      content
===============  =========  ==================================================
``t``            (N,)       time [s]
``base``         (N, 3)     planar base pose in W: x [m], z [m], phi [rad]
``q``, ``qd``    (N, n)     joint angles [rad] and rates [rad/s]
``ee``           (N, 2)     EE position in W: x, z [m]
``ee_des``       (N, 2)     desired EE position in W: x, z [m]
``torque``       (N,)       torque of the arm on the UAV about body y at the UAV CoG [N·m]
``meta``         ()         JSON string: n_dof, controller, trajectory, dt, k0, version, ...
``W_p_B``        (N, 3)     base position in W [m]
``W_quat_B``     (N, 4)     base orientation, quaternion x, y, z, w
``B_nu_B``       (N, 6)     base twist in B: linear [m/s], angular [rad/s]
``B_a_B``        (N, 6)     base spatial acceleration in B [m/s², rad/s²]
``W_p_EE``       (N, 3)     EE position in W [m]
``W_p_EE_des``   (N, 3)     desired EE position in W [m]
``U``            (N, 4)     U1 [N], body torque x, y, z [N·m]
``B_w_arm``      (N, 6)     wrench of the arm on the UAV at its CoG in B [N, N·m]
``B_p_G``        (N, 3)     arm CoG relative to the UAV CoG in B [m]
===============  =========  ==================================================
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .fileio import atomic_output

#: Stop reasons a run can end with.
STOP_REASONS = (
    "completed",  # the trajectory ran to its end
    "time_cap",  # the simulated time reached t_max first
    "joint_speed",  # a joint rate exceeded the threshold
    "uav_translation",  # the UAV's horizontal translation exceeded the threshold
    "ee_error",  # the EE position error exceeded the threshold
    "singular",  # J J^T became singular
    "joint_limit",  # a joint position or velocity limit could not be respected
    "diverged",  # non-finite state or the UAV tilted past the divergence limit
)

#: Metric keys printed by ``pinuam simulate --json`` (a public contract).
METRIC_KEYS = (
    "max_rotation_rad",
    "max_translation_right_m",
    "max_translation_left_m",
    "max_torque_Nm",
    "max_ee_error_m",
    "max_joint_speed_radps",
    "stop_reason",
    "sim_time_s",
    "wall_time_s",
)


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) from quaternions (N, 4) in x, y, z, w order."""
    x, y, z, w = np.moveaxis(np.asarray(quat, float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


@dataclass
class Result:
    """Time series and metrics of one run (see the module docstring for the rows)."""

    t: np.ndarray
    W_p_B: np.ndarray
    W_quat_B: np.ndarray
    B_nu_B: np.ndarray
    B_a_B: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    W_p_EE: np.ndarray
    W_p_EE_des: np.ndarray
    U: np.ndarray
    B_w_arm: np.ndarray
    B_p_G: np.ndarray
    stop_reason: str
    meta: dict = field(default_factory=dict)
    wall_time_s: float = float("nan")

    # ------------------------------------------------------------------ derived series
    @property
    def n_steps(self) -> int:
        """Number of loop steps taken (rows - 1)."""
        return len(self.t) - 1

    @property
    def dt(self) -> float:
        return float(self.meta.get("dt", self.t[1] - self.t[0] if len(self.t) > 1 else 0.0))

    @property
    def W_R_B(self) -> np.ndarray:
        """Base orientation matrices (N, 3, 3)."""
        return quat_to_matrix(self.W_quat_B)

    @property
    def phi(self) -> np.ndarray:
        """Planar attitude: rotation about +y [rad], ``atan2(R02, R22)``."""
        R = self.W_R_B
        return np.arctan2(R[:, 0, 2], R[:, 2, 2])

    @property
    def tilt(self) -> np.ndarray:
        """Angle between the body z axis and the vertical [rad] (= |phi| when planar)."""
        R = self.W_R_B
        return np.arctan2(np.hypot(R[:, 0, 2], R[:, 1, 2]), R[:, 2, 2])

    @property
    def base(self) -> np.ndarray:
        """(N, 3): x [m], z [m], phi [rad] in W — the paper's planar base state."""
        return np.column_stack([self.W_p_B[:, 0], self.W_p_B[:, 2], self.phi])

    @property
    def torque(self) -> np.ndarray:
        """Torque of the arm on the UAV about body y through the UAV CoG [N·m]."""
        return self.B_w_arm[:, 4]

    @property
    def ee_error(self) -> np.ndarray:
        """EE position error ``|W_p_EE - W_p_EE_des|`` [m]."""
        return np.linalg.norm(self.W_p_EE - self.W_p_EE_des, axis=1)

    @property
    def translation(self) -> np.ndarray:
        """Horizontal displacement of the UAV CoG from its start, signed x [m]."""
        return self.W_p_B[:, 0] - self.W_p_B[0, 0]

    @property
    def horizontal_translation(self) -> np.ndarray:
        """Horizontal distance of the UAV from its start, ``hypot(dx, dy)`` [m]."""
        d = self.W_p_B[:, :2] - self.W_p_B[0, :2]
        return np.hypot(d[:, 0], d[:, 1])

    # ------------------------------------------------------------------ metrics
    def metrics(self) -> dict:
        """The metrics of ``pinuam simulate --json`` (keys :data:`METRIC_KEYS`, SI units)."""
        dx = self.translation
        horizontal = self.B_w_arm[:, 3:5]
        return {
            "max_rotation_rad": float(np.max(self.tilt)),
            "max_translation_right_m": float(max(0.0, np.max(dx))),
            "max_translation_left_m": float(max(0.0, -np.min(dx))),
            "max_torque_Nm": float(np.max(np.hypot(horizontal[:, 0], horizontal[:, 1]))),
            "max_ee_error_m": float(np.max(self.ee_error)),
            "max_joint_speed_radps": float(np.max(np.abs(self.qd))) if self.qd.size else 0.0,
            "stop_reason": self.stop_reason,
            "sim_time_s": float(self.t[-1]),
            "wall_time_s": float(self.wall_time_s),
        }

    def summary(self) -> str:
        m = self.metrics()
        return "\n".join(f"{k:>26}: {v}" for k, v in m.items())

    # ------------------------------------------------------------------ persistence
    def arrays(self) -> dict:
        """All arrays of the ``.npz`` schema."""
        return {
            "t": self.t,
            "base": self.base,
            "q": self.q,
            "qd": self.qd,
            "ee": self.W_p_EE[:, [0, 2]],
            "ee_des": self.W_p_EE_des[:, [0, 2]],
            "torque": self.torque,
            "W_p_B": self.W_p_B,
            "W_quat_B": self.W_quat_B,
            "B_nu_B": self.B_nu_B,
            "B_a_B": self.B_a_B,
            "W_p_EE": self.W_p_EE,
            "W_p_EE_des": self.W_p_EE_des,
            "U": self.U,
            "B_w_arm": self.B_w_arm,
            "B_p_G": self.B_p_G,
        }

    def save(self, path: str | os.PathLike) -> Path:
        """Write the ``.npz`` atomically (a temporary file renamed into place).

        Raises:
            FileNotFoundError: the output folder does not exist.
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = (
                path.with_suffix(path.suffix + ".npz") if path.suffix else path.with_suffix(".npz")
            )
        meta = dict(self.meta)
        meta.update(stop_reason=self.stop_reason, wall_time_s=self.wall_time_s)
        with atomic_output(path, suffix=".tmp.npz") as tmp:
            np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **self.arrays())
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> Result:
        """Read a ``.npz`` written by :meth:`save`.

        Raises:
            FileNotFoundError: no such file.
            ValueError: the file is not a pinuam result.
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"result file not found: {path}")
        keys = ("t", "W_p_B", "W_quat_B", "B_nu_B", "B_a_B", "q", "qd", "W_p_EE",
                "W_p_EE_des", "U", "B_w_arm", "B_p_G")
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in ("meta", *keys) if k not in z.files]
                if missing:
                    raise ValueError(f"no {', '.join(missing)}")
                meta = json.loads(str(z["meta"]))
                fields = {k: z[k] for k in keys}
        except (ValueError, OSError, EOFError, AttributeError, zipfile.BadZipFile) as exc:
            # AttributeError: np.load gave a plain array (a .npy), not an archive
            reason = " ".join(str(exc).split()) or type(exc).__name__
            if "pickle" in reason or isinstance(exc, AttributeError):
                reason = "not an .npz archive"
            raise ValueError(f"{path} is not a pinuam result file ({reason})") from None
        return cls(
            **fields,
            stop_reason=meta.pop("stop_reason", "completed"),
            wall_time_s=float(meta.pop("wall_time_s", float("nan"))),
            meta=meta,
        )
