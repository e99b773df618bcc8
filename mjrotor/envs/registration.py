"""The Gymnasium ids, registered without importing Gymnasium (or numba) before an environment is made.

``import mjrotor`` (and ``import mjrotor.envs``) calls :func:`register_when_gymnasium_loads`: if
Gymnasium is already imported the ids are registered at once; otherwise a hook on Python's import
system registers them the moment Gymnasium's own import finishes, so ``import mjrotor`` stays
cheap (``mjrotor run`` never imports Gymnasium) and ``gymnasium.make("mjrotor/Hover-v0")`` works
after ``import mjrotor`` in either order. ``gymnasium.make("mjrotor.envs:mjrotor/Hover-v0")``
needs no import at all: Gymnasium imports ``mjrotor.envs`` itself. The entry points are strings:
registering imports nothing of mjrotor's environments; making one does.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import sys
from types import ModuleType

IDS = {"hover": "mjrotor/Hover-v0", "waypoints": "mjrotor/Waypoints-v0", "track": "mjrotor/Track-v0"}
ENTRY_POINT = "mjrotor.envs.single:RotorEnv"
VECTOR_ENTRY_POINT = "mjrotor.envs.vector:RotorVectorEnv"


def register() -> None:
    """Register the ids with Gymnasium (imports it; again is harmless)."""
    import gymnasium

    for task, env_id in IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                           kwargs={"task": task})


class _RegisterAfter(importlib.abc.Loader):
    """Gymnasium's own loader, then :func:`register` once its module has run."""

    def __init__(self, loader: importlib.abc.Loader) -> None:
        self.loader = loader

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self.loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self.loader.exec_module(module)
        register()


class _GymnasiumHook(importlib.abc.MetaPathFinder):
    """Finds nothing itself: wraps the loader of the real ``gymnasium`` package when it is imported."""

    def find_spec(self, name: str, path=None, target=None) -> importlib.machinery.ModuleSpec | None:
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)  # once: find the real package with the other finders
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.loader is not None:
            spec.loader = _RegisterAfter(spec.loader)
        return spec


def register_when_gymnasium_loads() -> None:
    """Register the ids now if Gymnasium is imported, else as soon as it is (see the module docstring)."""
    if "gymnasium" in sys.modules:
        register()
    elif not any(isinstance(f, _GymnasiumHook) for f in sys.meta_path):
        sys.meta_path.insert(0, _GymnasiumHook())
