#!/usr/bin/env python3
"""Draws energy isochrones from a running `ecoroute serve` as one SVG (no dependencies).

usage: isochrone_svg.py BASE_URL OUT.svg BUDGET_WH NAME=LON,LAT [NAME=LON,LAT ...]

Each origin gets one POST /v1/isochrones (Volt, typical driver, departure SOC 0.9, one
energy budget); its polygon(s) are drawn in their own colour over the reached road edges,
in an equirectangular projection around the drawing's centre, with a legend giving each
area and edge count from the answer's properties. Used for docs/ev.md's Andorra figure.
"""
import json
import math
import sys
import urllib.request

COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd"]


def isochrone(base, origin, budget_wh):
    body = json.dumps({
        "origin": origin, "vehicle": "volt-2013", "driver": "typical",
        "departure_soc": 0.9, "budgets_wh": [budget_wh], "include_edges": True,
    }).encode()
    req = urllib.request.Request(base.rstrip("/") + "/v1/isochrones", data=body,
                                 headers={"content-type": "application/json"})
    with urllib.request.urlopen(req, timeout=120) as r:
        return json.load(r)


def rings(geometry):
    if geometry["type"] == "Polygon":
        return geometry["coordinates"]
    if geometry["type"] == "MultiPolygon":
        return [ring for poly in geometry["coordinates"] for ring in poly]
    return []


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    base, out, budget = sys.argv[1], sys.argv[2], float(sys.argv[3])
    origins = []
    for arg in sys.argv[4:]:
        name, _, lonlat = arg.partition("=")
        lon, lat = (float(x) for x in lonlat.split(","))
        origins.append((name, [lon, lat]))
    answers = [(name, o, isochrone(base, o, budget)) for name, o in origins]
    points = [p for _, _, a in answers for f in a["features"]
              for ring in rings(f["geometry"]) for p in ring]
    points += [o for _, o, _ in answers]
    lon0 = (min(p[0] for p in points) + max(p[0] for p in points)) / 2
    lat0 = (min(p[1] for p in points) + max(p[1] for p in points)) / 2
    k = math.cos(math.radians(lat0))
    xs = [(p[0] - lon0) * k for p in points]
    ys = [p[1] - lat0 for p in points]
    width, pad = 900.0, 20.0
    span = max(max(xs) - min(xs), max(ys) - min(ys)) or 1.0
    scale = (width - 2 * pad) / span
    height = (max(ys) - min(ys)) * scale + 2 * pad + 60

    def xy(p):
        return ((p[0] - lon0) * k - min(xs)) * scale + pad, (max(ys) - (p[1] - lat0)) * scale + pad

    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
             f'viewBox="0 0 {width:.0f} {height:.0f}" font-family="sans-serif" font-size="13">',
             '<rect width="100%" height="100%" fill="white"/>']
    legend = []
    for i, (name, origin, answer) in enumerate(answers):
        colour = COLOURS[i % len(COLOURS)]
        for f in answer["features"]:
            g = f["geometry"]
            if f["properties"].get("kind") == "edge" and g["type"] == "LineString":
                d = " ".join(f"{x:.1f},{y:.1f}" for x, y in map(xy, g["coordinates"]))
                parts.append(f'<polyline points="{d}" fill="none" stroke="{colour}" '
                             'stroke-opacity="0.35" stroke-width="0.8"/>')
        for f in answer["features"]:
            if f["properties"].get("kind") != "area":
                continue
            for ring in rings(f["geometry"]):
                d = " ".join(f"{x:.1f},{y:.1f}" for x, y in map(xy, ring))
                parts.append(f'<polygon points="{d}" fill="{colour}" fill-opacity="0.15" '
                             f'stroke="{colour}" stroke-width="1.5"/>')
            props = f["properties"]
            legend.append((colour, f"{name}: {props['area_km2']:.1f} km², "
                                   f"{props['reachable_edges']} edges within {budget:.0f} Wh"))
        ox, oy = xy(origin)
        parts.append(f'<circle cx="{ox:.1f}" cy="{oy:.1f}" r="5" fill="{colour}" stroke="black"/>')
    for j, (colour, text) in enumerate(legend):
        y = height - 45 + 20 * j
        parts.append(f'<rect x="{pad}" y="{y - 10}" width="14" height="14" fill="{colour}"/>')
        parts.append(f'<text x="{pad + 20}" y="{y + 2}">{text}</text>')
    parts.append("</svg>")
    with open(out, "w") as fh:
        fh.write("\n".join(parts) + "\n")
    for _, text in legend:
        print(text)


if __name__ == "__main__":
    main()
