"""Per-member results on disk, so an interrupted ensemble resumes where it stopped.

Layout of an ensemble's output directory::

    spec.toml          the spec as given (the study's record)
    plan.json          the shared plan and DR list (computed once; reused by --resume)
    members/m000012.json   one file per finished member: its inputs and results
    ensemble.nc        the Dataset (written at the end)

A member file is written atomically (:func:`simstack.outfiles.atomic_write_json`:
temporary name, fsync, rename), so a kill or a full disk never leaves half a
file; on ``--resume`` a member counts as done only if its file parses, holds
every result field as a number, and its inputs are the ones the spec draws now
(a changed spec recomputes the members it changed; a member that failed is
tried again). A member file that is damaged (truncated, wrong types, missing
fields) is flown again, and said so (:attr:`MemberStore.unusable`): a
member's flight costs seconds, and the spec's seed draws it again exactly,
so flying it again is what a pilot wants -- unlike a campaign's legs, which
``simstack campaign --resume`` refuses to replace.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from simstack.errors import UserError
from simstack.outfiles import atomic_write_json, describe_os_error

from .members import RESULT_FIELDS


class MemberStore:
    """The ``members/`` directory of one ensemble."""

    def __init__(self, out_dir: str | Path) -> None:
        self.out = Path(out_dir)
        self.dir = self.out / "members"
        #: member files that were there but could not be used (damaged), with why: flown again
        self.unusable: list[str] = []
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UserError(f"--out {self.out}: cannot create the output directory: {describe_os_error(e)}") from None

    def path(self, member: int) -> Path:
        return self.dir / f"m{member:06d}.json"

    def load(self, inputs: dict[str, Any]) -> dict[str, Any] | None:
        """The stored record of this member if it was computed with these very inputs, else None."""
        p = self.path(int(inputs["member"]))
        if not p.exists():
            return None
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            self.unusable.append(f"{p.name}: {'not valid JSON (truncated or damaged)' if isinstance(e, ValueError) else describe_os_error(e)}")
            return None
        why = _record_problem(rec, int(inputs["member"]))
        if why is not None:
            self.unusable.append(f"{p.name}: {why}")
            return None
        if rec["inputs"] != jsonable(inputs):  # the spec changed this member: flown with its new inputs
            return None
        if rec["result"].get("error") is not None:  # a failure is tried again (its worker may have died)
            return None
        return rec

    def save(self, inputs: dict[str, Any], result: dict[str, Any]) -> None:
        """Raises :class:`simstack.outfiles.OutputWriteError` naming the file if it cannot be written.

        Not fsync-ed (``durable=False``): thousands of members would pay 7-17 ms each
        (benchmarks/outfiles.py); a member file a power
        cut left empty does not parse and is flown again by ``--resume``, as any damaged one."""
        atomic_write_json(self.path(int(inputs["member"])), {"inputs": jsonable(inputs), "result": jsonable(result)},
                          durable=False)

    def write_json(self, name: str, obj: Any) -> Path:
        return atomic_write_json(self.out / name, jsonable(obj))

    def kept(self, inputs: list[dict[str, Any]]) -> int:
        """How many of these members are complete on disk (what a ``--resume`` reuses)."""
        return sum(1 for m in inputs if self.load(m) is not None)

    def read_json(self, name: str) -> Any | None:
        try:
            return json.loads((self.out / name).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None


def _record_problem(rec: Any, member: int) -> str | None:
    """Why a member file's content is not a record simstack wrote for ``member``, or None."""
    if not isinstance(rec, dict) or not isinstance(rec.get("inputs"), dict) or not isinstance(rec.get("result"), dict):
        return 'expected {"inputs": {...}, "result": {...}}'
    res = rec["result"]
    if rec["inputs"].get("member") != member or res.get("member", member) != member:
        return f"holds member {rec['inputs'].get('member')!r}, not {member}"
    for k in RESULT_FIELDS:
        if k not in res:
            return f"result has no {k!r}"
        v = res[k]
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
            return f"result {k!r} is {v!r}, not a number"
    if res.get("error") is not None and not isinstance(res["error"], str):
        return f"result 'error' is {res['error']!r}, not text"
    return None


def jsonable(obj: Any) -> Any:
    """JSON's view of a record (NaN as null, numpy numbers as Python's), so a stored record compares equal."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (bool, str)) or obj is None:
        return obj
    if isinstance(obj, int) and not hasattr(obj, "dtype"):
        return obj
    v = float(obj)
    return None if math.isnan(v) else v
