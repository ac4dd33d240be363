"""simstack.telemetry: what a run tells the world -- Zenoh publishing, MCAP logs, replay, listen, serve.

See docs/telemetry.md for key expressions, payload schemas and the log layout.
``telemetry_observers(...)`` is the one call a script needs.
"""

from __future__ import annotations

from typing import Any

__all__ = ["telemetry_observers", "TelemetryObservers", "read_log", "LOCAL_ENDPOINT"]

#: Where ``simstack listen`` listens and ``simstack run`` connects when neither is told otherwise
#: (here, not beside the Zenoh session code: ``--help`` shows it without importing zenoh).
LOCAL_ENDPOINT = "tcp/127.0.0.1:7447"


def __getattr__(name: str) -> Any:  # lazy: the CLI should not import zenoh/mcap to print --help
    if name in ("telemetry_observers", "TelemetryObservers"):
        from . import observer

        return getattr(observer, name)
    if name == "read_log":
        from .mcaplog import read_log

        return read_log
    raise AttributeError(name)
