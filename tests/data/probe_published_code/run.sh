#!/bin/bash
# One dataset of tests/data/probe_nh_{stress,strain}_*/ from the published code (tests/data/README.md):
#   MIRROR=<hydrogel_abm clone>/.git tests/data/probe_published_code/run.sh <published JSON> <folder>
# e.g. run.sh run_nh_stress.json probe_nh_stress_single. Writes <folder>/published.log (the
# script's stdout and stderr, ending with its wall and CPU time) and <folder>/def1.csv.
#
# Published code: andreerhardt/hydrogel_abm at 1b877234c48847aa800a91f2fb0f8d3488b6d453
# (2024-10-11), abm_interaction/, patched with main_interaction.patch beside this file.
# Run 2026-12-16 on Debian 12.11 (2-core VM shared with other work) with legacy FEniCS from
# Debian 12 (apt-get install python3-dolfin python3-matplotlib; matplotlib because the script
# imports pylab):
#   python3-dolfin, libdolfin2019.2   2019.2.0~git20230116.bd54183-2
#   python3-ffc                       2019.2.0~git20210714.a20cbe7-3
#   python3-fiat                      2019.2.0~git20210419.7d418fa-3
#   python3-dijitso                   2019.2.0~git20190418.c92dcb0-2
#   python3-ufl                       2022.2.0-2
#   libpetsc-real3.18                 3.18.5+dfsg1-1 (UMFPACK: libumfpack5 1:5.12.0+dfsg-2)
#   python3-numpy                     1:1.24.2-1+deb12u1, Python 3.11.2
set -euo pipefail
# The body is one function, which bash reads whole before it runs it: editing this file while
# it runs (bash reads a script as it goes) does not change the run.
main() {
    json=$1
    out=$(cd "$(dirname "$0")/../$2" && pwd)
    here=$(cd "$(dirname "$0")" && pwd)
    work=${WORK:-/work/pub}
    mkdir -p "$work" && cd "$work"
    git -C "${MIRROR:?a clone of andreerhardt/hydrogel_abm}" archive \
        1b877234c48847aa800a91f2fb0f8d3488b6d453 abm_interaction | tar -x
    patch -p1 < "$here/main_interaction.patch"
    cd abm_interaction
    # the published JSON with the pair probes (C2RUN) off and an output folder of its own
    probe="probe_${json#run_}"
    /usr/bin/python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); d["C2RUN"] = False; d["output_folder"] = "out_" + sys.argv[2][:-5] + "/"; json.dump(d, open(sys.argv[2], "w"), indent=4)' "$json" "$probe"
    ( time nice -n 5 /usr/bin/python3 main_interaction.py "$probe" ) > "$out/published.log" 2>&1
    /usr/bin/python3 "$here/make_csv.py" < "$out/published.log" > "$out/def1.csv"
}
main "$@"; exit
