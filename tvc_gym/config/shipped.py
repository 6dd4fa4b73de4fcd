"""The configuration files shipped with the package (``configs/`` of the repository).

The repository's top-level ``configs/`` installs as the package ``tvc_gym.configs`` (package data,
``pyproject.toml``), so a shipped file is found as a package resource, the same in a checkout, an
editable install and a wheel; never relative to a source file or the working directory. The
package is installed as plain files (not zipped), so the resource is a real path. Example::

    shipped_config("agents/pid.yaml")         # .../tvc_gym/configs/agents/pid.yaml in a wheel
    shipped_config("benchmark/default.yaml")  # the default benchmark suite
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["CONFIGS_PACKAGE", "shipped_config", "shipped_config_dir"]

CONFIGS_PACKAGE = "tvc_gym.configs"
"""The package that holds the shipped YAML (``agents/``, ``benchmark/``, ``env/``, ``train/``)."""


def shipped_config_dir(kind: str = "") -> Path:
    """The folder of the shipped configs of ``kind`` (``"agents"``; ``""``: the root).

    Raises:
        FileNotFoundError: If the package has no such folder, naming the path.
    """
    root = Path(str(resources.files(CONFIGS_PACKAGE)))
    folder = root / kind if kind else root
    if not folder.is_dir():
        raise FileNotFoundError(f"shipped config folder not found: {folder}")
    return folder


def shipped_config(relative: str) -> Path:
    """The shipped config file at ``relative`` (``"agents/lqr.yaml"``) inside ``tvc_gym.configs``.

    Raises:
        FileNotFoundError: If the package does not ship it, naming the path (a broken install or
            a mistyped name: never read as an empty configuration).
    """
    path = Path(str(resources.files(CONFIGS_PACKAGE))) / relative
    if not path.is_file():
        raise FileNotFoundError(f"shipped config file not found: {path} (is tvc-gym installed?)")
    return path
