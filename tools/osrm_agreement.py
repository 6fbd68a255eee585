#!/usr/bin/env python3
"""Turn-by-turn agreement with OSRM on the same origin-destination pairs.

Asks two OSRM-style servers for `steps=true` routes (ecoroute with `objective=time`, so that
both rank fastest first) and, where both first routes have the same length within 1 %
(the same road, near enough), compares the step sequences by (maneuver type, modifier,
name). Sequences are aligned with difflib, so one extra step counts once and does not shift
every later one. Prints the share of OSRM's maneuvers that ecoroute gives identically and
the kinds of disagreement with their counts; then the same share over the pairs whose two
routes are the same path (every point of each line within SAME_PATH_M of the other), which
separates guidance from route choice: two routes of equal length can take other streets.
On those same-path pairs it also compares `annotations=nodes` (the OSM node ids along the
line): how many pairs have the identical sequence, and the share of OSRM's node ids that
ecoroute gives in the same order (difflib's matching blocks).

usage: osrm_agreement.py OURS_URL OSRM_URL PAIRS.json [--json OUT.json]
  PAIRS.json: {"pairs": [{"from": [lon, lat], "to": [lon, lat]}, ...]}, e.g.
  fixtures/peers/malta_pairs.json (the 200 pairs of ../shared/peers/sample_points.py).
Reproduce (ecoroute on a malta graph at :8080, osrm-routed MLD at :5005, see
../shared/peers/README.md):
  python3 tools/osrm_agreement.py http://127.0.0.1:8080 http://127.0.0.1:5005 \
      fixtures/peers/malta_pairs.json
"""
import argparse
import collections
import difflib
import json
import math
import sys
import urllib.error
import urllib.request

SAME_LENGTH = 0.01
SAME_PATH_M = 20.0


def fetch(base, a, b, extra):
    url = (f"{base}/route/v1/driving/{a[0]},{a[1]};{b[0]},{b[1]}"
           f"?steps=true&overview=full&geometries=geojson&annotations=nodes{extra}")
    try:
        with urllib.request.urlopen(url, timeout=60) as r:
            return json.load(r)
    except urllib.error.HTTPError as e:
        return json.load(e)


def _xy(p, lat0):
    k = math.cos(math.radians(lat0))
    return (p[0] * 111_320.0 * k, p[1] * 110_540.0)


def _far_from(points, line, lat0):
    """Largest distance (m) from any of `points` to the polyline `line`."""
    segs = [(_xy(a, lat0), _xy(b, lat0)) for a, b in zip(line, line[1:])]
    worst = 0.0
    for p in points:
        x, y = _xy(p, lat0)
        best = math.inf
        for (ax, ay), (bx, by) in segs:
            dx, dy = bx - ax, by - ay
            t = 0.0 if dx == dy == 0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)))
            best = min(best, math.hypot(x - ax - t * dx, y - ay - t * dy))
        worst = max(worst, best)
    return worst


def same_path(ra, rb):
    """Whether two routes' lines lie within SAME_PATH_M of each other all along."""
    a, b = ra["geometry"]["coordinates"], rb["geometry"]["coordinates"]
    if len(a) < 2 or len(b) < 2:
        return False
    lat0 = a[0][1]
    return _far_from(a, b, lat0) <= SAME_PATH_M and _far_from(b, a, lat0) <= SAME_PATH_M


def maneuvers(route):
    out = []
    for leg in route["legs"]:
        for s in leg["steps"]:
            m = s["maneuver"]
            out.append((m["type"], m.get("modifier", ""), s.get("name", "")))
    return out


def kind_of(ours, theirs):
    """One disagreement between aligned steps, named by what differs."""
    if ours[0] != theirs[0]:
        return f"type {theirs[0]} -> {ours[0]}"
    if ours[1] != theirs[1]:
        return f"modifier {theirs[0]}: {theirs[1] or '-'} -> {ours[1] or '-'}"
    return f"name ({theirs[0]})"


