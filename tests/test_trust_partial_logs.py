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
from test_telemetry_support import Listener, env, wait_for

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


@pytest.fixture(scope="module")
def killed_mcap(tmp_path_factory) -> Path:
    """A real paced nsb3 run (simulation and telemetry sidecar) killed -9 once several chunks are on disk."""
    path = tmp_path_factory.mktemp("killed") / "killed.mcap"
    proc = subprocess.Popen([*SIMSTACK, "run", str(NSB3), "--no-zenoh", "--speed", "1500", "--max-hours", "24",
                             "--mcap", str(path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env(), start_new_session=True)
    try:
        # a chunk is ~30-40 kB on disk (256 kB of JSON states, zstd): > 120 kB is several chunks
        wait_for(lambda: path.exists() and path.stat().st_size > 120_000, timeout=120)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    return path


def test_a_sigkilled_run_reads_with_make_reader_to_its_last_chunk(killed_mcap):
    path = killed_mcap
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


def test_replay_of_a_killed_run_says_it_was_cut_and_replays_every_message(killed_mcap, tmp_path):
    n = len(read_log(killed_mcap).messages)
    lis = Listener(tmp_path, "simstack/**", "--count", str(n), "--timeout", "60", name="killed-replay")
    try:
        res = subprocess.run([*SIMSTACK, "replay", str(killed_mcap), "--rate", "max", "--connect", lis.endpoint],
                             capture_output=True, text=True, env=env(), timeout=120)
        assert res.returncode == 0, res.stderr
        rc, err = lis.wait()
    finally:
        lis.kill()
    assert rc == 0, err
    assert f"{n} messages" in res.stderr and "log cut short" in res.stderr and "did not close it" in res.stderr
    assert len(lis.samples()) == n


def test_recover_rewrites_a_file_cut_inside_a_chunk_as_a_complete_one(killed_mcap, tmp_path):
    """A file cut in the middle of a write (no trailer: what an older simstack or a copy that stopped
    leaves) -- make_reader refuses it; ``simstack recover`` writes a file it reads, summary and all."""
    data = killed_mcap.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) - 20_000])  # inside the last chunk or two
    with pytest.raises(Exception):
        list(make_reader(open(cut, "rb")).iter_messages())
    in_chunks = _chunk_messages(cut)
    assert in_chunks > 200  # ~100 kB of complete chunks are left (the fixture has > 120 kB): ~300 messages
    out = tmp_path / "fixed.mcap"
    p = subprocess.run([*SIMSTACK, "recover", str(cut), "-o", str(out)], capture_output=True, text=True, env=env(),
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert f"{in_chunks} messages" in p.stderr and "was incomplete" in p.stderr
    with open(out, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == in_chunks
        got = [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages(log_time_order=False)]
        assert {m.name for m in reader.iter_metadata()} == {"run"}
        assert "run_config.json" in {a.name for a in reader.iter_attachments()}
    want = [(m.topic, m.log_time_ns, m.data) for m in read_log(cut).messages]
    assert got == want and read_log(out).complete
    assert cut.read_bytes() == data[:len(data) - 20_000]  # the input is not touched
    # never over an existing file; a file that is not MCAP is named
    again = subprocess.run([*SIMSTACK, "recover", str(cut), "-o", str(out)], capture_output=True, text=True, env=env())
    assert again.returncode == 2 and "exists" in again.stderr and len(again.stderr.strip().splitlines()) == 1
    (tmp_path / "x.mcap").write_bytes(b"not mcap")
    bad = subprocess.run([*SIMSTACK, "recover", str(tmp_path / "x.mcap")], capture_output=True, text=True, env=env())
    assert bad.returncode == 2 and "x.mcap: not an MCAP file" in bad.stderr and "Traceback" not in bad.stderr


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
    assert len(seen) == 1 and f"MCAP log {path}: No space left on device (ENOSPC)" in seen[0], seen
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


def test_listen_record_on_a_full_disk_says_so_once_and_exits_1(tmp_path):
    """``simstack listen --record`` under a 60 kB file size limit while a run publishes ~1 MB of states."""
    from simstack.telemetry.observer import telemetry_observers
    from simstack.telemetry.synthetic import fly_synthetic
    from test_telemetry_support import free_port

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    rec = tmp_path / "rec.mcap"
    lis = subprocess.Popen([*SIMSTACK, "listen", "simstack/full1/**", "--listen", endpoint, "--quiet", "--count", "1000",
                            "--timeout", "120", "--record", str(rec)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(),
                           preexec_fn=_fsize_limit(60_000))
    try:
        assert "subscribed" in lis.stderr.readline()
        with telemetry_observers(glider="full1", connect=[endpoint]) as obs:
            fly_synthetic(obs, 1500, speed=8000.0)
        _, err = lis.communicate(timeout=120)
    finally:
        if lis.poll() is None:
            lis.kill()
            lis.wait()
    assert lis.returncode == 1 and "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if "File too large" in ln]
    assert len(lines) == 1 and f"MCAP log {rec}" in lines[0], err
    with open(rec, "rb") as f:
        n = sum(1 for _ in make_reader(f).iter_messages())
    assert f"keeps {n} messages" in lines[0] and n < 1000
    assert f"1000 samples (count), {n} recorded in {rec}" in err
