"""The client side of ``simstack serve``: ask it (submit, status, cancel) over Zenoh and take only the
router's own reply. Apart from the service so a client needs none of it.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Sequence

from . import schema as S

SUBMIT_KEY = f"{S.KEY_ROOT}/serve/submit"
STATUS_KEY = f"{S.KEY_ROOT}/serve/status"
CANCEL_KEY = f"{S.KEY_ROOT}/serve/cancel"
#: where ``simstack serve`` listens by default (and a client connects)
DEFAULT_LISTEN = "tcp/127.0.0.1:7447"


def request(key: str, payload: Mapping[str, Any] | bytes | None, *, connect: Sequence[str] = (DEFAULT_LISTEN,),
            timeout_s: float = 60.0, session: Any = None, config: str | os.PathLike | None = None,
            only_router: bool | None = None) -> dict[str, Any]:
    """Ask the service; returns its JSON reply (``ok`` False with ``error`` for an error reply).

    ``config``: a JSON5 Zenoh client configuration (e.g. ``transport/auth/usrpwd``
    credentials, TLS; docs/security.md). ``only_router`` (default: True when
    this call opens its own client session): accept a reply only from the
    router the session is connected to -- ``simstack serve`` *is* that router,
    so a reply from any other session on it is an impostor's and is ignored.
    ``timeout_s``: a ceiling, not a wait (a missing service answers at once with
    no reply); a submission is checked before the reply, which on a loaded
    machine can take many seconds.
    """
    from .zsession import make_config, open_config, over_file

    own = session is None
    if own:
        conf = make_config(connect=connect, mode="client")
        if config is not None:  # the file's credentials and TLS, our mode, endpoints and retries on top
            conf = over_file(conf, config)
        session = open_config(conf, what=f"client of {list(connect)}", credentials=config)
    if only_router is None:
        only_router = own
    try:
        trusted = {str(z) for z in session.info.routers_zid()} if only_router else None
        data = payload if isinstance(payload, (bytes, bytearray)) or payload is None else json.dumps(payload).encode()
        ignored = 0
        import zenoh

        # no consolidation: a reply from an impostor must not stand in for the service's (same key)
        for reply in session.get(key, payload=data, timeout=timeout_s, consolidation=zenoh.ConsolidationMode.NONE):
            if reply.ok is None and reply.replier_id is None:  # Zenoh's own "Timeout": no answer in time
                break
            if trusted is not None and (reply.replier_id is None or str(reply.replier_id.zid) not in trusted):
                ignored += 1  # another session answering on the service's key: not the service
                continue
            res = reply.ok if reply.ok is not None else reply.err
            try:
                return json.loads(res.payload.to_bytes())
            except ValueError:  # Zenoh's own error reply (the router's "Timeout"): no answer in time
                break
        extra = f"; ignored {ignored} reply(ies) from sessions that are not the service" if ignored else ""
        return {"ok": False, "error": f"no reply from {key} (waited up to {timeout_s:g} s; is simstack serve running?){extra}"}
    finally:
        if own:
            session.close()


def zenoh_config_file(path: str | os.PathLike):
    """A ``zenoh.Config`` from a JSON5 file, or ValueError naming the file."""
    from .zsession import config_file

    return config_file(path)


def submit(mission: str, mafiles: Mapping[str, str] | None = None, name: str = "mission", *,
           glider: str | None = None, options: Mapping[str, Any] | None = None, **kw: Any) -> dict[str, Any]:
    """Submit a mission given as text (and its .ma texts) to ``simstack serve``."""
    body: dict[str, Any] = {"mission": mission, "mafiles": dict(mafiles or {}), "name": name, "options": dict(options or {})}
    if glider:
        body["glider"] = glider
    return request(SUBMIT_KEY, body, **kw)


def status(run: str | None = None, **kw: Any) -> dict[str, Any]:
    return request(STATUS_KEY, {"run": run} if run else None, **kw)


def cancel(run: str, **kw: Any) -> dict[str, Any]:
    return request(CANCEL_KEY, {"run": run}, **kw)