def compare(ours, theirs, kinds):
    """Identical maneuvers of `theirs` found in `ours`; disagreements into `kinds`."""
    matcher = difflib.SequenceMatcher(a=theirs, b=ours, autojunk=False)
    same = 0
    for op, i1, i2, j1, j2 in matcher.get_opcodes():
        if op == "equal":
            same += i2 - i1
        elif op == "replace":
            for k in range(max(i2 - i1, j2 - j1)):
                t = theirs[i1 + k] if i1 + k < i2 else None
                o = ours[j1 + k] if j1 + k < j2 else None
                if t and o:
                    kinds[kind_of(o, t)] += 1
                elif t:
                    kinds[f"missing {t[0]}"] += 1
                else:
                    kinds[f"extra {o[0]}"] += 1
        elif op == "delete":
            for t in theirs[i1:i2]:
                kinds[f"missing {t[0]}"] += 1
        elif op == "insert":
            for o in ours[j1:j2]:
                kinds[f"extra {o[0]}"] += 1
    return same


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ours")
    ap.add_argument("osrm")
    ap.add_argument("pairs")
    ap.add_argument("--json", help="write the figures and every compared pair here")
    args = ap.parse_args()
    pairs = json.load(open(args.pairs))["pairs"]
    kinds = collections.Counter()
    path_kinds = collections.Counter()
    compared = same = total = 0
    path_pairs = path_same = path_total = 0
    nodes_identical = nodes_matched = nodes_total = 0
    skipped = collections.Counter()
    detail = []
    for i, p in enumerate(pairs):
        a, b = p["from"], p["to"]
        theirs = fetch(args.osrm, a, b, "")
        ours = fetch(args.ours, a, b, "&objective=time")
        if theirs.get("code") != "Ok" or ours.get("code") != "Ok":
            skipped[f"osrm {theirs.get('code')} / ecoroute {ours.get('code')}"] += 1
            continue
        rt, ro = theirs["routes"][0], ours["routes"][0]
        if abs(ro["distance"] - rt["distance"]) > SAME_LENGTH * rt["distance"]:
            skipped["lengths differ by more than 1 %"] += 1
            continue
        mt, mo = maneuvers(rt), maneuvers(ro)
        pair_kinds = collections.Counter()
        s = compare(mo, mt, pair_kinds)
        kinds.update(pair_kinds)
        compared += 1
        same += s
        total += len(mt)
        on_same_path = same_path(ro, rt)
        if on_same_path:
            path_kinds.update(pair_kinds)
            path_pairs += 1
            path_same += s
            path_total += len(mt)
            nt = [n for leg in rt["legs"] for n in leg.get("annotation", {}).get("nodes", [])]
            no = [n for leg in ro["legs"] for n in leg.get("annotation", {}).get("nodes", [])]
            nodes_identical += nt == no
            blocks = difflib.SequenceMatcher(a=nt, b=no, autojunk=False).get_matching_blocks()
            nodes_matched += sum(b.size for b in blocks)
            nodes_total += len(nt)
        detail.append({"pair": i, "osrm": mt, "ecoroute": mo, "same": s,
                       "same_path": on_same_path})
    share = 100.0 * same / total if total else 0.0
    print(f"pairs: {len(pairs)}, compared (same length within 1 %): {compared}")
    for why, n in skipped.most_common():
        print(f"  not compared: {why}: {n}")
    print(f"OSRM maneuvers: {total}, identical in ecoroute (type, modifier, name): "
          f"{same} ({share:.1f} %)")
    print("disagreements by kind:")
    for kind, n in kinds.most_common():
        print(f"  {n:5d}  {kind}")
    path_share = 100.0 * path_same / path_total if path_total else 0.0
    print(f"of these, the same path (within {SAME_PATH_M:.0f} m all along): {path_pairs} pairs, "
          f"OSRM maneuvers {path_total}, identical {path_same} ({path_share:.1f} %)")
    print("disagreements on the same path, by kind:")
    for kind, n in path_kinds.most_common(25):
        print(f"  {n:5d}  {kind}")
    nodes_share = 100.0 * nodes_matched / nodes_total if nodes_total else 0.0
    print(f"annotations=nodes on the same path: identical sequences {nodes_identical} of "
          f"{path_pairs} pairs; OSRM node ids matched in order {nodes_matched} of {nodes_total} "
          f"({nodes_share:.2f} %)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"compared": compared, "osrm_maneuvers": total, "identical": same,
                       "share_percent": share, "kinds": kinds, "skipped": skipped,
                       "same_path": {"pairs": path_pairs, "osrm_maneuvers": path_total,
                                     "identical": path_same, "share_percent": path_share,
                                     "kinds": path_kinds,
                                     "nodes": {"identical_pairs": nodes_identical,
                                               "matched": nodes_matched,
                                               "osrm_nodes": nodes_total}},
                       "pairs": detail}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
