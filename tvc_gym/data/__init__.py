"""Shipped vehicle data: presets (``vehicles/<name>.yaml``) and their aerodynamic tables.

Each preset ``vehicles/<name>.yaml`` names its table file (``vehicles/<name>_aero.yaml``, written by
``python -m tvc_gym.data.aero_build``). Every number carries its ``source``; ``docs/vehicle.md``
tabulates them against the paper. Load presets with ``tvc_gym.vehicle.load_vehicle``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

AERO_TABLE_SUFFIX = "_aero"
"""File-stem suffix of aerodynamic table files (they are not presets)."""


def vehicles_dir() -> Path:
    """Directory holding the shipped vehicle files.

    The package is installed as plain files (it is not zip-safe): table files are found relative
    to the preset that names them.
    """
    return Path(str(resources.files(__name__).joinpath("vehicles")))
