#!/usr/bin/env python3
"""Ratios from ratios.sh's JSON lines (stdin): per round, tistsl against the official code, the
small preset against the official one, FVP against IP."""
import json
import sys

runs = [json.loads(line) for line in sys.stdin if line.startswith("{")]
for rnd in sorted({r["round"] for r in runs}):
    at = {}
    for r in (r for r in runs if r["round"] == rnd):
        if r["who"] == "official code":
            at[("code", "bf16" if r.get("bf16") else "fp32")] = r["median_s"]
        else:
            at[(r["who"], r["preset"], r["precision"], r["mode"])] = r["median_s"]
    for q in ("fp32", "bf16"):
        code = at.get(("code", q))
        for w in ("before", "after"):
            off, small = at[(w, "official", q, "ip")], at[(w, "small", q, "ip")]
            line = f"round {rnd} {q} {w}: official {off:.3f} s, small {small:.3f} s"
            if code:
                line += f", code {code:.3f} s, official/code {off / code:.3f}"
            line += f", small/official {small / off:.3f}"
            for p in ("official", "small"):
                line += f", FVP/IP {p} {at[(w, p, q, 'fvp')] / at[(w, p, q, 'ip')]:.3f}"
            print(line)
