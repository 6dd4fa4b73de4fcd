"""The one numba decorator every physics kernel uses, and the guard that keeps its cache honest.

- ``cache=True`` keeps compile time out of every run after the first.
- ``inline="always"`` inlines every kernel into its caller at numba-IR level, so the composed
  per-substep kernel is optimized as one function (measured: 1.6x faster control steps than
  relying on LLVM's own inlining).
- ``error_model="numpy"`` lets a division by zero give inf/NaN (caught by the simulator's
  divergence checks) instead of raising inside a kernel, and avoids the checks' cost.
- ``fastmath`` stays off: results are bit-for-bit reproducible and NaN checks keep working.
- Per-vehicle kernels run without reference counting (``_nrt=False``: ``jit_outlined`` and the
  ``*_no_refcount`` drivers). They allocate nothing, and every array they see belongs to a caller
  that outlives the call, so numba's atomic increments and decrements on every array view and
  argument are pure cost: measured on the env step at N = 4096, 27 % of the serial time went to
  them (and in threaded loops both threads hit the same counters). Such a kernel cannot
  allocate or take a structref; numba says so at compile time ("NRT required but not enabled").
- ``NUMBA_DISABLE_JIT=1`` turns every kernel into plain Python.

numba keys each cached function on its own source file only, so a cached caller that inlined an
edited callee would run stale code. ``invalidate_stale_cache`` (called on import of
``tvc_gym.physics``) hashes each physics module together with the physics modules it imports,
transitively, and when any hash changed drops the whole physics cache. Dropping only the changed
modules' files (as this did before) can leave libraries compiled in different processes from
different versions of one outlined kernel side by side, and numba links them by symbol name: the
likely cause of a segmentation fault seen here after an edit-and-revert of ``model.py`` (gone
once the env step's cache was rebuilt). Recompiling everything after an edit costs developers
~2.5 min; installed packages never see it.
"""

from __future__ import annotations

import ast
import hashlib
import json
from pathlib import Path

import numba

jit = numba.njit(cache=True, error_model="numpy", inline="always")
"""Decorator for scalar and batched kernels (``@jit``)."""

jit_outlined = numba.njit(cache=True, error_model="numpy", _nrt=False)
"""For a large per-vehicle kernel called from several drivers: compiled once, called (not
inlined), without reference counting (module docstring)."""

jit_parallel = numba.njit(cache=True, error_model="numpy", parallel=True)
"""Decorator for batched drivers that loop over vehicles with ``numba.prange``."""

jit_no_refcount = numba.njit(cache=True, error_model="numpy", _nrt=False)
"""A serial batched driver that allocates nothing, without reference counting (module doc)."""

jit_parallel_no_refcount = numba.njit(cache=True, error_model="numpy", parallel=True, _nrt=False)
"""``jit_parallel`` without reference counting, for drivers that allocate nothing."""

PARALLEL_MIN_VEHICLES = 256
"""Batches at least this large use the ``prange`` (multi-threaded) drivers; smaller ones a serial
loop (same results, bit for bit). Measured on this 2-core machine with the OMP_WAIT_POLICY=PASSIVE
that ``import tvc_gym`` sets (threads sleep between kernels): the flight model's serial loop runs
~810 k vehicle steps/s at any N, the threaded one 325 k at N = 64, 650 k at 128, 950 k at 256 and
1.3 M at 512, so threads pay from ~200 vehicles on."""

_STAMP = "tvc_gym_kernels.json"


def _sources(directory: Path) -> dict[str, Path]:
    """Every physics module under ``directory``, keyed by its dotted name inside the package.

    A subpackage's ``__init__.py`` is keyed by the package's name (``"wind"``), the physics
    package's own by ``"__init__"``.
    """
    sources = {}
    for path in sorted(directory.rglob("*.py")):
        parts = path.relative_to(directory).with_suffix("").parts
        if "__pycache__" in parts:
            continue
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]  # a subpackage's __init__ is the package: "wind"
        sources[".".join(parts)] = path
    return sources


def _physics_imports(source: Path, names: set[str]) -> set[str]:
    """Physics modules that ``source`` imports, as dotted names inside ``tvc_gym.physics``."""
    found = set()
    tree = ast.parse(source.read_text())
    for node in ast.walk(tree):  # imports for type checking only never reach compiled code
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            node.body = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            parts = node.module.split(".")
            if parts[:2] == ["tvc_gym", "physics"]:
                inner = ".".join(parts[2:])
                if inner:
                    found.add(inner)
                for alias in node.names:  # ``from tvc_gym.physics.wind import field``
                    found.add(f"{inner}.{alias.name}" if inner else alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[:2] == ["tvc_gym", "physics"] and len(parts) > 2:
                    found.add(".".join(parts[2:]))
    return found & names


def module_digests(directory: Path) -> dict[str, str]:
    """Per physics module: a hash of its source and of the physics modules it imports, transitively.

    Modules are keyed by their dotted name inside the package (``"simulator"``,
    ``"wind.field"``); the walk covers every subpackage. A module's compiled kernels can inline
    code from exactly that closure, so its cache is stale when, and only when, this digest
    changes. The set of names is part of each digest's input through the closure, so a module
    moved to another folder changes the digests of its importers.
    """
    sources = _sources(directory)
    names = set(sources)
    imports = {name: _physics_imports(path, names) for name, path in sources.items()}
    digests = {}
    for name in sources:
        closure, pending = {name}, [name]
        while pending:
            for dep in imports[pending.pop()] - closure:
                closure.add(dep)
                pending.append(dep)
        digest = hashlib.sha256()
        for dep in sorted(closure):
            digest.update(dep.encode())
            digest.update(sources[dep].read_bytes())
        digests[name] = digest.hexdigest()
    return digests


def cache_files(directory: Path) -> list[Path]:
    """The numba cache files (index and data) of every module under ``directory``."""
    return [
        path
        for cache_dir in sorted(directory.rglob("__pycache__"))
        for path in (*cache_dir.glob("*.nbi"), *cache_dir.glob("*.nbc"))
    ]


def invalidate_stale_cache(package_dir: Path | None = None) -> bool:
    """Delete every physics numba cache file (subfolders too) if any module or callee changed.

    Args:
        package_dir: the ``tvc_gym/physics`` directory (default: this module's directory).

    Returns:
        True if stale cache files were removed. Unwritable install directories are left alone
        (numba then falls back to its user-wide cache location).
    """
    directory = Path(__file__).parent if package_dir is None else package_dir
    current = module_digests(directory)
    cache_dir = directory / "__pycache__"
    stamp = cache_dir / _STAMP
    try:
        try:
            previous = json.loads(stamp.read_text())
        except (OSError, ValueError):
            previous = {}
        if previous == current:
            return False
        removed = False
        for cached in cache_files(directory):
            cached.unlink(missing_ok=True)
            removed = True
        cache_dir.mkdir(exist_ok=True)
        stamp.write_text(json.dumps(current, indent=0, sort_keys=True))
        return removed
    except OSError:
        return False
