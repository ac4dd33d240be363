"""The run's MCAP file, read back with the mcap library's own reader."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

from mcap.reader import make_reader

from simstack.telemetry import schema as S
from simstack.telemetry.mcaplog import McapLog, read_log
from simstack.telemetry.observer import telemetry_observers
from simstack.telemetry.synthetic import START_EPOCH_S, fly_synthetic, synthetic_state
from test_telemetry_support import env, wait_for


def test_channels_schemas_times_metadata_and_attachments(tmp_path):
    path = tmp_path / "run.mcap"
    files = {"mission.mi": "behavior: surface\n", "goto_l10.ma": "behavior_name=goto_list\n"}
    n = 400
    with telemetry_observers(glider="m1", mcap_path=path, zenoh=False, fix_every_s=0.0) as obs:
        fly_synthetic(obs, n, meta={"files": files, "speed": None, "vehicle": "synthetic"})
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == obs.report["mcap_messages"]
        topics = {c.topic: (c.message_encoding, summary.schemas[c.schema_id]) for c in summary.channels.values()}
        assert set(topics) == set(S.glider_keys("m1"))
        for topic, (enc, sch) in topics.items():
            assert enc == "json" and sch.encoding == "jsonschema"
        assert topics["simstack/m1/state"][1].name == "simstack.State"
        assert json.loads(topics["simstack/m1/state"][1].data) == S.state_schema()
        assert topics["simstack/m1/fix/true"][1].name == "foxglove.LocationFix"
        assert all(ci.compression == "zstd" for ci in summary.chunk_indexes)
        states, fixes = [], {"true": [], "dr": []}
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            d = json.loads(msg.data)
            if channel.topic.endswith("/state"):
                # log time = the mission's start date + simulation time, in ns
                assert abs(msg.log_time - (START_EPOCH_S + d["t_s"]) * 1e9) < 1e3 and msg.log_time == msg.publish_time
                states.append(d)
            elif "/fix/" in channel.topic:
                fixes[channel.topic.rsplit("/", 1)[1]].append((msg.log_time, d))
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    assert [d["cycle"] for d in states] == list(range(n))
    # both tracks, every cycle (fix_every_s=0), decimal degrees from DDMM, altitude = -depth
    from simstack.geo import ddmm_to_deg

    for which, la, lo, de in (("true", "xs_lat", "xs_lon", "xs_depth"), ("dr", "m_lat", "m_lon", "m_depth")):
        assert len(fixes[which]) == n
        for k in (0, 137, n - 1):
            t, st = synthetic_state(k)
            ns, d = fixes[which][k]
            assert d["timestamp"]["sec"] * 10**9 + d["timestamp"]["nsec"] == ns
            assert abs(d["latitude"] - ddmm_to_deg(st[la])) < 1e-9  # degrees: 0.1 mm
            assert abs(d["longitude"] - ddmm_to_deg(st[lo])) < 1e-9
            assert abs(d["altitude"] + st[de]) < 1e-9
    assert metadata["run"]["glider"] == "m1" and metadata["run"]["vehicle"] == "synthetic"
    assert json.loads(metadata["summary"]["cycles"]) == n
    assert attachments["mission.mi"] == files["mission.mi"].encode()
    assert attachments["goto_l10.ma"] == files["goto_l10.ma"].encode()
    assert "run_config.json" in attachments


def test_run_killed_midway_leaves_a_file_readable_to_its_last_chunk(tmp_path):
    path = tmp_path / "killed.mcap"
    # a long paced run with no Zenoh; the whole process group (simulation and sidecar) is killed
    proc = subprocess.Popen(
        [sys.executable, "-m", "simstack.telemetry.synthetic", "--glider", "k1", "--cycles", "10000000",
         "--speed", "8000", "--mcap", str(path), "--no-zenoh"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env(), start_new_session=True,
    )
    try:
        wait_for(lambda: path.exists() and path.stat().st_size > 150_000, timeout=120)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    # the mcap library's standard reader reads it (the file ends in a trailer: a footer without
    # summary, so its seeking reader reads the data section in order) ...
    with open(path, "rb") as f:
        cycles = [json.loads(msg.data)["cycle"] for _, channel, msg in make_reader(f).iter_messages()
                  if channel.topic.endswith("/state")]
    assert len(cycles) > 500 and cycles == list(range(len(cycles)))  # every complete chunk, in order
    # ... and so does ours, telling that the run did not close the file
    log = read_log(path)
    assert not log.complete and "did not close it" in log.error
    assert [json.loads(m.data)["cycle"] for m in log.messages if m.topic.endswith("/state")] == cycles


def test_read_log_names_a_file_that_is_not_mcap(tmp_path):
    import pytest

    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"hello")
    with pytest.raises(ValueError, match="x.mcap: not an MCAP file"):
        read_log(bad)


def test_unknown_topic_is_refused(tmp_path):
    import pytest

    log = McapLog(tmp_path / "t.mcap")
    with pytest.raises(ValueError, match="not a simstack"):
        log.channel("other/thing")
    log.close()


def test_our_chunked_writer_passes_the_library_readers_crc_checks(tmp_path):
    """Every record of the file, through the library's stream reader with CRC validation,
    and the summary's statistics against what was written."""
    from collections import Counter

    from mcap.stream_reader import StreamReader

    path = tmp_path / "crc.mcap"
    log = McapLog(path, chunk_size=4096)
    cid = log.channel("simstack/c/state")
    eid = log.channel("simstack/c/event")
    for k in range(2000):
        log.add(cid, 10**9 * k, b'{"cycle":%d}' % k)
        if k % 100 == 0:
            log.add(eid, 10**9 * k, b'{"kind":"dive"}')
    log.add_metadata("run", {"a": "b"})
    log.add_attachment("x.ma", b"text")
    log.close()
    kinds = Counter(type(r).__name__ for r in StreamReader(open(path, "rb"), validate_crcs=True).records)
    # (the stream reader opens chunks: their messages come instead of the chunk records)
    assert kinds["Message"] == 2020 and kinds["Footer"] == 1 and kinds["ChunkIndex"] > 10
    assert kinds["MessageIndex"] >= kinds["ChunkIndex"]
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        st = reader.get_summary().statistics
        assert (st.message_count, st.channel_message_counts) == (2020, {cid: 2000, eid: 20})
        assert (st.message_start_time, st.message_end_time) == (0, 1999 * 10**9)
        got = [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages()]
    assert [g for g in got if g[0].endswith("state")] == [("simstack/c/state", 10**9 * k, b'{"cycle":%d}' % k) for k in range(2000)]
    # time-ordered reading by index: the event at k=100 comes right after state 100 (same time, file order)
    i = got.index(("simstack/c/event", 100 * 10**9, b'{"kind":"dive"}'))
    assert got[i - 1][1] == 100 * 10**9


