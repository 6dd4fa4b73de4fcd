"""``tvc_gym``'s own namespace: the public API re-exported lazily, the ids registered on import."""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_public_api_is_the_modules_own_objects():
    import tvc_gym
    from tvc_gym.physics.simulator import Simulator
    from tvc_gym.vehicle import Vehicle, load_vehicle

    assert tvc_gym.load_vehicle is load_vehicle
    assert tvc_gym.Vehicle is Vehicle
    assert tvc_gym.Simulator is Simulator
    with pytest.raises(AttributeError, match="no attribute 'Simulater'"):
        tvc_gym.Simulater  # noqa: B018


def test_import_registers_the_ids_without_loading_the_physics():
    code = (
        "import sys, gymnasium as gym, tvc_gym\n"
        "assert {'TvcGym/AttitudeTracking-v0', 'TvcGym/Hover-v0'} <= set(gym.registry)\n"
        "print('tvc_gym.physics.simulator' in sys.modules)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "False"
