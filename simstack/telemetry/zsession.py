"""Opening a Zenoh session the way simstack wants it: private unless told otherwise.

A Zenoh peer by default listens on every interface and scouts by multicast,
which would put a laptop's simulation on the lab network. simstack's default
is an embedded peer that needs no router, listens on loopback only and does
not scout by multicast; ``connect`` / ``listen`` endpoints
(``tcp/host:port``) join a real Zenoh network when asked for.

A session belongs to one process: open it after ``fork``/``spawn``, never
share it across (the runners' worker processes each open their own).
"""

from __future__ import annotations

import json
import os
import re
import socket
from pathlib import Path
from typing import Sequence

import zenoh

#: What a peer listens on when nobody says otherwise: loopback, any free port.
DEFAULT_LISTEN = ("tcp/127.0.0.1:0",)

_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic|ws|unixsock-stream)/\S+$")


def check_endpoints(endpoints: Sequence[str], what: str) -> list[str]:
    """Return the endpoints as a list, raising ValueError naming ``what`` for a malformed one."""
    out = []
    for e in endpoints:
        if not isinstance(e, str) or not _ENDPOINT.match(e.strip()):
            raise ValueError(f"{what} endpoint {e!r}: expected e.g. tcp/127.0.0.1:7447")
        out.append(e.strip())
    return out


def make_config(
    connect: Sequence[str] = (),
    listen: Sequence[str] | None = None,
    mode: str = "peer",
    drop_wait_us: int = 5000,
    usrpwd: tuple[str, str] | None = None,
) -> zenoh.Config:
    """A Zenoh config: ``mode`` peer (default) or client; multicast scouting off.

    ``listen`` None means :data:`DEFAULT_LISTEN` for a peer; an empty sequence
    means do not listen at all (a pure client of the endpoints in ``connect``).
    """
    if mode not in ("peer", "client"):
        raise ValueError(f"zenoh mode {mode!r}: expected 'peer' or 'client'")
    connect = check_endpoints(connect, "connect")
    listen = list(DEFAULT_LISTEN) if listen is None and mode == "peer" else check_endpoints(listen or (), "listen")
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("scouting/multicast/enabled", "false")
    if mode == "peer":
        conf.insert_json5("listen/endpoints", json.dumps(listen))
    conf.insert_json5("connect/endpoints", json.dumps(connect))
    tune_transport(conf, drop_wait_us)
    if usrpwd is not None:  # user/password authentication towards a router that asks for it (docs/security.md)
        conf.insert_json5("transport/auth/usrpwd", json.dumps({"user": usrpwd[0], "password": usrpwd[1]}))
    if connect:
        # keep retrying a peer that is not up yet instead of failing the open
        conf.insert_json5("connect/exit_on_failure", "false")
        conf.insert_json5("connect/timeout_ms", "0")
    return conf


def tune_transport(conf: zenoh.Config, drop_wait_us: int = 5000, queue_batches: int = 16) -> zenoh.Config:
    """Transmit-queue settings shared by every simstack node, routers included.

    Each hop (publisher -> router -> subscriber) has its own transmit queue and
    applies a sample's congestion control DROP on its own: when the queue is
    full, a push waits ``drop_wait_us`` (us) for room, then drops. Zenoh's
    defaults (2 batches of 64 KiB, 1 ms) lose bursts on a busy machine, where
    a link's transmit task is routinely descheduled for milliseconds.
    """
    # a publisher with congestion control DROP waits this long (us) for room in a
    # full transmit queue before dropping: long enough for a subscriber that keeps
    # up to drain a burst; the telemetry sidecar puts from its own thread, so a
    # stalled subscriber costs that thread, never the simulation or the log
    conf.insert_json5("transport/link/tx/queue/congestion_control/drop/wait_before_drop", str(int(drop_wait_us)))
    # 16 batches of 64 KiB (default 2) before DROP applies: on a busy machine the
    # link's transmit task can be descheduled for milliseconds, and a listener
    # that keeps up on average should not lose samples to that
    conf.insert_json5("transport/link/tx/queue/size/data", str(int(queue_batches)))
    return conf


def open_session(connect: Sequence[str] = (), listen: Sequence[str] | None = None, mode: str = "peer",
                 usrpwd: tuple[str, str] | None = None, config_file: str | None = None) -> zenoh.Session:
    """Open a session with :func:`make_config`; ValueError (naming the endpoints) if Zenoh cannot.

    ``config_file``: a JSON5 Zenoh configuration (credentials ``transport/auth/usrpwd``, TLS;
    docs/security.md) under simstack's own settings.
    """
    conf = make_config(connect, listen, mode, usrpwd=usrpwd)
    if config_file is not None:
        conf = over_file(conf, config_file)
        if connect:  # logging in to a router that is up: a refusal is an error, not a retry in the background
            conf.insert_json5("connect/exit_on_failure", "true")
    return open_config(conf, what=f"listen {list(listen or DEFAULT_LISTEN if mode == 'peer' else [])}, connect {list(connect)}",
                       credentials=f"--config {config_file}" if config_file is not None else None)


