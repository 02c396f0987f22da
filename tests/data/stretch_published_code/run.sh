#!/bin/bash
# A stretching curve of tests/data/stretch_*/ from the published code (tests/data/README.md):
#   MIRROR=<hydrogel_abm clone>/.git tests/data/stretch_published_code/run.sh <published JSON> <folder> [steps]
# e.g. run.sh run_hydro_gent_CH_0005_plane_strain.json stretch_gent_plane_strain_ch_c0p01.
# Writes <folder>/published.log (both scripts' output, each ending with its wall and CPU time)
# and <folder>/stress_strain.csv.
#
# Published code: andreerhardt/hydrogel_abm at 1b877234c48847aa800a91f2fb0f8d3488b6d453
# (2024-10-11), elastic_hydrogel/, patched with stretch.patch beside this file: the stretching
# script saves its state after every load step (not every 5th), and the postprocessing script
# reads every step's state and prints its energy and σ_eng (`get_energy`, unchanged) as a
# `CSV,` line with repr. The run: the published JSON with dt = 0.01 and n_steps = 100 (or the
# third argument), as the older curves here; the stretching script ends where its Newton fails
# to converge in 10 iterations (a RuntimeError, which this script lets pass), and the
# postprocessing reads the states written before it. Legacy FEniCS from Debian 12 (apt-get
# install python3-dolfin python3-matplotlib), the versions listed in
# ../probe_published_code/run.sh.
set -euo pipefail
# The body is one function, which bash reads whole before it runs it: editing this file while
# it runs (bash reads a script as it goes) does not change the run.
main() {
    json=$1
    steps=${3:-100}
    out=$(cd "$(dirname "$0")/../$2" && pwd)
    here=$(cd "$(dirname "$0")" && pwd)
    work=${WORK:-/tmp/pub_stretch_$2}
    mkdir -p "$work" && cd "$work"
    git -C "${MIRROR:?a clone of andreerhardt/hydrogel_abm}" archive \
        1b877234c48847aa800a91f2fb0f8d3488b6d453 elastic_hydrogel | tar -x
    patch -p1 < "$here/stretch.patch"
    cd elastic_hydrogel
    /usr/bin/python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); d["dt"] = 0.01; d["n_steps"] = int(sys.argv[3]); d["output_folder"] = "out/"; json.dump(d, open(sys.argv[2], "w"), indent=4)' "$json" ref.json "$steps"
    rm -rf out
    { /usr/bin/time -f "stretching: wall %e s, CPU %U s user %S s system" \
          /usr/bin/python3 main_stretching_Allen_Cahn_Hilliard.py ref.json || echo "stretching script ended with status $?"
      /usr/bin/time -f "postprocessing: wall %e s, CPU %U s user %S s system" \
          /usr/bin/python3 main_stretching_postprocessing.py ref.json; } > "$out/published.log" 2>&1
    /usr/bin/python3 "$here/make_csv.py" ref.json < "$out/published.log" > "$out/stress_strain.csv"
}
main "$@"; exit
