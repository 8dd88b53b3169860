#!/usr/bin/env python3
"""Regenerate every fixture in tests/data/gis/ from the real LiDAR DEM.

    python3 -m pip install -r tests/gis/requirements.txt
    python3 tests/data/gis/make_fixtures.py [SOURCE_DEM]

SOURCE_DEM defaults to $ROVER_PLANNER_REAL_DEM or /work/shared/data/real/lidar_dem.tif
(see /work/shared/data/real/SOURCE.md). All output is written next to this script and is
deterministic: running it twice gives byte-identical files (checked at the end).
"""

import hashlib
import json
import logging
import math
import os
import sys

import numpy as np
import pyproj
import rasterio
import tifffile
from rasterio.crs import CRS
from rasterio.transform import from_origin
from rasterio.windows import Window

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = (
    sys.argv[1]
    if len(sys.argv) > 1
    else os.environ.get("ROVER_PLANNER_REAL_DEM", "/work/shared/data/real/lidar_dem.tif")
)
NODATA = -9999.0
# tifffile cannot cast the source nodata text to float32 and logs it; the raw tag is dumped.
logging.getLogger("tifffile").setLevel(logging.ERROR)


def out(name):
    return os.path.join(HERE, name)


def write_json(name, obj):
    with open(out(name), "w") as f:
        json.dump(obj, f, indent=2)
        f.write("\n")


def write_tif(name, array, profile, **overrides):
    p = dict(profile)
    p.update(overrides)
    p["width"] = array.shape[1]
    p["height"] = array.shape[0]
    p["count"] = 1
    p["dtype"] = array.dtype.name
    path = out(name)
    if os.path.exists(path):
        os.remove(path)
    with rasterio.open(path, "w", **p) as dst:
        dst.write(array, 1)


def base_profile(src_profile):
    """The source's profile without its layout keys (each variant sets its own)."""
    p = dict(src_profile)
    for k in ("blockxsize", "blockysize", "tiled", "compress", "predictor", "interleave"):
        p.pop(k, None)
    p["driver"] = "GTiff"
    return p


# --------------------------------------------------------------------------- window
def make_window():
    win = Window(col_off=120, row_off=100, width=64, height=64)
    with rasterio.open(SOURCE) as src:
        assert src.crs.to_epsg() == 26915, src.crs
        z = src.read(1, window=win)  # north row first
        transform = src.window_transform(win)
        profile = src.profile
    assert z.shape == (64, 64) and z.dtype == np.float32
    # Centre of the south-west cell: row 63 (last, southmost), col 0.
    x0, y0 = transform * (0.5, 63.5)
    (z[::-1, :].astype("<f4")).tofile(out("window.f32"))  # row 0 = south
    write_json(
        "window.json",
        {"rows": 64, "cols": 64, "cell_size": 1.0, "x0": x0, "y0": y0, "crs": "EPSG:26915"},
    )

    p = base_profile(profile)
    p["transform"] = transform
    p["crs"] = CRS.from_epsg(26915)
    src_nodata = profile["nodata"]  # the source's declared nodata; none of its cells hold it
    z10 = np.round(z.astype(np.float64) * 10.0).astype(np.int16)
    assert np.all(np.abs(z10.astype(np.float64) / 10.0 - z) <= 0.05 + 1e-4)

    write_tif("v_deflate_pred3_tiled.tif", z, p, nodata=src_nodata,
              compress="deflate", predictor=3, tiled=True, blockxsize=32, blockysize=32)
    write_tif("v_lzw_pred2_int16.tif", z10, p, nodata=None,
              compress="lzw", predictor=2, tiled=False)
    write_tif("v_zstd_pred3_strip.tif", z, p, nodata=src_nodata,
              compress="zstd", predictor=3, tiled=False, blockysize=8)
    write_tif("v_zstd_pred2_tiled_int16.tif", z10, p, nodata=None,
              compress="zstd", predictor=2, tiled=True, blockxsize=32, blockysize=32)
    write_tif("v_packbits_strip.tif", z, p, nodata=src_nodata,
              compress="packbits", tiled=False)
    write_tif("v_bigtiff_deflate.tif", z, p, nodata=src_nodata,
              compress="deflate", tiled=False, BIGTIFF="YES")
    write_tif("v_cog.tif", z, p, driver="COG", nodata=src_nodata,
              compress="deflate", predictor=3, blocksize=32, overviews="AUTO",
              overview_resampling="average")
    write_tif("v_float64_deflate_pred3.tif", z.astype(np.float64), p, nodata=src_nodata,
              compress="deflate", predictor=3, tiled=False)
    zn = z.copy()
    zn[:4, :4] = NODATA  # file's top-left = north-west corner
    write_tif("v_nodata_minus9999.tif", zn, p, nodata=NODATA, compress="deflate", tiled=False)
    write_tif("v_all_nodata.tif", np.full((16, 16), NODATA, np.float32), p, nodata=NODATA,
              compress="deflate", tiled=False)
    return transform


