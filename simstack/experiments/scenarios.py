"""Where the experiments find their scenarios.

The scenario files live in the repository's ``missions/`` folder
(``table9_sp1.toml`` ... ``table9_sp5.toml``, ``table11.toml``) in the
planner's format (``simstack.planner.scenario``, described in
``missions/README.md``); this module only knows their names and turns a
loader error into the CLI's one-line ``UserError``.
"""

from __future__ import annotations

from pathlib import Path

from simstack.errors import UserError
from simstack.planner.scenario import Scenario, ScenarioError, load_scenario

#: Table IX/X scenario file names, by start point.
TABLE9_FILES: dict[str, str] = {f"SP{i}": f"table9_sp{i}.toml" for i in range(1, 6)}
TABLE11_FILE = "table11.toml"

__all__ = ["Scenario", "TABLE9_FILES", "TABLE11_FILE", "default_missions_dir", "load"]


def default_missions_dir() -> Path:
    """The shipped ``missions/`` folder (a checkout's, else the installed package's), else ``./missions``."""
    from simstack.resources import shipped_root

    here = shipped_root("missions")
    return here if here is not None else Path.cwd() / "missions"


def load(path: str | Path) -> Scenario:
    """Read one scenario file; errors name the file, line and key."""
    try:
        return load_scenario(path)
    except ScenarioError as e:
        raise UserError(str(e)) from None
