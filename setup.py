"""setuptools hook: ship ``tvc_gym-gymnasium.pth`` (``tvc_gym/autoregister.py``).

Everything else is in pyproject.toml. The .pth line executes autoregister.py's text at start-up,
so that ``gym.make("TvcGym/...")`` works in any process without ``import tvc_gym`` (gymnasium
>= 1.0 dropped plugin entry points). Written next to the package in a wheel, and into the
editable wheel for ``pip install -e``.
"""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

PTH = "tvc_gym-gymnasium.pth"
HOOK = Path(__file__).parent / "tvc_gym" / "autoregister.py"


class BuildPyWithPth(build_py):
    """``build_py`` that also writes the .pth into the wheel's root."""

    def run(self):
        """Build the packages, then write the .pth."""
        super().run()
        if getattr(self, "editable_mode", False):
            root = Path(self.get_finalized_command("install").install_lib)  # the unpacked wheel
        else:
            root = Path(self.build_lib)
        source = HOOK.read_text(encoding="utf-8")
        (root / PTH).write_text(f"import sys; exec({source!r})\n", encoding="utf-8")

    def get_outputs(self, include_bytecode=True):
        """The packages' files and the .pth."""
        return [*super().get_outputs(include_bytecode), str(Path(self.build_lib) / PTH)]


setup(cmdclass={"build_py": BuildPyWithPth})
