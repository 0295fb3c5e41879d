#!/usr/bin/env python3
"""Summarises split.sh's lines (stdin): per round, the cost of one GRU iteration and of the rest,
their GFLOP and rates, the two open ratios of issue 14 and what bounds them. Medians over rounds."""
import json
import statistics
import sys
from collections import defaultdict

runs = defaultdict(dict)  # round -> (preset, mode, iters) -> run
for line in sys.stdin:
    if line.strip():
        d = json.loads(line)
        runs[d["round"]][(d["preset"], d["mode"], d["iters"])] = d

rows = defaultdict(list)
for r in sorted(runs):
    got = runs[r]
    for p in ("official", "small"):
        for m in ("ip", "fvp"):
            one, twelve = got[(p, m, 1)], got[(p, m, 12)]
            per_iter = (twelve["median_s"] - one["median_s"]) / 11
            gflop_iter = (twelve["gflop"] - one["gflop"]) / 11
            rows[f"{p} {m} frame s"].append(twelve["median_s"])
            rows[f"{p} {m} per iteration ms"].append(1e3 * per_iter)
            rows[f"{p} {m} rest s"].append(one["median_s"] - per_iter)
            rows[f"{p} {m} per-iteration GFLOP/s"].append(gflop_iter / per_iter)
            rows[f"{p} {m} rest GFLOP/s"].append(
                (one["gflop"] - gflop_iter) / (one["median_s"] - per_iter))
    ip = {p: got[(p, "ip", 12)]["median_s"] for p in ("official", "small")}
    rows["small / official, IP"].append(ip["small"] / ip["official"])
    for p in ("official", "small"):
        rows[f"FVP / IP, {p}"].append(got[(p, "fvp", 12)]["median_s"] / ip[p])
        fusion = rows[f"{p} fvp per iteration ms"][-1] - rows[f"{p} ip per iteration ms"][-1]
        rows[f"{p} fusion per iteration ms"].append(fusion)
    # The small preset if each of its GRU iterations ran at the official preset's per-iteration rate.
    o1, o12 = got[("official", "ip", 1)], got[("official", "ip", 12)]
    s1, s12 = got[("small", "ip", 1)], got[("small", "ip", 12)]
    o_rate = ((o12["gflop"] - o1["gflop"]) / 11) / ((o12["median_s"] - o1["median_s"]) / 11)
    s_iter = (s12["median_s"] - s1["median_s"]) / 11
    s_rest = s1["median_s"] - s_iter
    s_iter_at_official_rate = ((s12["gflop"] - s1["gflop"]) / 11) / o_rate
    rows["small / official if small's iterations ran at official's rate"].append(
        (s_rest + 12 * s_iter_at_official_rate) / ip["official"])

for key, values in rows.items():
    spread = f"{min(values):.4g}-{max(values):.4g}"
    print(f"{key:66s} {statistics.median(values):9.4g}   ({spread}; {len(values)} rounds)")