# --------------------------------------------------------------------------- plane
PLANE_N = 240
PLANE_RES = 1.0 / 3600.0
PLANE_LON0 = 10.0
PLANE_LAT_TOP = 60.0 + PLANE_N / 3600.0
PLANE_SLOPE_DEG = 10.0
PLANE_AZ_DEG = 30.0


def make_plane():
    centre_lon = PLANE_LON0 + (PLANE_N / 2) * PLANE_RES
    centre_lat = PLANE_LAT_TOP - (PLANE_N / 2) * PLANE_RES
    aeqd = f"+proj=aeqd +lat_0={centre_lat!r} +lon_0={centre_lon!r} +ellps=WGS84"
    to_local = pyproj.Transformer.from_crs("EPSG:4326", aeqd, always_xy=True)
    idx = (np.arange(PLANE_N, dtype=np.float64) + 0.5) * PLANE_RES
    lon = PLANE_LON0 + idx[None, :].repeat(PLANE_N, 0)
    lat = PLANE_LAT_TOP - idx[:, None].repeat(PLANE_N, 1)
    e, n = to_local.transform(lon, lat)
    t = math.tan(math.radians(PLANE_SLOPE_DEG))
    a = math.radians(PLANE_AZ_DEG)
    z = (500.0 + t * (e * math.sin(a) + n * math.cos(a))).astype(np.float32)
    profile = {
        "driver": "GTiff", "dtype": "float32", "count": 1, "width": PLANE_N,
        "height": PLANE_N, "crs": CRS.from_epsg(4326), "nodata": None,
        "transform": from_origin(PLANE_LON0, PLANE_LAT_TOP, PLANE_RES, PLANE_RES),
        "compress": "deflate",
    }
    write_tif("plane10_4326.tif", z, profile)
    write_json("plane10_4326.json", {
        "slope_deg": PLANE_SLOPE_DEG,
        "uphill_azimuth_deg": PLANE_AZ_DEG,
        "centre_lon": centre_lon,
        "centre_lat": centre_lat,
        "rows": PLANE_N, "cols": PLANE_N, "pixel_deg": PLANE_RES,
        "west_lon": PLANE_LON0, "north_lat": PLANE_LAT_TOP,
        "south_lat": 60.0, "east_lon": PLANE_LON0 + PLANE_N * PLANE_RES,
        "local_projection": aeqd,
        "formula": "z = 500 + tan(10 deg) * (e*sin(30 deg) + n*cos(30 deg)), (e, n) = "
                   "aeqd metres of each pixel centre (pyproj, always_xy lon/lat -> e/n), "
                   "float32, no nodata",
        "z_min": float(z.min()), "z_max": float(z.max()),
    })


# --------------------------------------------------------------------------- mars
MARS_N = 100
MARS_RES = 20.0
MARS_X0 = 1_000_000.0
MARS_Y_TOP = 200_000.0
MARS_CRS_CODE = "IAU_2015:49910"
MARS_PROJ = "+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +x_0=0 +y_0=0 +R=3396190 +units=m +no_defs"


def mars_crs():
    try:
        return CRS.from_user_input(MARS_CRS_CODE), MARS_CRS_CODE
    except Exception as err:  # older PROJ without IAU codes
        print(f"rasterio refused {MARS_CRS_CODE}: {err}; using the PROJ string", file=sys.stderr)
        return CRS.from_string(MARS_PROJ), MARS_PROJ


def make_mars():
    crs, used = mars_crs()
    xc = MARS_X0 + MARS_N * MARS_RES / 2
    yc = MARS_Y_TOP - MARS_N * MARS_RES / 2
    idx = (np.arange(MARS_N, dtype=np.float64) + 0.5) * MARS_RES
    x = MARS_X0 + idx[None, :]
    y = MARS_Y_TOP - idx[:, None]
    z64 = -2000.0 + 0.0005 * ((x - xc) ** 2 + (y - yc) ** 2) / 20.0
    z = z64.astype(np.float32)
    # Steepest cell-centre gradient: |dz/dr| = 0.0005 * 2 r / 20.
    rmax = math.hypot(MARS_N * MARS_RES / 2, MARS_N * MARS_RES / 2)
    max_slope = math.degrees(math.atan(0.0005 * 2 * rmax / 20.0))
    gy, gx = np.gradient(z64, MARS_RES)
    max_slope_fd = math.degrees(math.atan(float(np.max(np.hypot(gx, gy)))))
    assert max_slope < 15 and max_slope_fd < 15, (max_slope, max_slope_fd)
    profile = {
        "driver": "GTiff", "dtype": "float32", "count": 1, "width": MARS_N,
        "height": MARS_N, "crs": crs, "nodata": None, "compress": "deflate",
        "transform": from_origin(MARS_X0, MARS_Y_TOP, MARS_RES, MARS_RES),
    }
    write_tif("mars_eqc.tif", z, profile)
    return used, max_slope, xc, yc


