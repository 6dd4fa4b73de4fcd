"""Gain files: shipped as package data, a missing file is an error naming it, never ``{}``."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest

from tvc_gym.agents.gains import GAIN_DIR, gains_for, load_gain_file, shipped_gain_file
from tvc_gym.agents.lqr import LQR_FILE, LQRConfig
from tvc_gym.agents.pid import PID_FILE
from tvc_gym.agents.pid_gains import PIDGains
from tvc_gym.config.reading import ConfigError


def test_shipped_gain_files_are_package_data():
    shipped = Path(str(resources.files("tvc_gym.configs").joinpath("agents")))
    assert GAIN_DIR == shipped
    assert PID_FILE == shipped / "pid.yaml" and PID_FILE.is_file()
    assert LQR_FILE == shipped / "lqr.yaml" and LQR_FILE.is_file()
    for path, model in ((PID_FILE, PIDGains), (LQR_FILE, LQRConfig)):
        data = load_gain_file(path)
        assert data["gains"], path
        gains_for(model, data, "attitude_tracking", "tvc_av", path)  # validates


def test_a_missing_gain_file_is_an_error_naming_it(tmp_path):
    missing = tmp_path / "nope" / "pid.yaml"
    with pytest.raises(FileNotFoundError, match=str(missing)):
        load_gain_file(missing)
    with pytest.raises(FileNotFoundError, match="config file not found: .*agents/absent.yaml"):
        shipped_gain_file("absent.yaml")


def test_an_empty_file_or_a_missing_entry_uses_the_model_defaults(tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("", encoding="utf-8")
    assert load_gain_file(empty) == {}
    assert gains_for(PIDGains, {}, "hover", "tvc_av", empty) == PIDGains()
    data = {"gains": {"hover": {"default": {}}}}
    assert gains_for(PIDGains, data, "hover", "other_vehicle") == PIDGains()


def test_gain_errors_name_the_file_and_the_dotted_key(tmp_path):
    path = tmp_path / "pid.yaml"
    data = {"gains": {"hover": {"tvc_av": None}}}
    with pytest.raises(ConfigError, match=r"pid\.yaml: .*\n  gains\.hover\.tvc_av: not a mapping"):
        gains_for(PIDGains, data, "hover", "tvc_av", path)
    path.write_text("gain: {}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="gain: unknown key"):
        load_gain_file(path)
