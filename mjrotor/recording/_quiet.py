"""Keep Rerun's Rust logger quiet: imported by :mod:`mjrotor.recording` before anything imports rerun.

Rerun logs a failed write (a full disk) as ERROR and WARN lines on stderr; mjrotor's writer reports
the failure itself, in one line (:mod:`mjrotor.recording.writer`). A ``RUST_LOG`` the user set is kept.
"""

from __future__ import annotations

import os

os.environ.setdefault("RUST_LOG", "off")
