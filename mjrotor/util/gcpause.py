"""Python's cyclic garbage collector paused while a spec is read and built.

Reading a large spec creates its objects (YAML nodes, dicts, pydantic models, rotors) faster than
any of them become garbage, and the collector traverses all of them again at every full
collection it triggers meanwhile: for 10,000 rotors that made the load 17x slower than for 1,000
instead of 10x (with it paused: 11x; scripts/bench_rotors.py). Nothing is lost by the pause: the
collector runs again on leaving, and the input it covers is bounded (the YAML limits of
:mod:`mjrotor.util.yamlsafe`).
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """The collector off inside, back on after if it was on before (nesting is safe: an inner
    pause leaves it off for the outer one)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
