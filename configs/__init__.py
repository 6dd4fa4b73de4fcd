"""The default configs, shipped as package data of ``tvc_gym.configs`` (YAML files only).

Like ``agents/``, this folder installs under ``tvc_gym`` only; importing it as a top-level
``configs`` is refused, so no file is importable under two names.
"""

if __name__ != "tvc_gym.configs":
    raise ImportError(
        f"this package is tvc_gym.configs; import it under that name, not as {__name__!r}"
    )
