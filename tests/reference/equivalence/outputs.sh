#!/usr/bin/env bash
# Runs every twin command into OUT with binary BIN, from the repository root REPO
# (README.md beside this file says how the outputs are compared).
# usage: outputs.sh BIN REPO OUT
set -u
BIN=$1; REPO=$2; OUT=$3
rm -rf "$OUT"; mkdir -p "$OUT"
cd "$REPO"
run() { local name=$1; shift; "$BIN" "$@" > "$OUT/$name.stdout" 2> "$OUT/$name.stderr"; echo $? > "$OUT/$name.rc"; }
run ik ik --pose "10,5,3,1,2,3"
run ikj ik --pose "10,5,3,1,2,3" --json
run fk fk --joints "5,3,2,1,1,1" --json
run cal calibrate assets/thesis/ik_cases.toml --json
run check check scenarios/mixed6_corrected.toml
run export export scenarios/mixed6_corrected.toml --out "$OUT/setpoints.csv"
run expected expected scenarios/mixed6_corrected.toml --out "$OUT/expected.csv"
run sim sim scenarios/mixed6.toml
run scenario scenario scenarios/mixed6.toml --out "$OUT/mixed6" --plots --convergence
run scenario_c scenario scenarios/mixed6_corrected.toml --out "$OUT/mixed6c"
run regress regress --json --plots "$OUT/regress_plots"
run compare compare tests/fixtures/records/mixed6_500hz.csv --scenario scenarios/mixed6.toml --out "$OUT/compare" --plots
run compare_tdms compare tests/fixtures/records/mixed6_500hz.tdms --scenario scenarios/mixed6.toml --out "$OUT/compare_tdms"
run design design-test scenarios/mixed6.toml --out "$OUT/design"
run tune tune scenarios/mixed6.toml
run rehearse rehearse assets/flights/sample_openrocket.csv --out "$OUT/rehearse" --plots
run rehearse2 rehearse tests/fixtures/flights/openrocket_1305_full.csv --out "$OUT/rehearse2"
run bad_scn scenario tests/fixtures/records/bad_nan.csv
run bad_cmp compare tests/fixtures/records/bad_nan.csv --scenario scenarios/mixed6.toml --out "$OUT/bad"
