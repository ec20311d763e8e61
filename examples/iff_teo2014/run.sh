#!/usr/bin/env bash
# The IFF paper's example (Sec. 5) and the objective-lens force model (Eq. 34).
# Usage: examples/iff_teo2014/run.sh [OUT_DIR]   (default: ./out-iff)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-out-iff}"
mkdir -p "$out"
# Optimal IFF at zeta_d = 0.707 (Table 1), structured PI at PM 60 deg, and the plain integral
# tracking controller K_t1 = 4e10 of Sec. 5 for comparison
fts tune "$here/plant.json" --strategy iff --damping 0.707 --integral-gain 4e10 -q \
    -o "$out/controller.json" --plot "$out/loop.png"
# Payload-mass variation of Table 3 (0.54-1.84 x nominal) as a Monte-Carlo study; the damping
# loop is verified without actuator hysteresis (OIFF at 0.707 tolerates only a 7 % actuator
# gain drop: see docs/reproduction.md)
fts verify "$here/plant.json" "$out/controller.json" --spec "$here/requirements.toml" \
    --scenario triangle --frequency-hz 200 --amplitude 1um --hysteresis 0 \
    --monte-carlo 200 -o "$out/report.json" --junit "$out/junit.xml" --plots "$out/verify"
# Objective-lens positioner: classical IFF on the force model of Eq. 34 (K ~ 1500, zeta ~ 0.3)
fts tune "$here/lens_plant.json" --strategy iff --classical -q -o "$out/lens_controller.json"
fts verify "$here/lens_plant.json" "$out/lens_controller.json" --hysteresis 0 \
    --scenario step --amplitude 1um -q -o "$out/lens_report.json"
