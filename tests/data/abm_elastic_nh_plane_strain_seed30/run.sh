#!/bin/bash
# tests/data/abm_elastic_nh_plane_strain_seed30/ from the published code (tests/data/README.md):
#   MIRROR=<hydrogel_abm clone>/.git tests/data/abm_elastic_nh_plane_strain_seed30/run.sh
# Writes trajectory.jsonl, vertex_u.csv and published.log (the script's output, ending with its
# wall and CPU time) into this folder.
#
# Published code: andreerhardt/hydrogel_abm at 1b877234c48847aa800a91f2fb0f8d3488b6d453
# (2024-10-11), abm_hydrogel/, patched with published.patch beside this file: it writes the
# ordered cell list after every step (trajectory.jsonl) and u at every vertex at steps 0, 1 and
# the last (vertex_u.csv), and writes no state files (their interval, round(n_steps/100), is 0
# for 20 steps). The run: run_elastic_NH_abm_plane_strain.json with n_steps = 20. Made
# 2026-12-17 06:14-06:24 UTC (9 min 35 s wall, the reproduction beside it; that run was started
# by hand as the lines below do, without /usr/bin/time) on this project's 2-core Debian 12 VM, with legacy FEniCS from
# Debian 12 (the versions listed in ../probe_published_code/run.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=${WORK:-/tmp/pub_abm_plane_strain}
mkdir -p "$work" && cd "$work"
git -C "${MIRROR:?a clone of andreerhardt/hydrogel_abm}" archive \
    1b877234c48847aa800a91f2fb0f8d3488b6d453 abm_hydrogel | tar -x
patch -p1 < "$here/published.patch"
cd abm_hydrogel
python3 - <<'PY'
import json
d = json.load(open("run_elastic_NH_abm_plane_strain.json"))
d["n_steps"] = 20
d["output_folder"] = "out_ps20/"
json.dump(d, open("run_ps20.json", "w"), indent=2)
PY
mkdir -p out_ps20
/usr/bin/time -f "wall %e s, CPU %U s user %S s system" \
    python3 main_ABM_Allen_Cahn_Hilliard.py run_ps20.json > "$here/published.log" 2>&1
cp out_ps20/trajectory.jsonl out_ps20/vertex_u.csv "$here/"
