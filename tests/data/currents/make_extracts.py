"""Cut the large CMEMS files down to the window the tests need (run once, by hand).

Why: the full files are 4 MB and 3 MB; a crop keeps every trap they hold
(standard names, NaN land, the 1-D lat/lon, the time axis) at a fraction of
the size. The crop copies the stored values, dtypes and attributes unchanged
(raw, no decoding), so a test that reads an extract reads what the product wrote.

    python tests/data/currents/make_extracts.py SRC_FOLDER
"""

from __future__ import annotations

import sys
from pathlib import Path

import netCDF4
import numpy as np

CROPS = [
    # (file, extract's suffix, (lat_min, lat_max, lon_min, lon_max)) -- the Gulf Stream off Cape Hatteras and
    # the Mid-Atlantic Bight; the western North Atlantic; the Agulhas Current (southern latitudes)
    ("cmems_glo12_anfc_P1D_20240101_natl_surface.nc", "_extract", (33.0, 42.0, -77.0, -66.0)),
    ("cmems_glo12_anfc_2024-01_coarsened1deg_5day_global.nc", "_extract", (20.0, 50.0, -85.0, -40.0)),
    ("cmems_glo12_anfc_2024-01_coarsened1deg_5day_global.nc", "_agulhas_extract", (-45.0, -28.0, 10.0, 40.0)),
]


def crop(src: Path, dst: Path, box) -> None:
    lat0, lat1, lon0, lon1 = box
    with netCDF4.Dataset(src) as a, netCDF4.Dataset(dst, "w", format=a.file_format) as b:
        a.set_auto_maskandscale(False)
        lat = a["latitude"][:]
        lon = a["longitude"][:]
        keep = {"latitude": np.flatnonzero((lat >= lat0) & (lat <= lat1)),
                "longitude": np.flatnonzero((lon >= lon0) & (lon <= lon1))}
        b.setncatts({k: a.getncattr(k) for k in a.ncattrs()})
        b.setncattr("simstack_extract", f"cropped to lat {lat0}..{lat1}, lon {lon0}..{lon1} from {src.name}")
        for name, dim in a.dimensions.items():
            b.createDimension(name, len(keep[name]) if name in keep else len(dim))
        for name, var in a.variables.items():
            fill = var.getncattr("_FillValue") if "_FillValue" in var.ncattrs() else None
            out = b.createVariable(name, var.dtype, var.dimensions, fill_value=fill, zlib=True, complevel=4)
            out.set_auto_maskandscale(False)
            out.setncatts({k: var.getncattr(k) for k in var.ncattrs() if k != "_FillValue"})
            data = var[...]
            for ax, d in enumerate(var.dimensions):
                if d in keep:
                    data = np.take(data, keep[d], axis=ax)
            out[...] = data


if __name__ == "__main__":
    src_dir = Path(sys.argv[1])
    here = Path(__file__).parent
    for name, suffix, box in CROPS:
        crop(src_dir / name, here / name.replace(".nc", f"{suffix}.nc"), box)
