"""Plan on a current file and write what the glider needs: ``simstack plan --field``.

Why in guidance: the plan (:func:`simstack.planner.field_plan.field_scenario`, A*TVE) becomes the
files a pilot sends: ``path.csv`` (the planned path), ``dr_list.csv`` (the OPT dead-reckoning
waypoint list, which ``simstack run`` flies from the plan's start) and ``goto_l10.ma`` (the same list
as a Slocum ``goto_list`` behaviour file) -- turning a plan into lists is this layer's job.
"""

from __future__ import annotations

from dataclasses import dataclass, field as dc_field
from pathlib import Path

from simstack.errors import UserError
from simstack.geo import LocalFrame
from simstack.guidance.goto_ma import goto_list_ma
from simstack.guidance.lists import create_dr_list
from simstack.ocean.factory import open_field_files
from simstack.planner.field_plan import plan_in_corridor
from simstack.planner.plan import ScenarioPlan

__all__ = ["FieldPlan", "plan_on_field"]


@dataclass
class FieldPlan:
    """A plan on a current file: the plan, its frame, field and the files written."""

    plan: ScenarioPlan
    frame: LocalFrame
    field: object
    start: tuple[float, float]
    goal: tuple[float, float]
    files: dict
    corridor: dict = dc_field(default_factory=dict)  # the area the graph covered (planner.field_plan.plan_in_corridor)

    def to_dict(self) -> dict:
        d = self.plan.to_dict()
        d["start"] = [self.start[0], self.start[1]]
        d["goal"] = [self.goal[0], self.goal[1]]
        for which in ("unsmoothed", "smoothed"):
            p = getattr(self.plan, which)
            if p is None:
                continue
            lat, lon = self.frame.to_latlon(p.xy_m[:, 0], p.xy_m[:, 1])
            d[which]["path_lat_lon"] = [[float(a), float(b), float(t)] for a, b, t in zip(lat, lon, p.t_s)]
        d["field"] = {"files": list(self.field.sources), "epoch": str(self.field.epoch) + "Z",
                      "start_time_s": self.plan.scenario.start_time_s}
        d["outputs"] = {k: str(v) for k, v in self.files.items()}
        d["corridor"] = dict(self.corridor)
        return d


def plan_on_field(field_spec, start, goal, start_time, out_dir: str | Path | None = "logs/plan", **kw) -> FieldPlan:
    """Plan, then write ``path.csv``, ``dr_list.csv`` and ``goto_l10.ma`` into ``out_dir`` (None: write nothing).

    Raises ``simstack.planner.astar.NoPathError`` if the goal cannot be reached."""
    from simstack.planner.astar import NoPathError

    try:
        res, sc, field, where = plan_in_corridor(field_spec, start, goal, start_time, **kw)
    except NoPathError as e:
        field = open_field_files(field_spec)
        if field.steady:
            raise
        end = field.datetime(field.time_span_s[1])
        raise NoPathError(f"{e}; or the route takes longer than the field's data, which ends at {end} UTC "
                          f"({(field.time_span_s[1] - sc.start_time_s) / 3600.0:.1f} h after the start)") from None
    files: dict = {}
    if out_dir is not None:
        out = Path(out_dir)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UserError(f"cannot create {out}: {e.strerror}") from None
        pp = res.to_planned_path("smoothed" if res.smoothed is not None else "unsmoothed")
        pp.meta.update(origin_lat_deg=repr(start[0]), origin_lon_deg=repr(start[1]),
                       field=",".join(field.sources), field_epoch=str(field.epoch) + "Z")
        files["path"] = out / "path.csv"
        pp.write(files["path"])
        dr = create_dr_list(sc.make_field(), pp, sc.tactics, "OPT", origin=sc.origin)
        dr.meta["field"] = ",".join(field.sources)
        dr.meta["path_file"] = "path.csv"
        files["dr_list"] = out / "dr_list.csv"
        files["ma"] = out / "goto_l10.ma"
        try:
            files["dr_list"].write_text(dr.to_csv(), encoding="utf-8")
            files["ma"].write_text(goto_list_ma(dr, sc.origin), encoding="utf-8")
        except OSError as e:
            raise UserError(f"cannot write into {out}: {e.strerror}") from None
    return FieldPlan(res, sc.origin, field, tuple(start), tuple(goal), files, where)
