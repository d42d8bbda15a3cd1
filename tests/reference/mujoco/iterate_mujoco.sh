#!/bin/bash
# Drive iteration with the MuJoCo rig as the plant (issue #29), run as on the hardware:
# the rig's record of the scenario's table (foreign_mixed6_1khz.csv) in, `twin iterate`'s
# next table out, the rig (make_foreign.py --setpoints, fresh noise each run) playing it,
# and again; prints each run's error against the expectation and what the model
# predicted for it.
#
#     bash tests/reference/mujoco/iterate_mujoco.sh [N]    # N iterations, default 3
#
# From the repository root, after `cargo build --release`; about 20 s an iteration.
# Needs python3 with mujoco 3.3.7, numpy and scipy (README.md here). Writes only into a
# temporary folder.
set -euo pipefail
TWIN=${TWIN:-target/release/twin}
PYTHON=${PYTHON:-python3}
HERE=tests/reference/mujoco
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
N=${1:-3}
record="$HERE/foreign_mixed6_1khz.csv"
drive=()
for k in $(seq 1 "$N"); do
  "$TWIN" iterate scenarios/mixed6.toml --record "$record" "${drive[@]}" --out "$WORK/iter$k" > /dev/null
  "$PYTHON" "$HERE/make_foreign.py" --setpoints "$WORK/iter$k/table.csv" --name "run$k" \
    --seed $((125 + k - 1)) --out "$WORK" > /dev/null
  record="$WORK/run$k.csv"
  drive=(--drive "$WORK/iter$k/drive.csv")
done
"$TWIN" iterate scenarios/mixed6.toml --record "$record" "${drive[@]}" --out "$WORK/last" > /dev/null
"$PYTHON" - "$WORK" "$N" <<'PY'
import json, sys
work, n = sys.argv[1], int(sys.argv[2])
reports = [json.load(open(f"{work}/iter{k}/report.json")) for k in range(1, n + 1)]
reports.append(json.load(open(f"{work}/last/report.json")))
axes = ["ax", "ay", "az", "wx", "wy", "wz"]
print(f"{'run':<6}" + "".join(f"{a:>16}" for a in axes) + "   (error; the model's prediction)")
for k, r in enumerate(reports):
    pred = reports[k - 1]["predicted_error_rms"] if k else None
    cells = [f"{r['error_rms'][a]:.4f}" + (f" ({pred[a]:.4f})" if pred else "") for a in axes]
    print(f"{k:<6}" + "".join(f"{c:>16}" for c in cells))
PY