# --------------------------------------------------------------------------- geokeys
def geokeys_dump(name):
    path = out(name)
    lines = [f"# {name}: what GDAL {rasterio.__gdal_version__} (rasterio {rasterio.__version__}) "
             f"wrote, read back by rasterio and tifffile {tifffile.__version__}"]
    with rasterio.open(path) as src:
        lines.append(f"rasterio crs.to_wkt(): {src.crs.to_wkt()}")
        try:
            proj4 = src.crs.to_proj4()
        except Exception as err:
            proj4 = f"(none: {err})"
        lines.append(f"rasterio crs.to_proj4(): {proj4}")
        lines.append(f"rasterio crs.to_epsg(): {src.crs.to_epsg()}")
        lines.append(f"rasterio crs.to_authority(): {src.crs.to_authority()}")
        lines.append(f"rasterio transform: {tuple(src.transform)[:6]}")
        lines.append(f"rasterio tags(): {src.tags()}")
    with tifffile.TiffFile(path) as tif:
        tags = tif.pages[0].tags
        names = {33550: "ModelPixelScaleTag", 33922: "ModelTiepointTag",
                 34264: "ModelTransformationTag", 34735: "GeoKeyDirectoryTag",
                 34736: "GeoDoubleParamsTag", 34737: "GeoAsciiParamsTag",
                 42112: "GDAL_METADATA", 42113: "GDAL_NODATA"}
        for code, label in names.items():
            tag = tags.get(code)
            if tag is None:
                lines.append(f"tag {code} {label}: (absent)")
                continue
            v = tag.value
            if isinstance(v, (tuple, list, np.ndarray)):
                v = [x.item() if hasattr(x, "item") else x for x in v]
            lines.append(f"tag {code} {label}: {v!r}")
        gkd = tags.get(34735)
        if gkd is not None:
            d = list(gkd.value)
            dbl = list(tags[34736].value) if 34736 in tags else []
            asc = tags[34737].value if 34737 in tags else ""
            lines.append(f"GeoKeyDirectory header: version {d[0]}, revision {d[1]}.{d[2]}, "
                         f"{d[3]} keys")
            keynames = {k.value: k.name for k in tifffile.TIFF.GEO_KEYS} \
                if hasattr(tifffile.TIFF.GEO_KEYS, "__iter__") else {}
            for i in range(d[3]):
                key, loc, count, off = d[4 + 4 * i: 8 + 4 * i]
                if loc == 0:
                    val = off
                elif loc == 34736:
                    val = dbl[off: off + count]
                elif loc == 34737:
                    val = asc[off: off + count]
                else:
                    val = f"(location {loc}, count {count}, offset {off})"
                lines.append(f"  key {key} {keynames.get(key, '?')}: loc={loc} count={count} "
                             f"value={val!r}")
    with open(out(name.replace(".tif", ".geokeys.txt")), "w") as f:
        f.write("\n".join(lines) + "\n")


