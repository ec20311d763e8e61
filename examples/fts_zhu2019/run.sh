#!/usr/bin/env bash
# The FTS paper's chain: optimize -> (simulated) sweep -> identify -> tune -> verify.
# Usage: examples/fts_zhu2019/run.sh [OUT_DIR]   (default: ./out-fts)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-out-fts}"
mkdir -p "$out"
fts optimize "$here/optimize.toml" -q -o "$out/mechanism.json" --plot "$out/convergence.png" \
    --plot-mode "$out/mode.png" --tolerance 0.01mm
# the paper's sweep (1 V, linear 10 Hz -> 5 kHz) on the identified plant of Eq. 19, measured
# through a ZOH with 0.5 % noise and 10 % hysteresis
fts excite --kind chirp --f-start 10 --f-stop 5000 --duration 2 --fs 50e3 --amplitude 1 \
    -q -o "$out/excitation.csv"
fts simulate "$here/plant.json" "$out/excitation.csv" --noise 0.5% --hysteresis 0.1 \
    -q -o "$out/sweep.csv"
fts identify "$out/sweep.csv" --fmin 10 --fmax 5000 -q -o "$out/plant.json" \
    --plot "$out/bode.png"
fts tune "$out/plant.json" -q -o "$out/controller.json" --plot "$out/nyquist.png" \
    --export-c "$out/controller.h"
fts verify "$out/plant.json" "$out/controller.json" --spec "$here/requirements.toml" \
    -o "$out/report.json" --junit "$out/junit.xml" --plots "$out/verify"
