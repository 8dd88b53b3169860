#!/usr/bin/env python3
"""Open a GeoJSON with fiona (GDAL's OGR) and print the CRS it detects and the bounds.

    python3 tests/gis/read_geojson.py FILE.geojson

Exit 0 when GDAL reads it and it has at least one feature, 1 otherwise.
"""

import sys


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        import fiona
    except ImportError as err:
        print(f"read_geojson: {err} (pip install -r tests/gis/requirements.txt)", file=sys.stderr)
        return 2
    try:
        with fiona.open(argv[1]) as src:
            n = len(src)
            crs = src.crs
            auth = crs.to_authority() if crs else None
            geoms = sorted({f.geometry.type for f in src if f.geometry is not None})
            print(f"driver: {src.driver}")
            print(f"crs: {auth[0] + ':' + auth[1] if auth else (crs.to_wkt() if crs else None)}")
            print(f"features: {n} ({', '.join(geoms)})")
            if n:
                print("bounds (minx, miny, maxx, maxy): " + ", ".join(repr(v) for v in src.bounds))
    except Exception as err:
        print(f"read_geojson: GDAL cannot read {argv[1]}: {err}", file=sys.stderr)
        return 1
    if n == 0:
        print(f"read_geojson: {argv[1]} has no features", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
