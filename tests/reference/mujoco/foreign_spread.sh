#!/bin/bash
# Are the identification's σ honest on a rig the twin did not write? The full spread
# of what `tests/identification.rs` checks on six seeds in CI
# (`on_records_the_twin_did_not_write_the_sigmas_are_honest`): writes the MuJoCo rig's
# record (make_foreign.py, the secret rig of foreign_mixed6_truth.json) with each noise
# seed, fits it with `twin compare` from scenarios/mixed6.toml, and prints per
# parameter (fitted − truth)/σ for each seed, the RMS of those, and the variance of the
# fits over the seeds against the mean σ² given the held directions (`sigma_held`; the
# held directions move every seed's fit alike): both about 1 if the σ are honest.
#
#     bash tests/reference/mujoco/foreign_spread.sh [SEEDS…]    # default 31 … 42
#     CASE=designed bash tests/reference/mujoco/foreign_spread.sh [SEEDS…]
#         # the same rig playing the 12 s designed test (make_foreign.py --case designed,
#         # the secrets of foreign_designed_truth.json), fitted from
#         # scenarios/identify_mixed6.toml: about 2.5 min a seed
#
# From the repository root, after `cargo build --release`; about 50 s a seed (40 s of
# MuJoCo, 10 s of fit). Needs python3 with mujoco 3.3.7, numpy and scipy (README.md
# here). Writes only into a temporary folder.
set -euo pipefail
TWIN=${TWIN:-target/release/twin}
PYTHON=${PYTHON:-python3}
HERE=tests/reference/mujoco
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
SEEDS=${*:-31 32 33 34 35 36 37 38 39 40 41 42}
if [ "${CASE:-}" = designed ]; then
  RIG=(--case designed) SCENARIO=scenarios/identify_mixed6.toml TRUTH=$HERE/foreign_designed_truth.json
else
  RIG=() SCENARIO=scenarios/mixed6.toml TRUTH=$HERE/foreign_mixed6_truth.json
fi
for seed in $SEEDS; do
  "$PYTHON" "$HERE/make_foreign.py" "${RIG[@]}" --seed "$seed" --name "rec$seed" --out "$WORK" > /dev/null
  "$TWIN" compare "$WORK/rec$seed.csv" --scenario "$SCENARIO" --out "$WORK/cmp$seed" > /dev/null
  echo "seed $seed fitted" >&2
done
"$PYTHON" - "$TRUTH" "$WORK" $SEEDS <<'PY'
import json, math, sys
truth = json.load(open(sys.argv[1]))["parameters"]
fits = [json.load(open(f"{sys.argv[2]}/cmp{s}/compare.json"))["identification"]["parameters"]
        for s in sys.argv[3:]]
all_z, ratios = [], []
print(f"{'parameter':28} " + " ".join(f"{s:>6}" for s in sys.argv[3:]) + "   RMS z  spread²/σ²")
for key in truth:
    if not all(f[key]["identifiable"] for f in fits):
        continue
    z = [(f[key]["fitted"] - truth[key]) / f[key]["sigma"] for f in fits]
    all_z += z
    values = [f[key]["fitted"] for f in fits]
    mean = sum(values) / len(values)
    spread2 = sum((v - mean) ** 2 for v in values) / max(len(values) - 1, 1)
    sigma2 = sum(f[key]["sigma_held"] ** 2 for f in fits) / len(fits)
    rms = math.sqrt(sum(v * v for v in z) / len(z))
    ratios.append(spread2 / sigma2)
    print(f"{key:28} " + " ".join(f"{v:6.2f}" for v in z) + f"   {rms:5.2f}  {spread2 / sigma2:9.2f}")
print(f"all {len(all_z)}: RMS z {math.sqrt(sum(v * v for v in all_z) / len(all_z)):.2f}, "
      f"largest {max(abs(v) for v in all_z):.2f}; mean spread²/σ² {sum(ratios) / len(ratios):.2f} "
      f"over {len(ratios)} parameters")
PY