def config_file(path: str | os.PathLike) -> zenoh.Config:
    """A ``zenoh.Config`` from a JSON5 file, or ValueError naming the file."""
    if not Path(path).is_file():
        raise ValueError(f"{path}: no such file (a JSON5 Zenoh configuration, see docs/security.md)")
    try:
        return zenoh.Config.from_file(str(path))
    except Exception as e:  # zenoh.ZError: a syntax error, an unknown key
        msg = str(e).strip().split("\n")[0] if str(e).strip() else type(e).__name__
        raise ValueError(f"{path}: not a Zenoh configuration: {msg}") from None


#: what simstack decides in a session's configuration, whatever a --config file says
_OWN_KEYS = ("mode", "connect/endpoints", "listen/endpoints", "scouting/multicast/enabled",
             "connect/exit_on_failure", "connect/timeout_ms")


def over_file(conf: zenoh.Config, path: str | os.PathLike) -> zenoh.Config:
    """The configuration of file ``path`` with ``conf``'s mode, endpoints and scouting on top."""
    base = config_file(path)
    for k in _OWN_KEYS:
        try:
            base.insert_json5(k, conf.get_json(k))
        except Exception:  # a key ``conf`` leaves at Zenoh's default (a client's listen endpoints)
            pass
    return base


def check_login(endpoint: str, usrpwd: tuple[str, str], credentials: str | None = None) -> None:
    """Open and close a client session to ``endpoint`` as ``usrpwd``: AuthenticationError if refused."""
    open_config(make_config(connect=[endpoint], mode="client", usrpwd=usrpwd),
                what=f"client of {endpoint}", credentials=credentials).close()


class AuthenticationError(ValueError):
    """A router that answers but refuses the session: user/password wrong or missing."""


def open_config(conf: zenoh.Config, what: str = "", credentials: str | os.PathLike | None = None) -> zenoh.Session:
    """``zenoh.open`` with its error (a port in use, an unknown protocol) as one clear ValueError.

    A router that accepts the TCP connection but refuses the Zenoh session is
    (for a simstack serve --config) an authentication failure: that raises
    :class:`AuthenticationError` saying so, naming ``credentials`` -- where the
    user/password came from (a file or an option) -- and the user tried.
    """
    try:
        return zenoh.open(conf)
    except Exception as e:  # zenoh.ZError
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        # a client gets "Unable to connect to any of [...]", a peer "Received a close message ... in
        # response to an OpenSyn" (the handshake step that carries the user and password)
        refused = _refusing_endpoint(conf) if "Unable to connect" in msg or "OpenSyn" in msg else None
        if refused is not None:
            raise AuthenticationError(f"cannot open a Zenoh session ({what}): {_auth_failure(conf, refused, credentials)}") from None
        raise ValueError(f"cannot open a Zenoh session ({what}): {msg}") from None


def _auth_failure(conf: zenoh.Config, endpoint: str, credentials: str | os.PathLike | None) -> str:
    """One line: who was refused by ``endpoint``, and where to set the user and password."""
    try:
        user = json.loads(conf.get_json("transport/auth/usrpwd/user"))
    except Exception:
        user = None
    if user:
        where = f" in {credentials}" if credentials else ""
        return (f"authentication failed: {endpoint} answers but refused user {user!r} "
                f"(wrong user or password{where}; the router's users file must hold {user}:PASSWORD)")
    hint = f"{credentials} gives none" if credentials else "none given"
    return (f"authentication failed: {endpoint} answers but refused a session without a user and password "
            f"({hint}: pass a credentials file with transport/auth/usrpwd user and password, e.g. --config "
            "pilot.json5; docs/security.md)")


def _refusing_endpoint(conf: zenoh.Config, timeout_s: float = 2.0) -> str | None:
    """The first tcp/tls connect endpoint that accepts a TCP connection (Zenoh then refused the session)."""
    try:
        endpoints = json.loads(conf.get_json("connect/endpoints"))
    except Exception:
        return None
    for ep in endpoints if isinstance(endpoints, list) else ():
        m = re.match(r"^(tcp|tls)/\[?([^\]]+?)\]?:(\d+)(#.*)?$", str(ep))
        if not m:
            continue
        try:
            with socket.create_connection((m.group(2), int(m.group(3))), timeout=timeout_s):
                return str(ep)
        except OSError:  # nothing listens there: not an authentication failure
            continue
    return None
