"""Rotations in the paper's convention, batched over leading dimensions.

R = R(psi, Z) R(theta, Y) R(phi, X) (eqs. 2-5) maps body-frame vectors to the E-frame.
Quaternions are stored w, x, y, z (MuJoCo's order) everywhere in mjrotor; only the recorder
converts to Rerun's x, y, z, w.
"""

from __future__ import annotations

import numpy as np


def euler_to_matrix(euler: np.ndarray) -> np.ndarray:
    """R(eta) of eq. (2) from eta = [phi, theta, psi]; (..., 3) -> (..., 3, 3)."""
    phi, theta, psi = np.moveaxis(np.asarray(euler, dtype=float), -1, 0)
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    R = np.empty(np.shape(phi) + (3, 3))
    R[..., 0, 0] = cp * ct
    R[..., 0, 1] = cp * st * sf - sp * cf
    R[..., 0, 2] = cp * st * cf + sp * sf
    R[..., 1, 0] = sp * ct
    R[..., 1, 1] = sp * st * sf + cp * cf
    R[..., 1, 2] = sp * st * cf - cp * sf
    R[..., 2, 0] = -st
    R[..., 2, 1] = ct * sf
    R[..., 2, 2] = ct * cf
    return R


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of unit quaternions (w, x, y, z); (..., 4) -> (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = np.moveaxis(q, -1, 0)
    R = np.empty(np.shape(w) + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """eta = [phi, theta, psi] (Z-Y-X, eq. 2) of quaternions (w, x, y, z); (..., 4) -> (..., 3)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = np.moveaxis(q, -1, 0)
    phi = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([phi, theta, psi], axis=-1)


def euler_to_quat(euler: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of eta = [phi, theta, psi]; (..., 3) -> (..., 4)."""
    phi, theta, psi = np.moveaxis(np.asarray(euler, dtype=float) * 0.5, -1, 0)
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.stack(
        [
            cp * ct * cf + sp * st * sf,
            cp * ct * sf - sp * st * cf,
            cp * st * cf + sp * ct * sf,
            sp * ct * cf - cp * st * sf,
        ],
        axis=-1,
    )


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def rotation_angle_between(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Angle (rad) of the relative rotation between two attitudes (quaternions w, x, y, z)."""
    # 2 atan2(|vec|, |w|) of the relative quaternion is accurate for small angles too
    rel = quat_multiply(quat_conjugate(qa), qb)
    vec = np.linalg.norm(rel[..., 1:], axis=-1)
    return 2.0 * np.arctan2(vec, np.abs(rel[..., 0]))


def euler_rate_matrix(euler: np.ndarray, singular_cos: float = 1e-6) -> np.ndarray:
    """Omega_B(eta) of eq. (6): eta_dot = Omega_B omega^B. Raises near |theta| = 90 deg."""
    phi, theta = np.asarray(euler, dtype=float)[..., 0], np.asarray(euler, dtype=float)[..., 1]
    ct = np.cos(theta)
    if np.any(np.abs(ct) < singular_cos):
        raise FloatingPointError(f"Euler-angle singularity: |theta| = {np.degrees(np.max(np.abs(theta))):.6f} deg")
    cf, sf, tt = np.cos(phi), np.sin(phi), np.tan(theta)
    M = np.zeros(np.shape(phi) + (3, 3))
    M[..., 0, 0] = 1.0
    M[..., 0, 1] = sf * tt
    M[..., 0, 2] = cf * tt
    M[..., 1, 1] = cf
    M[..., 1, 2] = -sf
    M[..., 2, 1] = sf / ct
    M[..., 2, 2] = cf / ct
    return M
