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


def _plant_subpackage(root):
    (root / "wind").mkdir()
    _write(root, "wind/__init__", "")
    _write(root, "wind/filters", "A = 1\n")
    _write(root, "wind/field", "from tvc_gym.physics.wind import filters\n")
    _write(root, "model", "from tvc_gym.physics.wind.field import X\n")
    for cache in (root / "__pycache__", root / "wind" / "__pycache__"):
        cache.mkdir()


def test_subfolders_are_walked_and_their_caches_dropped(tmp_path):
    """Modules in subpackages are keyed by dotted name and ``from pkg import module`` is an edge."""
    _plant_subpackage(tmp_path)
    digests = module_digests(tmp_path)
    assert {"model", "wind", "wind.field", "wind.filters"} <= set(digests)
    assert not invalidate_stale_cache(tmp_path)
    _cache_files(tmp_path, "model")
    _cache_files(tmp_path / "wind", "field")
    _write(tmp_path, "wind/filters", "A = 2\n")  # two levels below model, in a subfolder
    after = module_digests(tmp_path)
    assert after["model"] != digests["model"] and after["wind.field"] != digests["wind.field"]
    assert invalidate_stale_cache(tmp_path)
    assert not list(tmp_path.rglob("*.nb*"))  # the subfolder's cache went too


def test_a_moved_module_is_never_served_stale(tmp_path):
    """Moving a module (same code, new folder) changes its key: no cache outlives the move."""
    _plant_subpackage(tmp_path)
    assert not invalidate_stale_cache(tmp_path)
    _cache_files(tmp_path / "wind", "filters")
    (tmp_path / "wind" / "filters.py").rename(tmp_path / "filters.py")  # wind/filters -> filters
    _write(tmp_path, "wind/field", "from tvc_gym.physics import filters\n")
    assert invalidate_stale_cache(tmp_path)
    assert not list(tmp_path.rglob("*.nb*"))
