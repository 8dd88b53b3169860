#!/usr/bin/env python3
"""Check a GeoJSON LineString's lon/lat against pyproj's transform of terrain x/y.

    python3 tests/gis/geojson_lonlat.py RESULT.geojson CRS XY.json [--tol DEG]

RESULT.geojson: a FeatureCollection (or a single Feature) whose first feature is a
LineString in lon/lat (what the service returns). CRS: the terrain's CRS, anything pyproj
accepts (EPSG:26915, IAU_2015:49910, a WKT or PROJ string). XY.json: the same points as
terrain x/y, a JSON list of [x, y] (or an object with a "points" list). Each x/y goes
through pyproj.Transformer.from_crs(CRS, "EPSG:4326", always_xy=True) and must match the
LineString's vertex to --tol degrees (default 1e-7) in both lon and lat. For a non-Earth
CRS pass --geographic with its geographic CRS (e.g. IAU_2015:49900).

Exit 0 on success (prints the max difference), 1 on a mismatch, 2 on bad input.
"""

import argparse
import json
import sys


def fail(msg, code=1):
    print(f"geojson_lonlat: {msg}", file=sys.stderr)
    return code


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("geojson")
    ap.add_argument("crs")
    ap.add_argument("xy")
    ap.add_argument("--tol", type=float, default=1e-7, help="degrees (default 1e-7)")
    ap.add_argument("--geographic", default="EPSG:4326",
                    help="target lon/lat CRS (default EPSG:4326)")
    args = ap.parse_args()
    try:
        import pyproj
    except ImportError as err:
        return fail(f"{err} (pip install -r tests/gis/requirements.txt)", 2)

    try:
        with open(args.geojson) as f:
            gj = json.load(f)
        with open(args.xy) as f:
            xy = json.load(f)
    except (OSError, ValueError) as err:
        return fail(f"cannot read input: {err}", 2)
    if isinstance(xy, dict):
        xy = xy.get("points")
    if not isinstance(xy, list) or not all(isinstance(p, (list, tuple)) and len(p) >= 2 for p in xy):
        return fail(f"{args.xy}: expected a list of [x, y]", 2)

    if gj.get("type") == "FeatureCollection":
        feats = gj.get("features") or []
        if not feats:
            return fail(f"{args.geojson}: FeatureCollection has no features")
        feat = feats[0]
    elif gj.get("type") == "Feature":
        feat = gj
    else:
        return fail(f"{args.geojson}: not a FeatureCollection or Feature (type {gj.get('type')!r})")
    geom = feat.get("geometry") or {}
    if geom.get("type") != "LineString":
        return fail(f"first feature's geometry is {geom.get('type')!r}, not LineString")
    coords = geom.get("coordinates") or []
    if len(coords) != len(xy):
        return fail(f"{len(coords)} coordinates in the LineString but {len(xy)} points in {args.xy}")

    try:
        tr = pyproj.Transformer.from_crs(args.crs, args.geographic, always_xy=True)
    except pyproj.exceptions.CRSError as err:
        return fail(f"pyproj cannot use CRS {args.crs!r}: {err}", 2)

    worst, worst_i, bad = 0.0, None, []
    for i, (c, p) in enumerate(zip(coords, xy)):
        lon, lat = tr.transform(float(p[0]), float(p[1]))
        d = max(abs(c[0] - lon), abs(c[1] - lat))
        if d > worst:
            worst, worst_i = d, i
        if not d <= args.tol:  # also catches NaN
            bad.append(f"  vertex {i}: geojson ({c[0]!r}, {c[1]!r}) vs pyproj ({lon!r}, {lat!r}) "
                       f"from x/y ({p[0]!r}, {p[1]!r}): {d:.3g} deg")
    where = f" at vertex {worst_i}" if worst_i is not None else ""
    if bad:
        print(f"geojson_lonlat: FAIL: {len(bad)} of {len(coords)} vertices off by more than "
              f"{args.tol:g} deg; max difference {worst:.3g} deg{where}", file=sys.stderr)
        for line in bad[:20]:
            print(line, file=sys.stderr)
        return 1
    print(f"geojson_lonlat: OK: {len(coords)} vertices, max difference {worst:.3g} deg{where} "
          f"(pyproj {pyproj.__version__}, {args.crs} -> {args.geographic})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
