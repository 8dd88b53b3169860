#!/usr/bin/env python3
"""Write a lon/lat hazard GeoTIFF over a projected terrain, and GDAL's resampling of
it onto the terrain's cells (rasterio.warp.reproject, bilinear).

    python3 tests/gis/hazard_layer.py TERRAIN.tif HAZARD_OUT.tif EXPECTED_OUT.f32

The hazard is EPSG:4326 with non-square pixels of about 2.7 m x 2.2 m, covering the
terrain's bounds with a margin, with value 2 + 0.3 col + 0.2 row + sin(col / 2) per
pixel and a NaN block near its middle. EXPECTED_OUT is float32 little-endian, row 0 =
SOUTH (the terrain's rows flipped), NaN where GDAL gives no value. Exit 0 on success,
2 on bad usage or a missing tool.
"""

import sys


def main(argv):
    if len(argv) != 4:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        import numpy as np
        import rasterio
        from rasterio.transform import from_origin
        from rasterio.warp import Resampling, reproject, transform_bounds
    except ImportError as err:
        print(f"hazard_layer: {err} (pip install -r tests/gis/requirements.txt)", file=sys.stderr)
        return 2
    terrain, hazard_out, expected_out = argv[1:]
    with rasterio.open(terrain) as t:
        t_crs, t_transform, shape = t.crs, t.transform, (t.height, t.width)
        west, south, east, north = transform_bounds(t.crs, "EPSG:4326", *t.bounds)
    dlon, dlat = 0.000035, 0.00002
    margin = 4
    west, north = west - margin * dlon, north + margin * dlat
    cols = int((east - west) / dlon) + 2 * margin
    rows = int((north - south) / dlat) + 2 * margin
    r, c = np.mgrid[0:rows, 0:cols].astype(np.float64)
    values = (2.0 + 0.3 * c + 0.2 * r + np.sin(c / 2.0)).astype(np.float32)
    values[rows // 2 - 2 : rows // 2 + 2, cols // 2 - 3 : cols // 2 + 3] = np.nan
    h_transform = from_origin(west, north, dlon, dlat)
    profile = dict(driver="GTiff", width=cols, height=rows, count=1, dtype="float32",
                   crs="EPSG:4326", transform=h_transform, nodata=float("nan"))
    with rasterio.open(hazard_out, "w", **profile) as dst:
        dst.write(values, 1)
    expected = np.full(shape, np.nan, dtype=np.float32)
    reproject(values, expected, src_transform=h_transform, src_crs="EPSG:4326",
              src_nodata=float("nan"), dst_transform=t_transform, dst_crs=t_crs,
              dst_nodata=float("nan"), resampling=Resampling.bilinear)
    expected[::-1].astype("<f4").tofile(expected_out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
