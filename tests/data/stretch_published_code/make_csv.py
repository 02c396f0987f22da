"""The published postprocessing's log (its `CSV,i,t,E,f_int` lines, stretch.patch) to
stress_strain.csv: step,t,strain,energy,stress (strain = alpha t / t_final, t < t_final)."""
import json
import sys

pars = json.load(open(sys.argv[1]))
print("step,t,strain,energy,stress")
for line in sys.stdin:
    if line.startswith("CSV,"):
        _, i, t, e, f = line.strip().split(",")
        strain = pars["alpha"] * min(float(t), pars["t_final"]) / pars["t_final"]
        print(f"{i},{t},{strain!r},{e},{f}")
