"""Register the TvcGym ids whenever gymnasium is imported, in any process of the install.

gymnasium >= 1.0 has no plugin entry points (its ``gymnasium.envs`` group was removed), so a
process that never imports ``tvc_gym`` (a Ray or subprocess worker, CleanRL's script) would not
know ``TvcGym/...``. The install ships ``tvc_gym-gymnasium.pth`` (``setup.py``), whose one line
executes this file's text at interpreter start-up: it adds an import hook that, right after
``gymnasium`` finishes importing, imports ``tvc_gym`` (which registers the ids) and removes
itself. Nothing is imported at start-up (not even ``tvc_gym``); a process that never imports
gymnasium pays one string comparison per import. ``TVC_GYM_NO_AUTOREGISTER=1`` turns it off.

This file is executed as text (its module name is never imported at start-up), so it imports
only the standard library.
"""

import os
import sys


class _RegisterAfterGymnasium:
    """``sys.meta_path`` finder: wraps gymnasium's loader to import ``tvc_gym`` after it."""

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)  # once, and the real finders find the real spec
        import importlib.util

        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return spec
        loader = spec.loader
        exec_module = loader.exec_module

        def exec_then_register(module):
            exec_module(module)
            try:
                import tvc_gym  # noqa: F401 (registers the ids)
            except Exception as exc:  # a broken install must not break gymnasium itself
                import warnings

                message = f"tvc_gym could not register its gymnasium ids: {exc!r}"
                warnings.warn(message, stacklevel=2)

        loader.exec_module = exec_then_register
        return spec


if not os.environ.get("TVC_GYM_NO_AUTOREGISTER") and "gymnasium" not in sys.modules:
    if not any(type(f).__name__ == "_RegisterAfterGymnasium" for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterAfterGymnasium())
