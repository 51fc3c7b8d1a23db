#!/usr/bin/env python3
"""Markdown table of scripts/raybench.sh runs: glint (and, if present, a second glint build,
`glint_alt`) against Embree (single-ray and packet8) per dump and ray set, in Mrays/s, with the
ratio to Embree's single-ray figure (for the BVH build: the ratio of the times) and the hit counts.
Given several runs (JSON-lines files), each figure is the best over all of them, per side."""
import json, sys


def better(old, new):
    """The better of two results of one kind: more Mrays/s, or the shorter build."""
    if old is None:
        return new
    if "Mrays_per_s" in new:
        return new if new["Mrays_per_s"] > old["Mrays_per_s"] else old
    return new if new["bvh_build_s"] < old["bvh_build_s"] else old


load, emb, hits, gl, alt = {}, {}, {}, {}, {}
for path in sys.argv[1:]:
    dump = None
    for line in open(path):
        r = json.loads(line)
        if "uptime" in r:
            dump = r["dump"]; load.setdefault(dump, []).append(r["uptime"])
        elif "uptime_after" in r:
            load[dump][-1] += " / " + r["uptime_after"]
        else:
            key = (dump, r.get("set", "build"))
            side = r["side"]
            if side in ("embree", "embree_hits"):
                d = (emb if side == "embree" else hits).setdefault(key, {})
                mode = r.get("mode", "build")
                d[mode] = better(d.get(mode), r)
            else:
                t = gl if side == "glint" else alt
                # glint's packet8 lines go in their own rows.
                if r.get("mode") == "packet8":
                    key = (dump, key[1] + " (glint packet8)")
                t[key] = better(t.get(key), r)

has_alt = bool(alt)
head = "| dump | set | Embree single | Embree packet8 | glint | glint / Embree |"
rule = "|---|---|---|---|---|---|"
if has_alt:
    head += " glint alt | alt / Embree |"
    rule += "---|---|"
print(head + " hits Embree / glint |")
print(rule + "---|")
for (d, s), g in gl.items():
    a = alt.get((d, s))
    if s == "build":
        e = emb[(d, s)]["build"]["bvh_build_s"]
        row = f"| {d} ({g['tris']} tris) | BVH build s | {e:.3f} | | {g['bvh_build_s']:.3f} | {g['bvh_build_s'] / e:.2f} |"
        if has_alt:
            row += f" {a['bvh_build_s']:.3f} | {a['bvh_build_s'] / e:.2f} |" if a else " | |"
        print(row + " |")
        continue
    base = s.removesuffix(" (glint packet8)")
    e = emb[(d, base)]
    single = e["single"]["Mrays_per_s"]
    h = hits.get((d, base), {}).get("single", {}).get("hits", "?")
    row = (f"| {d} | {s} | {single:.2f} | {e['packet8']['Mrays_per_s']:.2f} "
           f"| {g['Mrays_per_s']:.2f} | {g['Mrays_per_s'] / single:.2f} |")
    if has_alt:
        row += f" {a['Mrays_per_s']:.2f} | {a['Mrays_per_s'] / single:.2f} |" if a else " | |"
    hit_note = f"{h} / {g['hits']}" + (f" / {a['hits']}" if a else "")
    print(row + f" {hit_note} |")
print()
print(f"Mrays/s (BVH build: seconds; ratio of the times), best of {len(sys.argv) - 1} run(s). "
      "Load average (1, 5, 15 min) before / after each dump, per run:")
for d, l in load.items():
    print(f"- {d}: " + "; ".join(l))
