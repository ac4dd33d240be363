"""The files simstack ships (``missions/``: scenarios, comet's real missions, campaign and ensemble specs;
``tests/data/``: the sample forecast files and public missions), found from any folder and from a wheel.

Why: the README's commands name ``missions/table11.toml`` and
``missions/comet/missions/nsb3.mi``; a pilot who installed simstack with
``pip install -e .`` and works in another folder should still get them. A
relative path that does not exist where the user is, but does exist in the
repository simstack was installed from (the folder above the ``simstack``
package: an editable install or a source checkout; the Docker image's
``/app``), is taken from there. A path that exists as given always wins, and
nothing outside the repository's own ``missions/`` folder is ever opened
this way. The same holds for ``tests/data/`` (the README's forecast-file
examples) and for every file-naming option: a scenario, mission or spec, a
``--field`` list (each comma-separated part), the ``currents`` files.

Installed from a wheel there is no repository: the files the README's examples
need are package data under ``simstack/data/`` (the same relative paths; see
``setup.py``), found through ``importlib.resources``.
"""

from __future__ import annotations

import argparse
from importlib.resources import files
from pathlib import Path

#: The repository (or image) folder that holds ``missions/``: the parent of the simstack package.
REPO_ROOT = Path(__file__).resolve().parents[1]

#: Where shipped files are looked up, relative to :data:`REPO_ROOT` (or :func:`package_data`).
SHIPPED_DIRS = ("missions", "tests/data")


def package_data() -> Path:
    """``simstack/data/`` of the installed package: the shipped files of a wheel install."""
    return Path(str(files("simstack") / "data"))


def _roots() -> tuple[Path, ...]:
    """Where a shipped path may be found: the repository first (a checkout, an editable install,
    the Docker image), then the installed package's data."""
    return (REPO_ROOT, package_data())

#: ``argparse`` attributes that name a shipped file when the user gives one of ours (a string, a
#: comma-separated list of files for ``field``, or a list of strings for ``files``).
PATH_ARGS = ("scenario", "mission", "spec", "field", "files")


def shipped_root(rel: str) -> Path | None:
    """Our own copy of the shipped folder or file ``rel`` (``"missions"``), wherever it is installed."""
    for root in _roots():
        if (root / rel).exists():
            return root / rel
    return None


def shipped(path: str | Path) -> Path:
    """``path`` as given if it exists (or is absolute); else our own copy under ``missions/`` or
    ``tests/data/`` if there is one (repository, then package data); else ``path`` unchanged (the
    caller reports it missing)."""
    p = Path(path)
    ours = any(p.parts[:len(Path(d).parts)] == Path(d).parts for d in SHIPPED_DIRS)
    if p.exists() or p.is_absolute() or not ours or ".." in p.parts:
        return p
    return shipped_root(str(p)) or p


def resolve_args(args: argparse.Namespace) -> argparse.Namespace:
    """Replace each :data:`PATH_ARGS` attribute naming a shipped file by its full path (in place)."""
    for name in PATH_ARGS:
        v = getattr(args, name, None)
        if isinstance(v, str) and v:
            setattr(args, name, ",".join(_one(part) for part in v.split(",")) if name == "field" else _one(v))
        elif isinstance(v, list):
            setattr(args, name, [_one(x) if isinstance(x, str) else x for x in v])
    return args


def _one(v: str) -> str:
    """``v`` itself, or the full path of the repository's copy when ``v`` names one of ours."""
    p = shipped(v)
    return str(p) if str(p) != v and p.is_absolute() else v
