"""``simstack campaign SCENARIO.toml``: plan on the forecast, fly in the truth, re-plan at every surfacing.

Flies every ``[[strategy]]`` of the campaign file side by side in the same
truth and forecast, and writes into the campaign folder (``--out``, default
``logs/campaign/<name>``): every leg's plan, list, mission files (the
``.mi`` and ``goto_l10.ma`` a pilot would send), the flight's records and
events; ``report.md``, ``tracks.png`` (tracks over the truth's current) and
``campaign.mcap`` (both tracks and every plan as Foxglove GeoJSON).
A killed campaign goes on from its last completed surfacing with
``--resume DIR``; a damaged or foreign ``state.json`` there is refused with
one line (delete it to fly that strategy again from its start). The folder
is proved writable before anything is planned or flown (exit 2); a write
that fails later (a full disk) ends the run with exit 1, naming the file and
the legs that are complete, from which ``--resume`` goes on. The format
of the file is in ``simstack/campaign/config.py`` (example:
``missions/campaign_jet.toml``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from simstack.errors import UserError


def register(sub) -> None:
    p = sub.add_parser("campaign", help="plan on a forecast, fly in the truth, re-plan at every surfacing: "
                                        "strategies side by side", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario", nargs="?", metavar="SCENARIO.toml", help="campaign file (not with --resume)")
    p.add_argument("--out", metavar="DIR", help="campaign folder (default logs/campaign/<name>; must be new or empty)")
    p.add_argument("--resume", metavar="DIR", help="go on with the campaign in DIR from its last completed surfacing")
    p.add_argument("--json", action="store_true", help='print {"strategies": [{"name", "arrived", ...}]} on stdout')
    p.add_argument("--foxglove", nargs="?", const="", default=None, metavar="[HOST:]PORT",
                   help="serve every leg live to the Foxglove app over WebSocket, each strategy on "
                        "simstack/campaign/<strategy>/... (default 127.0.0.1:8765)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from simstack.campaign.config import load_campaign
    from simstack.campaign.loop import CampaignFailed, kept_on_disk, load_resume, run_campaign
    from simstack.outfiles import OutputWriteError

    if (args.scenario is None) == (args.resume is None):
        raise UserError("give a campaign file, or --resume DIR (not both)")
    if args.resume is not None:
        if args.out is not None:
            raise UserError("--out does not go with --resume (the campaign stays in its folder)")
        out = Path(args.resume)
        cfg = load_resume(out)
    else:
        cfg = load_campaign(args.scenario)
        out = Path(args.out) if args.out else Path("logs") / "campaign" / cfg.name

    def say(msg: str) -> None:
        print(msg, file=sys.stderr if args.json else sys.stdout, flush=True)

    live = None
    if args.foxglove is not None:
        from simstack.telemetry.foxglove import FoxgloveView, parse_address

        try:
            host, port = parse_address(args.foxglove)
            live = FoxgloveView("campaign", host, port, close_at_end=False)
        except ValueError as e:
            raise UserError(str(e)) from None
        print(f"simstack campaign: Foxglove live view on {live.url} (app: Open connection -> Foxglove WebSocket)",
              file=sys.stderr, flush=True)
    try:
        res = run_campaign(cfg, out, resume=args.resume is not None, say=say, live=live)
        md, fig, mcap = _write_report(res, out)
    except CampaignFailed as e:
        print(f"simstack campaign: {e}", file=sys.stderr)
        return 1
    except OutputWriteError as e:  # a full disk, a read-only file system: what is complete stays usable
        print(f"simstack campaign: {e}; kept in {out}: {kept_on_disk(cfg, out)}; once the folder can be "
              f"written, `simstack campaign --resume {out}` goes on from there (and writes the report)",
              file=sys.stderr)
        return 1
    finally:
        if live is not None:
            live.close()
    say(f"report {md}, figure {fig}, MCAP {mcap} (open in Foxglove)")
    if args.json:
        print(json.dumps(res.to_dict()))
    else:
        for s in res.strategies:
            say(f"{s.name:>24}: {'arrived' if s.arrived else 'did not arrive'}, {s.arrival_error_m / 1000:.2f} km "
                f"from the goal after {s.travel_time_d:.3f} d, {s.surfacings} surfacings, {s.replans} re-plans, "
                f"{s.distance_km:.1f} km")
    return 0


def _write_report(res, out: Path) -> tuple[Path, Path, Path]:
    """report.md, tracks.png and campaign.mcap, each named if it cannot be written."""
    from simstack.campaign.report import write_figure, write_markdown, write_mcap
    from simstack.outfiles import writing

    with writing(out / "tracks.png", discard=(out / "tracks.png",)) as p:
        fig = write_figure(res, p)
    with writing(out / "report.md", discard=(out / "report.md",)) as p:
        md = write_markdown(res, p, fig)
    with writing(out / "campaign.mcap", discard=(out / "campaign.mcap.tmp",)) as p:
        mcap = write_mcap(res, p)
    return md, fig, mcap