def test_batched_messages_make_the_same_file_as_one_by_one(tmp_path):
    """The sidecar writes a batch at a time (McapLog.add_many); the file must be the very
    bytes of adding each message alone (chunks closed at the same messages), and read back."""
    import random

    rnd = random.Random(3)
    msgs = []
    for k in range(6000):
        msgs.append((0, 10**18 + 4 * 10**9 * k, b'{"cycle":%d,"pad":"%s"}' % (k, b"x" * rnd.randint(50, 900))))
        if k % 5 == 0:
            msgs += [(2, msgs[-1][1], b'{"fix":"true"}'), (3, msgs[-1][1], b'{"fix":"dr"}')]
    paths = []
    for batched in (False, True):
        path = tmp_path / f"b{int(batched)}.mcap"
        log = McapLog(path, chunk_size=32 * 1024, flush_interval_s=1e9)
        cids = [log.channel(t) for t in S.glider_keys("b")]
        i = 0
        while i < len(msgs):
            seg = msgs[i:i + (rnd.randint(1, 400) if batched else 1)]
            if batched:
                log.add_many([cids[c] for c, _, _ in seg], [t for _, t, _ in seg], [d for _, _, d in seg])
            else:
                log.add(cids[seg[0][0]], seg[0][1], seg[0][2])
            i += len(seg)
        log.close()
        paths.append(path)
    assert paths[0].read_bytes() == paths[1].read_bytes()
    with open(paths[1], "rb") as f:
        got = [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f, validate_crcs=True).iter_messages(log_time_order=False)]
    assert got == [(S.glider_keys("b")[c], t, d) for c, t, d in msgs]
