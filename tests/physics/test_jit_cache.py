"""The numba cache guard drops the physics cache when any module's code or callees changed."""

from __future__ import annotations

from tvc_gym.physics.jit import invalidate_stale_cache, module_digests


def _write(directory, name, text):
    (directory / f"{name}.py").write_text(text)


def _cache_files(directory, module):
    cache = directory / "__pycache__"
    for suffix in ("nbi", "1.nbc"):
        (cache / f"{module}.kernel-10.py311.{suffix}").write_text("x")


def test_any_change_drops_the_whole_cache(tmp_path):
    _write(tmp_path, "base", "X = 1\n")
    _write(tmp_path, "model", "from tvc_gym.physics.base import X\n")
    _write(tmp_path, "sim", "from tvc_gym.physics import model\n")
    _write(tmp_path, "wind", "import math\n")
    (tmp_path / "__pycache__").mkdir()
    assert not invalidate_stale_cache(tmp_path)  # first run: nothing cached yet, stamp written
    for module in ("base", "model", "sim", "wind"):
        _cache_files(tmp_path, module)
    assert not invalidate_stale_cache(tmp_path)  # unchanged sources: cache kept

    _write(tmp_path, "wind", "import math  # edited\n")  # no other module imports it
    assert invalidate_stale_cache(tmp_path)
    assert not list((tmp_path / "__pycache__").glob("*.nb*"))  # all of it (physics.jit docstring)
    assert not invalidate_stale_cache(tmp_path)  # the new stamp holds

    for module in ("base", "model", "sim", "wind"):
        _cache_files(tmp_path, module)
    _write(tmp_path, "wind", "import math  # edited\n")  # rewritten, same code: nothing to do
    assert not invalidate_stale_cache(tmp_path)
    assert len(list((tmp_path / "__pycache__").glob("*.nb*"))) == 8


def test_digest_follows_transitive_imports(tmp_path):
    _write(tmp_path, "a", "Y = 0\n")
    _write(tmp_path, "b", "from tvc_gym.physics.a import Y\n")
    _write(tmp_path, "c", "import tvc_gym.physics.b\n")
    before = module_digests(tmp_path)
    _write(tmp_path, "a", "Y = 1\n")
    after = module_digests(tmp_path)
    assert all(before[m] != after[m] for m in "abc")


def test_type_checking_imports_are_not_dependencies(tmp_path):
    _write(tmp_path, "wind", "X = 1\n")
    _write(
        tmp_path,
        "sim",
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
        "    from tvc_gym.physics.wind.field import X\n",
    )
    before = module_digests(tmp_path)
    _write(tmp_path, "wind", "X = 2\n")
    assert module_digests(tmp_path)["sim"] == before["sim"]
