#!/usr/bin/env python3
"""Open a GeoJSON (or GPX, KML: any vector file GDAL's OGR reads) with fiona and print
the CRS it detects and the bounds.

    python3 tests/gis/read_geojson.py FILE.geojson [LAYER]

LAYER picks a layer of a multi-layer file (GPX: waypoints, tracks, track_points, ...).

Exit 0 when GDAL reads it and it has at least one feature, 1 otherwise.
"""

import sys


def main(argv):
    if len(argv) not in (2, 3):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        import fiona
    except ImportError as err:
        print(f"read_geojson: {err} (pip install -r tests/gis/requirements.txt)", file=sys.stderr)
        return 2
    # GDAL's read-only KML driver is built into fiona's wheel but not on its list.
    fiona.drvsupport.supported_drivers.setdefault("KML", "r")
    try:
        layer = argv[2] if len(argv) == 3 else None
        with fiona.open(argv[1], layer=layer) as src:
            try:
                n = len(src)
            except Exception:
                # Some drivers (GPX) cannot count without reading.
                n = sum(1 for _ in src)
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
