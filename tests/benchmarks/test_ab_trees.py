"""``benchmarks/ab_trees.py``: worker processes per checkout, timed in turn, one line per tree."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "ab_trees.py"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          timeout=600, cwd=ROOT)  # fmt: skip


def test_compares_two_checkouts_and_reports_each():
    """This checkout twice (an A/A comparison): a line per tree, positive speeds, ratio 1 first."""
    result = run(str(ROOT), str(ROOT), "--what", "single", "--processes", "1", "--rounds", "2")
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stdout.splitlines() if line.startswith("  ")]
    assert len(lines) == 2, result.stdout
    speeds = [float(re.search(r"\(([\d.]+) M env-steps/s", line).group(1)) for line in lines]
    assert all(0.001 < s < 10.0 for s in speeds), speeds  # single env: ~0.1 M steps/s here
    assert "x1.000 the first's speed" in lines[0]


def test_refuses_what_is_not_a_checkout(tmp_path):
    result = run(str(ROOT), str(tmp_path))
    assert result.returncode == 2
    assert "is not a tvc-gym checkout" in result.stderr
    assert "two or more checkouts" in run(str(ROOT)).stderr
    assert "must be >= 1" in run(str(ROOT), str(ROOT), "--rounds", "0").stderr
