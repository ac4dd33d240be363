"""The files simstack ships (``missions/``: scenarios and comet's real mission), found from any folder.

Why: the README's commands name ``missions/table11.toml`` and
``missions/comet/missions/nsb3.mi``; a pilot who installed simstack with
``pip install -e .`` and works in another folder should still get them. A
relative path that does not exist where the user is, but does exist in the
repository simstack was installed from (the folder above the ``simstack``
package: an editable install or a source checkout; the Docker image's
``/app``), is taken from there. A path that exists as given always wins, and
nothing outside the repository's own ``missions/`` folder is ever opened
this way.
"""

from __future__ import annotations

import argparse
from pathlib import Path

#: The repository (or image) folder that holds ``missions/``: the parent of the simstack package.
REPO_ROOT = Path(__file__).resolve().parents[1]

#: Where shipped files are looked up, relative to :data:`REPO_ROOT`.
SHIPPED_DIRS = ("missions",)

#: ``argparse`` attributes that name a shipped file when the user gives one of ours.
PATH_ARGS = ("scenario", "mission")


def shipped(path: str | Path) -> Path:
    """``path`` as given if it exists (or is absolute); else the repository's own copy under
    ``missions/`` if there is one; else ``path`` unchanged (the caller reports it missing)."""
    p = Path(path)
    if p.exists() or p.is_absolute() or not p.parts or p.parts[0] not in SHIPPED_DIRS or ".." in p.parts:
        return p
    cand = REPO_ROOT / p
    return cand if cand.exists() else p


def resolve_args(args: argparse.Namespace) -> argparse.Namespace:
    """Replace each :data:`PATH_ARGS` attribute naming a shipped file by its full path (in place)."""
    for name in PATH_ARGS:
        v = getattr(args, name, None)
        if isinstance(v, str) and v:
            p = shipped(v)
            if str(p) != v and p.is_absolute():
                setattr(args, name, str(p))
    return args
