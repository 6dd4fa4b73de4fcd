"""The schema machinery of ``tvc_gym.config``: one base, one parse, one merge, one unit rule."""

from __future__ import annotations

import importlib
import math
import pkgutil

import pydantic
import pytest

import tvc_gym
from tvc_gym.config.base import FrozenModel, ProvenanceModel, parse_model
from tvc_gym.config.merge import deep_merge
from tvc_gym.config.reading import ConfigError
from tvc_gym.config.units import deg_to_rad, radians_of
from tvc_gym.config.vehicle import VehicleConfig
from tvc_gym.config.wind import WindConfig


def _schemas() -> list[type[pydantic.BaseModel]]:
    """Every pydantic model defined in a ``tvc_gym`` module (``tvc_gym.agents`` included)."""
    found = []
    modules = set()
    # tvc_gym.agents is mapped from the repository's agents/ (package-dir), so walk it as well
    for package in (tvc_gym, importlib.import_module("tvc_gym.agents")):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if info.name.rsplit(".", 1)[-1] != "__main__":
                modules.add(info.name)
    for name in sorted(modules):
        module = importlib.import_module(name)
        for value in vars(module).values():
            if (
                isinstance(value, type)
                and issubclass(value, pydantic.BaseModel)
                and value.__module__ == module.__name__
            ):
                found.append(value)
    return found


def test_every_schema_derives_from_the_one_frozen_base():
    schemas = _schemas()
    names = {f"{cls.__module__}.{cls.__qualname__}" for cls in schemas}
    # the walk reaches every layer that has a schema, the controllers' gains included
    for expected in (
        "tvc_gym.config.vehicle.VehicleConfig",
        "tvc_gym.envs.config.EnvConfig",
        "tvc_gym.evaluation.suite.SuiteConfig",
        "tvc_gym.training.config.TrainConfig",
        "tvc_gym.agents.pid_gains.PIDGains",
        "tvc_gym.agents.lqr.LQRConfig",
    ):
        assert expected in names
    outside = [
        f"{c.__module__}.{c.__qualname__}" for c in schemas if not issubclass(c, FrozenModel)
    ]
    assert outside == []
    direct = [c for c in schemas if pydantic.BaseModel in c.__bases__]
    assert direct == [FrozenModel]


def test_deep_merge_merges_nested_and_replaces_the_rest():
    base = {"a": {"x": 1, "y": {"p": 1}}, "b": [1, 2], "c": 3}
    update = {"a": {"y": {"q": 2}}, "b": [3], "c": {"now": "a mapping"}}
    assert deep_merge(base, update) == {
        "a": {"x": 1, "y": {"p": 1, "q": 2}},
        "b": [3],
        "c": {"now": "a mapping"},
    }


def test_deep_merge_copies_so_neither_input_ever_changes():
    base = {"wind": {"steady": {"speed_m_s": 4.0}}, "list": [[1.0]]}
    update = {"wind": {"turbulence": {"model": "dryden"}}, "extra": {"deep": [1]}}
    frozen_base = {"wind": {"steady": {"speed_m_s": 4.0}}, "list": [[1.0]]}
    frozen_update = {"wind": {"turbulence": {"model": "dryden"}}, "extra": {"deep": [1]}}
    out = deep_merge(base, update)
    out["wind"]["steady"]["speed_m_s"] = 99.0
    out["wind"]["turbulence"]["model"] = "none"
    out["list"][0].append(2.0)
    out["extra"]["deep"].append(2)
    assert base == frozen_base
    assert update == frozen_update
    # nor does a later change of an input show in the result
    out = deep_merge(base, update)
    base["list"][0].append(5.0)
    update["extra"]["deep"].append(5)
    assert out["list"] == [[1.0]]
    assert out["extra"] == {"deep": [1]}


