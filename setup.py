"""Build hook: the wheel carries the bundled robots.

``robots/`` sits at the top of the source tree (beside ``robojac/``); a wheel holds packages
only, so ``build_py`` copies ``robots/*.urdf`` (and the closed chains' ``*.loops.yaml``) into
the built package as ``robojac/robots/``, where :data:`robojac.model.ROBOTS_DIR` looks first.
Everything else is in ``pyproject.toml``.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


class BuildPyWithRobots(build_py):
    def run(self) -> None:
        super().run()
        if self.editable_mode:  # an editable install reads robots/ in the source tree
            return
        target = Path(self.build_lib) / "robojac" / "robots"
        target.mkdir(parents=True, exist_ok=True)
        for urdf in sorted((ROOT / "robots").glob("*.urdf")):
            shutil.copy2(urdf, target / urdf.name)
        for sidecar in sorted((ROOT / "robots").glob("*.loops.yaml")):  # closed chains' loops
            shutil.copy2(sidecar, target / sidecar.name)


setup(cmdclass={"build_py": BuildPyWithRobots})
