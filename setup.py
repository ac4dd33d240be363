"""The files the README's examples name, shipped in the wheel under ``simstack/data/`` (one source:
they stay in ``missions/`` and ``tests/data/`` of the repository and are copied at build time).

``simstack.resources`` finds them there when simstack runs from an installed wheel; in a checkout or
an editable install it finds the repository's own folders.
"""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent

#: Repository-relative files and folders shipped (with their licence and credit notes).
SHIPPED = (
    "missions",
    "tests/data/currents/README.md",
    "tests/data/currents/LICENSES",
    "tests/data/currents/hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc",
)


class BuildWithShipped(build_py):
    """``build_py`` that also copies :data:`SHIPPED` into ``simstack/data/`` of the build."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):  # an editable install reads the repository itself
            return
        out = Path(self.build_lib) / "simstack" / "data"
        for rel in SHIPPED:
            src = HERE / rel
            if not src.exists():  # a build context without it (the Docker image copies missions/ only)
                continue
            for f in ([src] if src.is_file() else sorted(p for p in src.rglob("*") if p.is_file())):
                dest = out / f.relative_to(HERE)
                dest.parent.mkdir(parents=True, exist_ok=True)
                self.copy_file(str(f), str(dest))


setup(cmdclass={"build_py": BuildWithShipped})
