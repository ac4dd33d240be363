"""``simstack serve``: the command line of the service (its options, SIGTERM, the exit)."""

from __future__ import annotations

import signal

from .serve import CANCEL_KEY, DEFAULT_LISTEN, STATUS_KEY, SUBMIT_KEY, Service


def run_cli(args) -> int:
    from ..errors import UserError

    executor = None
    if args.scheduler:  # the runs go to the Dask cluster that also flies ensembles
        from simstack.ensemble.executor import DaskExecutor

        executor = DaskExecutor(args.scheduler)
    try:
        svc = Service(args.listen or [DEFAULT_LISTEN], args.connect or (), workers=args.workers,
                      max_bytes=args.max_bytes, max_hours=args.max_hours, logs_dir=args.logs, config=args.config,
                      max_queued=args.max_queued, client_rate_per_min=args.rate,
                      total_rate_per_min=4 * args.rate, grace_s=args.grace, executor=executor,
                      max_runs_kept=args.keep_runs)
    except ValueError as e:
        raise UserError(str(e)) from None

    def _term(signum, frame):  # docker stop sends SIGTERM: cancel the runs, close cleanly
        svc.stop()

    signal.signal(signal.SIGTERM, _term)
    try:
        svc.serve_forever()
    except ValueError as e:  # the port is taken, a bad endpoint
        raise UserError(str(e)) from None
    except KeyboardInterrupt:
        svc.stop()
        svc.close()
    return 0


def register(sub) -> None:
    from simstack.limits import (GRACE_S, KEPT_RUNS, MAX_HOURS, QUEUED_RUNS, SUBMISSION_BYTES, SUBMISSIONS_PER_MIN,
                                 WORKERS, arg)

    p = sub.add_parser(
        "serve", help="a service on Zenoh that flies submitted missions (submit / status / cancel)",
        description=(f"Fly missions submitted over Zenoh. Queryables: {SUBMIT_KEY} (JSON: mission, mafiles, name, "
                     f"glider, options), {STATUS_KEY}, {CANCEL_KEY}. Each run publishes simstack/<glider>/... "
                     "and logs to <logs>/<glider>.mcap. Listens on loopback unless told otherwise."))
    p.add_argument("--listen", action="append", metavar="ENDPOINT",
                   help=f"Zenoh endpoint to listen on (repeatable; default {DEFAULT_LISTEN}; "
                        "tcp/0.0.0.0:7447 to accept other machines)")
    p.add_argument("--connect", action="append", metavar="ENDPOINT", help="Zenoh router/peer to connect to (repeatable)")
    p.add_argument("--workers", type=arg(WORKERS, integer=True), default=2, help="runs flying at once (default: %(default)s)")
    p.add_argument("--max-bytes", type=arg(SUBMISSION_BYTES, integer=True), default=1_000_000, help="largest submission accepted (default: %(default)s)")
    p.add_argument("--max-hours", type=arg(MAX_HOURS), default=240.0, help="longest mission flown, hours (default: %(default)s)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="fly the runs as tasks on this Dask scheduler (tcp://HOST:8786) instead of local processes")
    p.add_argument("--logs", default="logs/serve", help="directory for the runs' MCAP logs (default: %(default)s)")
    p.add_argument("--config", default=None, metavar="FILE",
                   help="JSON5 Zenoh configuration: access control, user/password authentication, TLS "
                        "(docs/security.md; default: none, loopback only)")
    p.add_argument("--max-queued", type=arg(QUEUED_RUNS, integer=True), default=16, help="runs waiting for a worker before submissions "
                   "are answered 'busy' (default: %(default)s)")
    p.add_argument("--rate", type=arg(SUBMISSIONS_PER_MIN), default=30.0, help="submissions a minute one client may make "
                   "(default: %(default)s; the service as a whole takes 4x that)")
    p.add_argument("--keep-runs", type=arg(KEPT_RUNS, integer=True), default=1000, help="finished runs whose record "
                   "(state, summary, error) status still answers; the oldest is dropped (default: %(default)s)")
    p.add_argument("--grace", type=arg(GRACE_S), default=5.0, help="seconds a cancelled run has to answer the cancel "
                   "before it is killed (a run that answered closes its logs however long a loaded machine takes, "
                   "up to 120 s); shutdown gives all runs one grace period together (default: %(default)s)")
    p.set_defaults(func=run_cli)
