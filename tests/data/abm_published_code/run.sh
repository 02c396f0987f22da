#!/bin/bash
# A 20-step coupled cell run of the published code (tests/data/README.md):
#   MIRROR=<hydrogel_abm clone>/.git tests/data/abm_published_code/run.sh <published JSON> <folder>
# e.g. run.sh run_hydro_gent_abm_AC.json abm_hydrogel_gent_ac_seed30. Writes trajectory.jsonl,
# vertex_u.csv and published.log (the script's output, ending with its wall and CPU time) into
# tests/data/<folder>/.
#
# Published code: andreerhardt/hydrogel_abm at 1b877234c48847aa800a91f2fb0f8d3488b6d453
# (2024-10-11), abm_hydrogel/main_ABM_Allen_Cahn_Hilliard.py (random seed 30, set in the
# script), patched with published.patch beside this file: it writes the ordered cell list after
# every step (trajectory.jsonl) and u at every vertex at steps 0, 1 and the last (vertex_u.csv;
# the first two components of the state, u, also of a hydrogel's (u, eta, c)), and writes no
# state files (their interval, round(n_steps/100), is 0 for 20 steps). The run: the published
# JSON with n_steps = 20 (and NEWTON_SOLVER = "umfpack" where it has none), on legacy FEniCS
# from Debian 12 (the versions listed in ../probe_published_code/run.sh).
set -euo pipefail
# The body is one function, which bash reads whole before it runs it: editing this file while
# it runs (bash reads a script as it goes) does not change the run.
main() {
    json=$1
    out=$(cd "$(dirname "$0")/../$2" && pwd)
    here=$(cd "$(dirname "$0")" && pwd)
    work=${WORK:-/tmp/pub_abm_$2}
    mkdir -p "$work" && cd "$work"
    git -C "${MIRROR:?a clone of andreerhardt/hydrogel_abm}" archive \
        1b877234c48847aa800a91f2fb0f8d3488b6d453 abm_hydrogel | tar -x
    patch -p1 < "$here/published.patch"
    cd abm_hydrogel
    /usr/bin/python3 - "$json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["n_steps"] = 20
# run_hydro_gent_stretched_AC_05.json alone has no NEWTON_SOLVER, which the script reads:
# the value of every other JSON of abm_hydrogel/
d.setdefault("NEWTON_SOLVER", "umfpack")
d["output_folder"] = "out20/"
json.dump(d, open("run20.json", "w"), indent=2)
PY
    mkdir -p out20
    /usr/bin/time -f "wall %e s, CPU %U s user %S s system" \
        /usr/bin/python3 main_ABM_Allen_Cahn_Hilliard.py run20.json > "$out/published.log" 2>&1
    cp out20/trajectory.jsonl out20/vertex_u.csv "$out/"
}
main "$@"; exit
