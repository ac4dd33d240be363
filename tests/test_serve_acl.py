"""Issue 23: under docs/serve-secure.json5 an ordinary user's wildcard sees nothing meant for the service.

Real ``simstack serve`` with the documented secure configuration, real Zenoh
client sessions logged in as an ordinary user. On main the configuration
denied queryables only on ``simstack/serve`` and ``simstack/serve/**``; Zenoh
matches ACL rules by key-expression *inclusion*, so a queryable on ``**`` or
``simstack/*/submit`` (not included in ``simstack/serve/**``) received every
submitted mission text: 10 of 12 wildcard forms did.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import zenoh

from simstack.cli import main
from simstack.telemetry import serve
from simstack.telemetry.zsession import AuthenticationError
from test_telemetry_support import REPO, env, free_port, wait_for
from test_trust_serve import MAFILES, NSB3, _client, _creds, _secure, _start, _stop

PILOT = ("pilot", "pilot-pw")

#: key expressions intersecting the service's keys (simstack/serve/{submit,status,cancel}), as an
#: ordinary user would try them; ``$*`` is Zenoh's sub-chunk wildcard
WILDCARDS = ["**", "simstack/**", "simstack/*", "simstack/*/submit", "*/serve/*", "*/serve/**",
             "simstack/serve/*", "simstack/serve/**", "*/*/*", "**/submit", "simstack/$*rv$*/**", "s$*/**"]


class _Spy:
    """One session per wildcard, so that one allowed declaration cannot hand its session's other
    declarations a query (a Zenoh session dispatches what it receives to every local match)."""

    def __init__(self, ep: str, key: str):
        self.key = key
        self.got: list[str] = []
        self.session = _client(ep, PILOT)
        self.q = self.session.declare_queryable(key, self._on_query)
        self.s = self.session.declare_subscriber(key, lambda s: self.got.append(f"sample {s.key_expr}"))
        # the service's answer to a query sent after the declarations on the same link: the router has
        # handled them (allowed or refused) before any mission is submitted
        for r in self.session.get(serve.STATUS_KEY, timeout=30, allowed_destination=zenoh.Locality.REMOTE,
                                  consolidation=zenoh.ConsolidationMode.NONE):
            assert r.ok is not None and json.loads(r.ok.payload.to_bytes())["ok"], key
            break  # the first answer is the service's (no other session may answer; on main others never do)
        else:
            raise AssertionError(f"{key}: the service did not answer a status query")

    def _on_query(self, q) -> None:
        n = len(q.payload.to_bytes()) if q.payload is not None else 0
        self.got.append(f"query {q.key_expr} ({n} bytes)")

    def close(self) -> None:
        self.q.undeclare()
        self.s.undeclare()
        self.session.close()


def test_an_ordinary_users_wildcards_receive_nothing_while_a_client_is_served(tmp_path):
    """12 wildcard forms, each declared as a queryable and a subscriber by a logged-in ordinary user,
    receive no query and no sample, while a client (same kind of user) submits a mission, follows
    its status to the end, gets the run's summary and watches its telemetry and liveliness; the
    same user cannot publish fake telemetry either."""
    proc, ep = _start(tmp_path, "--config", str(_secure(tmp_path)), "--workers", "1")
    spies = [_Spy(ep, k) for k in WILDCARDS]
    watcher = _client(ep, PILOT)
    states: list[dict] = []
    alive: list[str] = []
    try:
        def on_state(s) -> None:
            states.append(json.loads(s.payload.to_bytes()))

        wsub = watcher.declare_subscriber("simstack/*/state", on_state)
        lsub = watcher.liveliness().declare_subscriber("simstack/*/alive", lambda s: alive.append(str(s.kind)))
        creds = _creds(tmp_path)
        job = serve.submit(NSB3, MAFILES, "nsb3", options={"max_hours": 0.05, "mcap": False},
                           connect=[ep], config=creds)
        assert job["ok"], job
        glider = job["glider"]
        wait_for(lambda: states, 60)
        forger = _client(ep, PILOT)  # its own session: a spy would hear its own put locally
        forger.put(f"simstack/{glider}/state", json.dumps({"glider": glider, "fake": True}).encode())
        forger.close()

        def finished():
            st = serve.status(job["run"], connect=[ep], config=creds)
            return st if st["ok"] and st["runs"][0]["state"] in ("done", "failed") else None

        st = wait_for(finished, 120)["runs"][0]
        assert st["state"] == "done" and st["summary"]["cycles"] > 0, st
        assert serve.status(connect=[ep], config=creds)["runs"][0]["run"] == job["run"]
        wait_for(lambda: "SampleKind.DELETE" in alive, 30)  # the run's token came and went
        assert "SampleKind.PUT" in alive, alive
        leaks = {sp.key: sorted(set(sp.got), key=lambda g: "submit" not in g)[:3] for sp in spies if sp.got}
        assert leaks == {}, f"{len(leaks)} of {len(WILDCARDS)} wildcards received something: {leaks}"
        assert all(  # no fake telemetry from an ordinary user
            s.get("glider") == glider and not s.get("fake") for s in states), [s for s in states if s.get('fake')]
        wsub.undeclare()
        lsub.undeclare()
    finally:
        for sp in spies:
            sp.close()
        watcher.close()
        _stop(proc)


def test_wrong_or_missing_credentials_say_authentication_failed(tmp_path, capsys):
    """On main both gave only 'Unable to connect to any of [...]', as if nothing listened there."""
    proc, ep = _start(tmp_path, "--config", str(_secure(tmp_path)), "--workers", "1")
    wrong = tmp_path / "wrong.json5"
    wrong.write_text('{ transport: { auth: { usrpwd: { user: "pilot", password: "not-it" } } } }')
    listen = ["listen", "--connect", ep, "--mode", "client", "--timeout", "0.5", "simstack/*/state"]
    try:
        assert main(listen) == 2
        err = capsys.readouterr().err
        assert "authentication failed" in err and "without a user and password" in err and "--config" in err, err
        assert main([*listen, "--config", str(wrong)]) == 2
        err = capsys.readouterr().err
        assert "authentication failed" in err and "'pilot'" in err and str(wrong) in err, err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
        assert main([*listen[:3], *listen[5:], "--config", str(wrong)]) == 2  # a peer (the default mode) too
        assert "authentication failed" in capsys.readouterr().err
        with pytest.raises(AuthenticationError, match=f"authentication failed.*{wrong.name}"):
            serve.status(connect=[ep], config=wrong)
        assert main([*listen, "--config", str(_creds(tmp_path))]) == 0  # the right ones get in
        assert "subscribed" in capsys.readouterr().err
    finally:
        _stop(proc)
    nobody = f"tcp/127.0.0.1:{free_port()}"  # nothing listens: that is not called an authentication failure
    assert main(["listen", "--connect", nobody, "--mode", "client", "--timeout", "0.5"]) == 2
    err = capsys.readouterr().err
    assert "authentication" not in err and "Unable to connect" in err, err


def test_a_service_whose_own_user_is_refused_does_not_start(tmp_path):
    """On main it started, and every run flew with its telemetry refused (one stderr line per run)."""
    cfg = _secure(tmp_path)
    (tmp_path / "users.txt").write_text("pilot:pilot-pw\n")  # the service's own line forgotten
    proc = subprocess.Popen([sys.executable, "-m", "simstack", "serve", "--listen", f"tcp/127.0.0.1:{free_port()}",
                             "--logs", str(tmp_path / "logs"), "--config", str(cfg)],
                            stderr=subprocess.PIPE, text=True, env=env(), cwd=tmp_path)
    try:
        err = proc.stderr.readline().strip()  # the error, or on main "listening on ..."
        assert "authentication failed" in err and "'simstack-service'" in err and "users.txt" in err, err
        assert proc.wait(timeout=60) == 2 and not proc.stderr.read().strip(), err  # exit 2, one line
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_every_key_an_ordinary_session_may_declare_is_disjoint_from_the_services():
    """The rule the configuration rests on, checked on the file itself: whatever every session may
    declare (subscribers, liveliness) is disjoint from the service's keys, no such session may declare
    a queryable or put, it may query exactly the service's keys, and a run's telemetry keys
    (simstack.telemetry.schema) fall under what it may subscribe to."""
    from simstack.telemetry import schema as S
    from simstack.telemetry.zsession import config_file

    acl = json.loads(config_file(REPO / "docs" / "serve-secure.json5").get_json("access_control"))
    assert acl["enabled"] and acl["default_permission"] == "deny"
    rules = {r["id"]: r for r in acl["rules"]}
    everyone = [s["id"] for s in acl["subjects"] if not any(v for k, v in s.items() if k != "id")]  # no condition: all
    assert len(everyone) == 1
    mine = [rules[r] for p in acl["policies"] if everyone[0] in p["subjects"] for r in p["rules"]]
    assert all(r["permission"] == "allow" for r in mine)
    service = [zenoh.KeyExpr(k) for k in (serve.SUBMIT_KEY, serve.STATUS_KEY, serve.CANCEL_KEY)]
    allowed: dict[str, set[str]] = {}
    for r in mine:
        for m in r["messages"]:
            for f in r["flows"]:
                allowed.setdefault(f"{f} {m}", set()).update(r["key_exprs"])
    assert "ingress declare_queryable" not in allowed and "ingress put" not in allowed, allowed
    assert allowed["ingress query"] == {str(k) for k in service}
    for what in ("ingress declare_subscriber", "ingress declare_liveliness_subscriber", "ingress liveliness_query"):
        for k in allowed[what]:
            assert not any(zenoh.KeyExpr(k).intersects(s) for s in service), (what, k)
    glider = "nsb3-r1"
    for k in S.glider_keys(glider):
        assert any(zenoh.KeyExpr(a).includes(zenoh.KeyExpr(k)) for a in allowed["ingress declare_subscriber"]), k
        assert any(zenoh.KeyExpr(a).includes(zenoh.KeyExpr(k)) for a in allowed["egress put"]), k
    assert any(zenoh.KeyExpr(a).includes(zenoh.KeyExpr(S.alive_key(glider)))
               for a in allowed["ingress declare_liveliness_subscriber"])
