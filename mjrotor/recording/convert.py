"""The one place where mjrotor's quaternion order meets Rerun's.

mjrotor (like MuJoCo) stores quaternions as w, x, y, z; Rerun takes x, y, z, w.
"""

from __future__ import annotations

import numpy as np


def quat_wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """(..., 4) w x y z -> (..., 4) x y z w, as a new contiguous float64 array."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1] != 4:
        raise ValueError(f"quaternions need 4 components, got shape {q.shape}")
    return np.ascontiguousarray(q[..., [1, 2, 3, 0]])
