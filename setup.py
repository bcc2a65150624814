"""Build hook: copy the xacro sources of ``urdf/xacro/`` into the wheel as ``prlle_pin/xacro/``.

Everything else is declared in pyproject.toml. The xacro files live at the top of the repository
(``urdf/xacro/``) for users of other tools; `prlle_pin.urdf.xacro_dir` reads them from there in a
checkout or an editable install, and from ``prlle_pin/xacro/`` in an installed wheel.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

XACRO_SOURCE = Path(__file__).parent / "urdf" / "xacro"


class BuildPyWithXacro(build_py):
    """``build_py`` that also copies ``urdf/xacro/*.xacro`` into the built package."""

    def run(self) -> None:  # noqa: D102
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads urdf/xacro/ in place
        target = Path(self.build_lib) / "prlle_pin" / "xacro"
        target.mkdir(parents=True, exist_ok=True)
        sources = sorted(XACRO_SOURCE.glob("*.xacro"))
        if not sources:
            raise FileNotFoundError(f"no xacro files in {XACRO_SOURCE}")
        for source in sources:
            shutil.copyfile(source, target / source.name)

    def get_outputs(self, include_bytecode: bool = True) -> list[str]:  # noqa: D102
        outputs = super().get_outputs(include_bytecode)
        target = Path(self.build_lib) / "prlle_pin" / "xacro"
        return outputs + [str(target / s.name) for s in sorted(XACRO_SOURCE.glob("*.xacro"))]


setup(cmdclass={"build_py": BuildPyWithXacro})
