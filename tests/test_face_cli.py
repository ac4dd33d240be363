"""The pilot-facing fixes of issue 15: replay of several logs onto a real listener, the busy-port
message, a closed pipe, the MCAP message count, and the DR-speed warning of ``simstack run``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from simstack.resources import REPO_ROOT, shipped
from simstack.telemetry import LOCAL_ENDPOINT
from simstack.telemetry.mcaplog import read_log
from simstack.telemetry.observer import telemetry_observers
from simstack.telemetry.replay import default_connect
from simstack.telemetry.synthetic import fly_synthetic
from test_telemetry_support import Listener, env, wait_for

NSB3 = "missions/comet/missions/nsb3.mi"


def _log(tmp_path: Path, glider: str, n: int) -> tuple[Path, int]:
    mcap = tmp_path / f"paper-{glider}.mcap"
    with telemetry_observers(glider=glider, mcap_path=mcap, zenoh=False) as obs:
        fly_synthetic(obs, n)
    return mcap, len(read_log(mcap).messages)


def test_mcap_metadata_counts_the_messages(tmp_path):
    mcap, n = _log(tmp_path, "cnt", 300)
    meta = read_log(mcap).metadata["telemetry"]
    assert n > 300 and int(meta["mcap_messages"]) == n


def test_replay_of_a_glob_reaches_a_real_listener(tmp_path):
    (a, na), (b, nb) = _log(tmp_path, "ga", 120), _log(tmp_path, "gb", 80)
    lis = Listener(tmp_path, "simstack/**", "--timeout", "300", "--count", str(na + nb), name="glob")
    try:
        res = subprocess.run(f"{sys.executable} -m simstack replay {tmp_path}/paper-*.mcap --rate max "
                             f"--connect {lis.endpoint}", shell=True, capture_output=True, text=True, env=env())
        assert res.returncode == 0, res.stderr
        assert res.stderr.count("simstack replay: ") == 2
        rc, err = lis.wait(300)
    finally:
        lis.kill()
    keys = [s["key"] for s in lis.samples()]
    assert rc == 0 and len(keys) == na + nb, err
    assert sum(k.startswith("simstack/ga/") for k in keys) == na and sum(k.startswith("simstack/gb/") for k in keys) == nb


def test_replay_connects_where_listen_listens_by_default():
    assert default_connect(None, None) == [LOCAL_ENDPOINT]
    assert default_connect(None, ["tcp/127.0.0.1:0"]) == []
    assert default_connect(["tcp/127.0.0.1:1234"], None) == ["tcp/127.0.0.1:1234"]


def test_a_second_listener_says_who_holds_the_port(tmp_path):
    lis = Listener(tmp_path, "simstack/**", "--timeout", "300", name="first")  # holds the port until killed
    try:
        res = subprocess.run([sys.executable, "-m", "simstack", "listen", "--listen", lis.endpoint, "--timeout", "1"],
                             capture_output=True, text=True, env=env())
    finally:
        lis.kill()
    assert res.returncode == 2
    assert res.stderr.strip() == f"simstack listen: error: another listener holds {lis.port}; use --connect"


def test_a_closed_pipe_is_no_traceback(tmp_path):
    res = subprocess.run(["bash", "-c", f"{sys.executable} -m simstack run {REPO_ROOT / NSB3} --max-hours 0.2 "
                          "--no-zenoh --no-mcap | head -1"], capture_output=True, text=True, env=env(), cwd=tmp_path)
    assert res.stdout.startswith("mission nsb3") and res.stderr == ""


def test_shipped_missions_are_found_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert shipped(NSB3) == REPO_ROOT / NSB3 and shipped(NSB3).is_file()
    assert shipped("missions/../pyproject.toml") == Path("missions/../pyproject.toml")  # nothing outside missions/
    assert shipped("logs/x.csv") == Path("logs/x.csv")


def test_run_warns_about_a_list_built_for_another_dr_speed(tmp_path):
    from simstack.glidersim.dr_check import dr_speed_warning, vehicle_tactics

    v_sim, v_dr, _, _ = vehicle_tactics("paper")
    assert dr_speed_warning(v_dr * 1.04, "paper") is None
    warn = dr_speed_warning(0.420, "paper", "dr.csv")  # a list built for a DR that takes the body for the path
    assert warn is not None and "dr.csv" in warn and "--vehicle paper" in warn
    # the paper glider dead-reckons with its firmware's angle of attack: DR below the truth, as the paper's
    assert 0.85 < v_dr / v_sim < 0.95


def test_the_readmes_sample_files_and_specs_are_found_from_any_folder(tmp_path, monkeypatch, capsys):
    """The README's table names tests/data/currents/... and missions/ensemble_*.toml: from another
    folder they are the repository's copies -- in a --field list each part, in `currents` each file."""
    import argparse

    from simstack.cli import main
    from simstack.resources import resolve_args

    monkeypatch.chdir(tmp_path)
    hycom = "tests/data/currents/hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
    a = resolve_args(argparse.Namespace(field=f"{hycom},paper_3d_jet", files=[hycom, "nope.nc"],
                                        spec="missions/ensemble_table11.toml"))
    assert a.field == f"{REPO_ROOT / hycom},paper_3d_jet" and a.files == [str(REPO_ROOT / hycom), "nope.nc"]
    assert a.spec == str(REPO_ROOT / "missions/ensemble_table11.toml")
    assert shipped("tests/../pyproject.toml") == Path("tests/../pyproject.toml")  # nothing outside ours
    assert main(["currents", hycom, "--json"]) == 0
    assert "water_u" in capsys.readouterr().out
