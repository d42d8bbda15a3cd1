#!/bin/bash
# Drive iteration with the MuJoCo rig as the plant (issue #29), run as on the hardware:
# the rig's record of the scenario's table (foreign_mixed6_1khz.csv) in, `twin iterate`'s
# next table out, the rig (make_foreign.py --setpoints, fresh noise each run) playing it,
# and again; prints each run's error against the expectation and what the model
# predicted for it, and the error split, as only a simulation can, into the rig's
# motion's share (the rig's ideal reading, `--ideal`: the sensor's pole alone at its
# place and turn, against the expectation) and the sensor's own (the record against it),
# over the command's time without its first and last 0.1 s, on the true DAQ start.
#
#     bash tests/reference/mujoco/iterate_mujoco.sh [N]    # N iterations, default 3
#     ENCODERS=1 bash tests/reference/mujoco/iterate_mujoco.sh [N]
#         # the rig's records also log the card's encoders (make_foreign.py --encoders),
#         # learned from with foreign_encoders_map.toml; prints each joint's error too
#
# The split is printed twice: against the expectation at the sensor's place and turn
# as the scenario assumes them, and at its true ones (the rig's secret 3 mm and 2°).
#
# From the repository root, after `cargo build --release`; about 25 s a run.
# Needs python3 with mujoco 3.3.7, numpy and scipy (README.md here). Writes only into a
# temporary folder.
set -euo pipefail
TWIN=${TWIN:-target/release/twin}
PYTHON=${PYTHON:-python3}
HERE=tests/reference/mujoco
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
N=${1:-3}
ENC=() MAP=()
if [ -n "${ENCODERS:-}" ]; then
  ENC=(--encoders) MAP=(--map "$HERE/foreign_encoders_map.toml")
fi
# Run 0: the scenario's table (foreign_mixed6_1khz.csv byte for byte, with its ideal;
# with ENCODERS, foreign_mixed6_1khz_encoders.csv).
"$PYTHON" "$HERE/make_foreign.py" --setpoints "$HERE/cards_mixed6_setpoints.csv" --name run0 \
  --seed 25 --ideal "${ENC[@]}" --out "$WORK" > /dev/null
record="$WORK/run0.csv"
drive=()
for k in $(seq 1 "$N"); do
  "$TWIN" iterate scenarios/mixed6.toml --record "$record" "${MAP[@]}" "${drive[@]}" \
    --out "$WORK/iter$k" > /dev/null
  "$PYTHON" "$HERE/make_foreign.py" --setpoints "$WORK/iter$k/table.csv" --name "run$k" \
    --seed $((125 + k - 1)) --ideal "${ENC[@]}" --out "$WORK" > /dev/null
  record="$WORK/run$k.csv"
  drive=(--drive "$WORK/iter$k/drive.csv")
done
"$TWIN" expected scenarios/mixed6.toml --out "$WORK/expected.csv" > /dev/null
# The same scenario with the sensor where the rig has it (foreign_mixed6_truth.json).
sed -e "s#^preset = \"\.\./#preset = \"$PWD/#" \
  -e 's/^position_mm = \[80.0, 50.0, 30.0\]/position_mm = [83.0, 47.0, 32.0]/' \
  -e 's/^rotation_deg = \[0.0, 0.0, 0.0\]/rotation_deg = [0.0, 0.0, 2.0]/' \
  scenarios/mixed6.toml > "$WORK/true_mount.toml"
"$TWIN" expected "$WORK/true_mount.toml" --out "$WORK/expected_true_mount.csv" > /dev/null
"$TWIN" iterate scenarios/mixed6.toml --record "$record" "${MAP[@]}" "${drive[@]}" \
  --out "$WORK/last" > /dev/null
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

if reports[0].get("joints"):
    joints = list(reports[0]["joints"])
    print(f"\n{'run':<6}" + "".join(f"{j:>16}" for j in joints)
          + "   (encoder against the set-point, RMS about its mean, mm or deg; predicted)")
    for k, r in enumerate(reports):
        pred = reports[k - 1]["joints"] if k else None
        cells = [f"{r['joints'][j]['error_rms']:.4f}"
                 + (f" ({pred[j]['predicted_error_rms']:.4f})" if pred else "") for j in joints]
        print(f"{k:<6}" + "".join(f"{c:>16}" for c in cells))

import numpy as np
truth = json.load(open("tests/reference/mujoco/foreign_mixed6_truth.json"))["parameters"]
start = truth["command_start_in_record_s"]
per_unit = np.array([0.2 / 9.80665] * 3 + [1.6667e-3 / np.radians(1.0)] * 3)
for expected, where in [("expected.csv", "as the scenario assumes it"),
                        ("expected_true_mount.csv", "at its true place and turn")]:
    exp = np.loadtxt(f"{work}/{expected}", delimiter=",", skiprows=1)
    t_exp, v_exp = exp[:, 0], exp[:, 7:13]
    print(f"\n{'run':<6}" + "".join(f"{a:>16}" for a in axes)
          + f"   (the rig's motion / the sensor's own; the sensor {where})")
    for k in range(n + 1):
        rec = np.loadtxt(f"{work}/run{k}.csv", delimiter=",", skiprows=1)
        ideal = np.loadtxt(f"{work}/run{k}_ideal.csv", delimiter=",", skiprows=1)
        t = rec[:, 0] - start
        keep = (t >= 0.1) & (t <= t_exp[-1] - 0.1)
        want = np.column_stack([np.interp(t[keep], t_exp, v_exp[:, c]) for c in range(6)])
        motion = np.sqrt(np.mean(((ideal[keep, 1:7] - want) / per_unit) ** 2, axis=0))
        own = np.sqrt(np.mean(((rec[keep, 1:7] - ideal[keep, 1:7]) / per_unit) ** 2, axis=0))
        cells = [f"{m:.4f}/{o:.4f}" for m, o in zip(motion, own)]
        print(f"{k:<6}" + "".join(f"{c:>16}" for c in cells))
PY