# --------------------------------------------------------------------------- reference points
def make_reference_points(mars_used):
    ref = {"generator": f"pyproj {pyproj.__version__} (PROJ {pyproj.proj_version_str}), "
                        "tests/data/gis/make_fixtures.py"}
    with rasterio.open(SOURCE) as src:
        t, h, w = src.transform, src.height, src.width
    # Cell centres (col + 0.5, row + 0.5) plus the geometric centre of the extent.
    picks = [(0.5, 0.5), (w - 0.5, 0.5), (0.5, h - 0.5), (w - 0.5, h - 0.5), (w / 2, h / 2),
             (120.5, 163.5), (183.5, 100.5), (50.5, 300.5), (333.5, 77.5), (199.5, 20.5),
             (10.5, 210.5), (390.5, 390.5)]
    tr = pyproj.Transformer.from_crs("EPSG:26915", "EPSG:4326", always_xy=True)
    pts = []
    for c, r in picks:
        x, y = t * (c, r)
        lon, lat = tr.transform(x, y)
        pts.append({"x": x, "y": y, "lon": lon, "lat": lat})
    ref["utm15n"] = {
        "from": "EPSG:26915", "to": "EPSG:4326",
        "how": 'pyproj.Transformer.from_crs("EPSG:26915", "EPSG:4326", always_xy=True)',
        "note": "the first four are the corner cell centres of lidar_dem.tif (NW, NE, SW, SE), "
                "the fifth the centre of its extent, the sixth window.json's x0/y0",
        "points": pts,
    }

    mars_geog = "IAU_2015:49900"
    try:
        trm = pyproj.Transformer.from_crs(MARS_CRS_CODE, mars_geog, always_xy=True)
        how = f'pyproj.Transformer.from_crs("{MARS_CRS_CODE}", "{mars_geog}", always_xy=True)'
    except pyproj.exceptions.CRSError:
        trm = pyproj.Transformer.from_pipeline(
            "+proj=pipeline +step +inv +proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +R=3396190 "
            "+step +proj=unitconvert +xy_in=rad +xy_out=deg")
        how = "PROJ pipeline (pyproj lacks IAU codes): inverse eqc R=3396190"
    mpts = []
    for c, r in [(0.5, 0.5), (99.5, 0.5), (0.5, 99.5), (99.5, 99.5), (50, 50), (25.5, 70.5)]:
        x = MARS_X0 + c * MARS_RES
        y = MARS_Y_TOP - r * MARS_RES
        lon, lat = trm.transform(x, y)
        mpts.append({"x": x, "y": y, "lon": lon, "lat": lat})
    ref["mars_eqc"] = {"from": mars_used, "to": mars_geog, "how": how,
                       "note": "mars_eqc.tif corner cell centres (NW, NE, SW, SE), extent "
                               "centre, one interior cell centre; planetocentric degrees",
                       "points": mpts}

    geod = pyproj.Geod(ellps="WGS84")
    lonlat = [(10.01, 60.02), (10.01, 60.038), (10.046, 60.038), (10.06, 60.005),
              (10.0333, 60.0333), (10.002, 60.064)]
    segs = []
    for (lo1, la1), (lo2, la2) in zip(lonlat, lonlat[1:]):
        az12, az21, dist = geod.inv(lo1, la1, lo2, la2)
        segs.append({"from": [lo1, la1], "to": [lo2, la2], "distance_m": dist,
                     "azimuth12_deg": az12, "azimuth21_deg": az21})
    ref["plane10"] = {
        "how": 'pyproj.Geod(ellps="WGS84").inv(lon1, lat1, lon2, lat2), consecutive points',
        "note": "points inside plane10_4326.tif; segment 0 is ~2 km N-S, segment 1 ~2 km E-W",
        "points": [list(p) for p in lonlat],
        "segments": segs,
        "total_m": sum(s["distance_m"] for s in segs),
    }
    write_json("reference_points.json", ref)


# --------------------------------------------------------------------------- main
OUTPUTS = [
    "window.f32", "window.json", "v_deflate_pred3_tiled.tif", "v_lzw_pred2_int16.tif",
    "v_zstd_pred3_strip.tif", "v_zstd_pred2_tiled_int16.tif", "v_packbits_strip.tif",
    "v_bigtiff_deflate.tif", "v_cog.tif", "v_float64_deflate_pred3.tif",
    "v_nodata_minus9999.tif", "v_all_nodata.tif", "plane10_4326.tif", "plane10_4326.json",
    "mars_eqc.tif", "mars_eqc.geokeys.txt", "plane10_4326.geokeys.txt",
    "v_deflate_pred3_tiled.geokeys.txt", "reference_points.json",
]


def generate():
    make_window()
    make_plane()
    used, _, _, _ = make_mars()
    for name in ("mars_eqc.tif", "plane10_4326.tif", "v_deflate_pred3_tiled.tif"):
        geokeys_dump(name)
    make_reference_points(used)


def digests():
    d = {}
    for name in OUTPUTS:
        with open(out(name), "rb") as f:
            d[name] = hashlib.sha256(f.read()).hexdigest()
    return d


def main():
    generate()
    first = digests()
    generate()
    second = digests()
    changed = [n for n in OUTPUTS if first[n] != second[n]]
    if changed:
        sys.exit(f"not deterministic: {changed}")
    with rasterio.open(out("v_cog.tif")) as src:
        if not src.overviews(1):
            sys.exit("v_cog.tif has no overview")
    total = sum(os.path.getsize(out(n)) for n in OUTPUTS)
    print(f"wrote {len(OUTPUTS)} files, {total} bytes, deterministic")


if __name__ == "__main__":
    main()
