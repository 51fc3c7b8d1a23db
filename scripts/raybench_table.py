#!/usr/bin/env python3
"""Markdown table of a scripts/raybench.sh run: glint against Embree (single-ray and packet8)
per dump and ray set, Mrays/s, the ratio glint / Embree single, and the hit counts of both."""
import json, sys

rows, dump, load = [], None, {}
emb, hits, gl = {}, {}, {}
for line in open(sys.argv[1]):
    r = json.loads(line)
    if "uptime" in r:
        dump = r["dump"]; load[dump] = r["uptime"]
    elif "uptime_after" in r:
        load[dump] += " / " + r["uptime_after"]
    elif "set" not in r:
        key = (dump, "build")
        {"embree": emb, "glint": gl, "embree_hits": hits}[r["side"]].setdefault(key, r)
    else:
        key = (dump, r["set"])
        if r["side"] == "embree":
            emb.setdefault(key, {})[r["mode"]] = r
        elif r["side"] == "embree_hits":
            hits.setdefault(key, {})[r["mode"]] = r
        else:
            gl[key] = r

print("| dump | set | Embree single Mrays/s | Embree packet8 Mrays/s | glint Mrays/s | glint / Embree single | hits Embree / glint |")
print("|---|---|---|---|---|---|---|")
for (d, s), g in gl.items():
    if s == "build":
        e = emb[(d, s)]
        print(f"| {d} ({g['tris']} tris) | BVH build s | {e['bvh_build_s']:.3f} | | {g['bvh_build_s']:.3f} "
              f"| {g['bvh_build_s'] / e['bvh_build_s']:.2f}x the time | |")
        continue
    e = emb[(d, s)]
    h = hits.get((d, s), {}).get("single", {}).get("hits", "?")
    print(f"| {d} | {s} | {e['single']['Mrays_per_s']:.2f} | {e['packet8']['Mrays_per_s']:.2f} "
          f"| {g['Mrays_per_s']:.2f} | {g['Mrays_per_s'] / e['single']['Mrays_per_s']:.2f} | {h} / {g['hits']} |")
print()
for d, l in load.items():
    print(f"- {d}: load average before / after: {l}")