def test_parse_model_names_the_file_and_the_dotted_key():
    data = {"steady": {"speed_m_s": {"value": 500.0, "source": "guess"}}}
    with pytest.raises(ConfigError) as info:
        parse_model(WindConfig, data, "site.yaml", prefix="wind")
    text = str(info.value)
    assert text.startswith("site.yaml: ")
    assert "wind.steady.speed_m_s: out of range" in text
    with pytest.raises(ConfigError, match=r"wind: not a mapping, allowed a wind mapping"):
        parse_model(WindConfig, [1], "site.yaml", prefix="wind", expected="a wind mapping")
    with pytest.raises(ConfigError, match=r"\(root\): not a mapping"):
        parse_model(WindConfig, None, "site.yaml")


def test_parse_model_keeps_provenance_only_for_provenance_models():
    assert issubclass(WindConfig, ProvenanceModel) and issubclass(VehicleConfig, ProvenanceModel)
    data = {"steady": {"speed_m_s": {"value": 4.0, "source": "met mast"}}}
    wind = parse_model(WindConfig, data, prefix="wind")
    assert wind.steady.speed_m_s == 4.0
    assert dict(wind.provenance) == {"wind.steady.speed_m_s": "met mast"}
    assert dict(parse_model(WindConfig, None, none_is_empty=True).provenance) == {}

    class Plain(FrozenModel):
        value: dict = {}

    # a plain schema takes the mapping as it is: a {value, source} mapping is not a wrapper there
    plain = parse_model(Plain, {"value": {"value": 1, "source": "x"}})
    assert plain.value == {"value": 1, "source": "x"}


def test_radians_of_is_the_one_degree_conversion():
    class Angles(FrozenModel):
        limit_deg: float = 10.0
        pair_deg: tuple[float, float] = (1.0, -2.0)
        rate_deg_h: float = 36.0
        optional_deg_s: float | None = None

        limit_rad = radians_of("limit_deg", "[rad]")
        pair_rad = radians_of("pair_deg", "[rad]")
        rate_rad_s = radians_of("rate_deg_h", "[rad/s]", divisor=3600.0)
        optional_rad_s = radians_of("optional_deg_s", "[rad/s]", none=math.inf)

    angles = Angles()
    assert angles.limit_rad == math.radians(10.0)
    assert angles.pair_rad == (math.radians(1.0), math.radians(-2.0))
    assert angles.rate_rad_s == math.radians(36.0) / 3600.0
    assert angles.optional_rad_s == math.inf
    assert Angles.limit_rad.__doc__ == "[rad]"
    copied = angles.model_copy(update={"limit_deg": 20.0, "optional_deg_s": 5.0})
    assert copied.limit_rad == math.radians(20.0)
    assert copied.optional_rad_s == math.radians(5.0)
    assert deg_to_rad(180.0) == math.pi


def test_config_imports_nothing_above_it():
    import ast
    from pathlib import Path

    folder = Path(tvc_gym.config.__file__).parent
    above = ("tvc_gym.envs", "tvc_gym.evaluation", "tvc_gym.training", "tvc_gym.agents",
             "tvc_gym.analysis", "tvc_gym.viz", "tvc_gym.sysid", "tvc_gym.vehicle")  # fmt: skip
    for path in folder.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                assert not name.startswith(above), f"{path.name} imports {name}"


def test_shipped_configs_are_package_resources():
    from importlib import resources
    from pathlib import Path

    from tvc_gym.config.shipped import shipped_config, shipped_config_dir

    root = Path(str(resources.files("tvc_gym.configs")))
    assert shipped_config_dir() == root
    assert shipped_config("benchmark/default.yaml") == root / "benchmark" / "default.yaml"
    for kind in ("agents", "benchmark", "env", "train"):
        assert any(shipped_config_dir(kind).glob("*.yaml")), kind
    with pytest.raises(FileNotFoundError, match="not found: .*nothing.yaml"):
        shipped_config("env/nothing.yaml")
    with pytest.raises(FileNotFoundError, match="folder not found: .*nowhere"):
        shipped_config_dir("nowhere")
