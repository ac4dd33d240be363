"""Per-member results on disk, so an interrupted ensemble resumes where it stopped.

Layout of an ensemble's output directory::

    spec.toml          the spec as given (the study's record)
    plan.json          the shared plan and DR list (computed once; reused by --resume)
    members/m000012.json   one file per finished member: its inputs and results
    ensemble.nc        the Dataset (written at the end)

A member file is written to a temporary name and renamed, so a kill never
leaves half a file; on ``--resume`` a member counts as done only if its file
parses and its inputs are the ones the spec draws now (a changed spec
recomputes the members it changed; a member that failed is tried again).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from simstack.errors import UserError


class MemberStore:
    """The ``members/`` directory of one ensemble."""

    def __init__(self, out_dir: str | Path) -> None:
        self.out = Path(out_dir)
        self.dir = self.out / "members"
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UserError(f"--out {self.out}: cannot create the output directory: {e}") from None

    def path(self, member: int) -> Path:
        return self.dir / f"m{member:06d}.json"

    def load(self, inputs: dict[str, Any]) -> dict[str, Any] | None:
        """The stored record of this member if it was computed with these very inputs, else None."""
        p = self.path(int(inputs["member"]))
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(rec, dict) or rec.get("inputs") != _jsonable(inputs) or not isinstance(rec.get("result"), dict):
            return None
        if rec["result"].get("error") is not None:  # a failure is tried again (its worker may have died)
            return None
        return rec

    def save(self, inputs: dict[str, Any], result: dict[str, Any]) -> None:
        p = self.path(int(inputs["member"]))
        tmp = p.with_suffix(".json.tmp")
        tmp.write_text(json.dumps({"inputs": _jsonable(inputs), "result": _jsonable(result)}), encoding="utf-8")
        os.replace(tmp, p)

    def write_json(self, name: str, obj: Any) -> Path:
        p = self.out / name
        tmp = p.with_name(p.name + ".tmp")
        tmp.write_text(json.dumps(_jsonable(obj)), encoding="utf-8")
        os.replace(tmp, p)
        return p

    def read_json(self, name: str) -> Any | None:
        try:
            return json.loads((self.out / name).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None


def _jsonable(obj: Any) -> Any:
    """JSON's view of a record (NaN as null, numpy numbers as Python's), so a stored record compares equal."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (bool, str)) or obj is None:
        return obj
    if isinstance(obj, int) and not hasattr(obj, "dtype"):
        return obj
    v = float(obj)
    return None if math.isnan(v) else v
