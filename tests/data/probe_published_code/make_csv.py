#!/usr/bin/env python3
"""def1.csv from the log of the patched published main_interaction.py (stdin -> stdout).

Each probe ends with the line `CSV,x,y,h,def1` the patch adds (x, y as the script rounds them,
h its orientation code, def1 its repr); the Newton lines dolfin printed just before it give the
iterations and the last absolute and relative residual of that probe's solve.
"""
import re
import sys

print("x,y,orientation,def,newton_iterations,residual_abs,residual_rel")
its = res_abs = res_rel = None
for line in sys.stdin:
    m = re.match(r"Newton iteration (\d+): r \(abs\) = (\S+) .* r \(rel\) = (\S+) ", line)
    if m:
        its, res_abs, res_rel = int(m.group(1)), m.group(2), m.group(3)
    elif line.startswith("CSV,"):
        _, x, y, h, d = line.strip().split(",")
        print(f"{x},{y},{h},{d},{its},{res_abs},{res_rel}")
        its = res_abs = res_rel = None
