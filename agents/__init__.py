"""Controllers with one batched interface (PID, LQR, SB3 policies), installed as ``tvc_gym.agents``.

The repo keeps this folder at its top level; the wheel installs it as ``tvc_gym.agents`` (see
``pyproject.toml``), its only name: importing it as a top-level ``agents`` is refused, so no file
is importable under two names (two module objects, two copies of every class).
"""

if __name__ != "tvc_gym.agents":
    raise ImportError(
        f"this package is tvc_gym.agents; import it under that name, not as {__name__!r}"
    )
