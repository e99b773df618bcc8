"""Python's cyclic garbage collector paused while a spec is read and built.

Reading a large spec creates its objects (YAML nodes, dicts, pydantic models, rotors) faster than
any of them become garbage, and the collector traverses all of them again at every full
collection it triggers meanwhile: ``parse_airframe_text`` of 10,000 rotors took 17x the CPU time
of 1,000 (1.29 s against 0.075 s, best of 3), 11x with the collector paused (0.70 s against
0.064 s), on a loaded 2-core machine. Nothing is lost by the pause: the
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
