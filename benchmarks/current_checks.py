"""Benchmark: what the current-file checks cost, and what they save (issue 23).

Prints, each command in a fresh child process (peak RSS is the child's own
``ru_maxrss``; the machine is shared: say the load when quoting):

1. refusals: ``simstack currents`` on a file declaring sparse 18.6 GiB
   variables, ``plan --field --grid-km 0.01`` over Cape Hatteras (177 M
   vertices) -- wall time, peak RSS, exit code, the message's start;
2. reads of real files for comparison (the checks run on every read);
3. the factor behind ``MAX_FIELD_BYTES``: peak RSS above the interpreter
   while reading a synthetic 3-D file, per byte of the float64 U and V it holds.

    python benchmarks/current_checks.py [--mib 150]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "currents"
HATTERAS = DATA / "hycom_glby0.08_expt93.0_2019030712_t003_uv3z_capehatteras.nc"
GOM3D = DATA / "hycom_gom_3d_20201117T11.nc"

sys.path.insert(0, str(ROOT / "tests"))
from test_current_file_checks import sparse_file  # noqa: E402  (one source: the file the test refuses)

CHILD = """
import json, resource, sys, time, io, contextlib
sys.path.insert(0, {root!r})
from simstack.cli import main
import numpy, xarray, netCDF4, scipy.interpolate  # the reader's imports count as the interpreter
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
err = io.StringIO()
t = time.perf_counter()
with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
    rc = main({argv!r})
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"rc": rc, "s": time.perf_counter() - t, "peak_mib": peak / 1024, "base_mib": base / 1024,
                  "err": err.getvalue().strip()[:110]}}))
"""


def child(argv: list[str]) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD.format(root=str(ROOT), argv=argv)], capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def dense_file(path: Path, mib: float) -> tuple[Path, int]:
    """A 3-D, 24-time file whose float64 U and V take ``mib`` MiB; returns it and that byte count."""
    import netCDF4

    nt, nz = 24, 10
    n = int(np.sqrt(mib * 2**20 / (2 * 8 * nt * nz)))
    rng = np.random.default_rng(0)
    with netCDF4.Dataset(path, "w") as d:
        for name, size in (("time", nt), ("depth", nz), ("lat", n), ("lon", n)):
            d.createDimension(name, size)
        t = d.createVariable("time", "f8", ("time",))
        t.units = "hours since 2020-01-01"
        t[:] = np.arange(nt)
        z = d.createVariable("depth", "f8", ("depth",))
        z.units, z.positive = "m", "down"
        z[:] = np.arange(nz) * 10.0
        d.createVariable("lat", "f8", ("lat",))[:] = np.linspace(20, 30, n)
        d.createVariable("lon", "f8", ("lon",))[:] = np.linspace(-90, -80, n)
        for name in ("u", "v"):
            var = d.createVariable(name, "f4", ("time", "depth", "lat", "lon"))
            var.units = "m/s"
            var[:] = rng.normal(0, 0.3, (nt, nz, n, n)).astype("f4")
    return path, 2 * 8 * nt * nz * n * n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mib", type=float, default=150.0, help="float64 U+V of the synthetic file (MiB)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sparse = sparse_file(tmp / "sparse.nc")
        rows = [
            ("currents: sparse 18.6 GiB file", ["currents", str(sparse)]),
            ("plan --field --grid-km 0.01", ["plan", "--field", str(HATTERAS), "--start", "34.5,-75.1", "--goal",
                                             "35.3,-74.5", "--start-time", "2019-03-07T15:00:00Z", "--no-write",
                                             "--grid-km", "0.01"]),
            ("currents: Cape Hatteras (read)", ["currents", str(HATTERAS)]),
            ("currents: GoM 3-D (read)", ["currents", str(GOM3D)]),
        ]
        print(f"file {sparse.name}: {sparse.stat().st_size / 1024:.0f} kB on disk")
        for label, argv in rows:
            r = child(argv)
            print(f"{label:34s} exit {r['rc']}  {r['s']:6.2f} s  peak {r['peak_mib']:7.1f} MiB "
                  f"(interpreter {r['base_mib']:.0f})  {r['err']}")
        dense, uv = dense_file(tmp / "dense.nc", args.mib)
        t = time.perf_counter()
        r = child(["currents", str(dense)])
        print(f"synthetic 3-D file, U+V {uv / 2**20:.0f} MiB as float64: exit {r['rc']}, "
              f"{time.perf_counter() - t:.1f} s, "
              f"peak {r['peak_mib']:.0f} MiB, {(r['peak_mib'] - r['base_mib']) * 2**20 / uv:.2f} x U+V above the "
              f"interpreter (MAX_FIELD_BYTES assumes about 5)")


if __name__ == "__main__":
    main()
