"""Issue 23, partial files: a killed run's or a full disk's logs read with the standard readers.

Findings on main: after SIGKILL or a full disk the MCAP had no footer and
``mcap.reader.make_reader(f).iter_messages()`` failed (RecordLengthLimitExceeded);
on a full disk the same error line was printed once per batch (182 times) and
the ``.dbd`` being written was left cut, unreadable by dbdreader.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import dbdreader
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from simstack.telemetry.mcaplog import McapLog, read_log
from test_telemetry_support import env, wait_for

REPO = Path(__file__).resolve().parents[1]
NSB3 = REPO / "missions" / "comet" / "missions" / "nsb3.mi"
SIMSTACK = [sys.executable, "-c", "import sys; from simstack.cli import main; sys.exit(main())"]


def _chunk_messages(path: Path) -> int:
    """Messages in the file's complete chunks, counted by the library's stream reader up to a cut."""
    n = 0
    try:
        for rec in StreamReader(open(path, "rb")).records:
            n += type(rec).__name__ == "Message"
    except Exception:  # the cut tail (what a killed run may leave): its chunk is lost
        pass
    return n


def test_a_sigkilled_run_reads_with_make_reader_to_its_last_chunk(tmp_path):
    """A real paced nsb3 run (simulation and telemetry sidecar) killed -9 once several chunks are on disk."""
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([*SIMSTACK, "run", str(NSB3), "--no-zenoh", "--speed", "1500", "--max-hours", "24",
                             "--mcap", str(path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env(), start_new_session=True)
    try:
        # a chunk is ~30-40 kB on disk (256 kB of JSON states, zstd): > 120 kB is several chunks
        wait_for(lambda: path.exists() and path.stat().st_size > 120_000, timeout=120)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    with open(path, "rb") as f:
        reader = make_reader(f)
        got = [(c.topic, m) for _, c, m in reader.iter_messages()]
    cycles = [json.loads(m.data)["cycle"] for t, m in got if t.endswith("/state")]
    assert len(cycles) > 300 and cycles == list(range(len(cycles)))  # every state of the chunks, in order
    # nothing the file's complete chunks hold is missed: at most the chunk being filled was lost
    assert len(got) == _chunk_messages(path)
    log = read_log(path)
    assert not log.complete and "did not close it" in log.error and len(log.messages) == len(got)
    assert "run" in log.metadata and "run_config.json" in log.attachments  # written before the first chunk


def test_a_log_stopped_by_a_failed_write_stays_readable(tmp_path):
    """McapLog on a disk with 60 kB free: the write that does not fit goes in part, as on a real disk,
    then fails with ENOSPC; one error, and the file reads with make_reader up to its last chunk."""
    path = tmp_path / "full.mcap"
    seen: list[str] = []
    log = McapLog(path, chunk_size=4096, on_error=seen.append)
    cid = log.channel("simstack/f/state")
    f = log._file
    real_write = f.write
    disk = {"free": 60_000}

    def write(data):  # bytes past the file's end need free space; bytes over old ones do not
        size = os.fstat(f.fileno()).st_size
        grow = max(0, f.tell() + len(data) - size)
        if grow > disk["free"]:
            if disk["free"] == 0:
                raise OSError(28, "No space left on device")
            n = len(data) - grow + disk["free"]
            disk["free"] = 0
            return real_write(data[:n])
        disk["free"] -= grow
        return real_write(data)

    f.write = write
    for k in range(20_000):
        log.add(cid, 10**9 * k, b'{"cycle":%d,"pad":"%s"}' % (k, b"%x" % (k * 2654435761 % 2**32) * 8))
    log.close()
    assert len(seen) == 1 and f"MCAP log {path}: No space left on device (errno 28)" in seen[0], seen
    with open(path, "rb") as fh:
        cycles = [json.loads(m.data)["cycle"] for _, _, m in make_reader(fh).iter_messages()]
    assert 100 < len(cycles) < 20_000 and cycles == list(range(len(cycles)))
    assert f"keeps {len(cycles)} messages" in seen[0]


def _fsize_limit(limit_bytes: int):
    def pre() -> None:
        import resource

        # writes past the limit fail with EFBIG, as on a full disk (Python ignores SIGXFSZ)
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
    return pre


@pytest.mark.parametrize("limit", [120_000, 200_000])
def test_a_full_disk_is_said_once_exits_1_and_leaves_readable_files(tmp_path, limit):
    """nsb3 for 3 h with an MCAP, .dbd and .dba logs, under a 120/200 kB file size limit."""
    argv = [*SIMSTACK, "run", str(NSB3), "--no-zenoh", "--max-hours", "3", "--json", "--mcap", str(tmp_path / "run.mcap"),
            "--dbd", str(tmp_path / "dbd"), "--dba", str(tmp_path / "dba")]
    p = subprocess.run(argv, capture_output=True, text=True, preexec_fn=_fsize_limit(limit), timeout=300, env=env())
    assert p.returncode == 1, p.stderr[-2000:]
    assert "Traceback" not in p.stderr
    err = [ln for ln in p.stderr.splitlines() if "File too large" in ln]
    # one line per log that failed, each naming its file; no line twice
    assert len(err) == 2 and len(set(p.stderr.splitlines())) == len(p.stderr.splitlines()), p.stderr
    mcap_line = next(ln for ln in err if "MCAP log" in ln)
    assert str(tmp_path / "run.mcap") in mcap_line
    dbd_line = next(ln for ln in err if "Dinkum log" in ln)
    assert re.search(r"dbd/comet_sim-\d{4}-\d{3}-\d\d-\d{3}\.dbd", dbd_line), dbd_line
    s = json.loads(p.stdout)
    assert len(s["log_failures"]) == 2 and all("kept" in f or "keeps" in f for f in s["log_failures"]), s["log_failures"]
    # what the MCAP line says the file keeps is what the library's standard reader reads
    with open(tmp_path / "run.mcap", "rb") as f:
        n = sum(1 for _ in make_reader(f).iter_messages())
    assert n > 0 and f"keeps {n} messages" in mcap_line
    # every .dbd left reads with dbdreader, alone and as one mission; no temporary file is left
    dbds = sorted((tmp_path / "dbd").glob("*.dbd"))
    assert dbds
    for d in dbds:
        assert d.read_bytes().endswith(b"X"), f"{d.name} is cut"  # a Dinkum file ends with 'X' (dbdreader reads
        # a cut one silently short)
        t, depth = dbdreader.DBD(str(d), cacheDir=str(tmp_path / "dbd" / "cache")).get("m_depth")
        assert len(t) > 10
    m = dbdreader.MultiDBD(pattern=str(tmp_path / "dbd" / "*.dbd"), cacheDir=str(tmp_path / "dbd" / "cache"))
    assert len(m.get("m_depth")[0]) > 10
    assert not [q for q in tmp_path.rglob("*.tmp")]
    assert {q.stem for q in (tmp_path / "dba").glob("*.dba")} <= {q.stem for q in dbds}
