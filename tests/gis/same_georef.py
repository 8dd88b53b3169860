#!/usr/bin/env python3
"""Check that two rasters share their georeferencing (GDAL via rasterio).

    python3 tests/gis/same_georef.py OURS.tif SOURCE.tif

Exit 0 when the CRS is equal, the affine transforms agree to 1e-9 relative and the
shapes (rows x cols) are the same; exit 1 with a message on stderr otherwise; exit 2
on bad usage or an unreadable file.
"""

import sys


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        import rasterio
        from pyproj import CRS as PyCRS
    except ImportError as err:
        print(f"same_georef: {err} (pip install -r tests/gis/requirements.txt)", file=sys.stderr)
        return 2
    ours, source = argv[1], argv[2]
    try:
        with rasterio.open(ours) as a, rasterio.open(source) as b:
            ca, cb = a.crs, b.crs
            ta, tb = a.transform, b.transform
            sa, sb = (a.height, a.width), (b.height, b.width)
            na, nb = a.count, b.count
    except Exception as err:
        print(f"same_georef: cannot open: {err}", file=sys.stderr)
        return 2

    problems = []
    if ca is None or cb is None:
        if not (ca is None and cb is None):
            problems.append(f"CRS: {ours} has {ca and ca.to_string()!r}, "
                            f"{source} has {cb and cb.to_string()!r}")
        how = "both have no CRS"
    elif ca == cb:
        how = "rasterio CRS =="
    elif ca.to_epsg() is not None and ca.to_epsg() == cb.to_epsg():
        how = f"same EPSG code {ca.to_epsg()}"
    elif PyCRS.from_wkt(ca.to_wkt()).equals(PyCRS.from_wkt(cb.to_wkt()), ignore_axis_order=True):
        how = "pyproj CRS.equals(ignore_axis_order=True)"
    else:
        how = None
        problems.append(f"CRS differs:\n  {ours}: {ca.to_wkt()}\n  {source}: {cb.to_wkt()}")

    coeffs_a, coeffs_b = tuple(ta)[:6], tuple(tb)[:6]
    scale = max(abs(tb.a), abs(tb.b), abs(tb.d), abs(tb.e), 1e-300)
    worst = 0.0
    for name, x, y in zip("abcdef", coeffs_a, coeffs_b):
        # Relative to the coefficient itself, or to the pixel size for the zero terms.
        rel = abs(x - y) / max(abs(x), abs(y), scale)
        worst = max(worst, rel)
        if rel > 1e-9:
            problems.append(f"transform.{name}: {x!r} vs {y!r} (relative difference {rel:.3g})")

    if sa != sb:
        problems.append(f"shape (rows, cols): {sa} vs {sb}")

    if problems:
        print(f"same_georef: {ours} vs {source}: FAIL", file=sys.stderr)
        for p in problems:
            print("  " + p, file=sys.stderr)
        return 1
    print(f"same_georef: OK: CRS ({how}), transform (max relative difference {worst:.3g}), "
          f"shape {sa[0]}x{sa[1]} (bands {na} / {nb})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
