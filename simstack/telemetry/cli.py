"""Subcommands: listen, replay, recover, serve (each lives in its own module)."""

from __future__ import annotations


def register(sub) -> None:
    from . import listen, recover, replay, serve_cli

    listen.register(sub)
    replay.register(sub)
    recover.register(sub)
    serve_cli.register(sub)
