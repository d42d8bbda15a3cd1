#!/bin/bash
# The physics step against MuJoCo's on the same model, side by side in one run (issue
# #28): `cargo bench --bench physics` (`physics_step_1ms_mixed6`: the twin's step at
# 1 ms as a run takes it, the servo law, the card and the plate's reading included),
# then `time_step.py` (MuJoCo's semi-implicit Euler `mj_step` at 1 ms on
# `sp100d.xml`, no servo law), ROUNDS times alternating, so that both see the same
# machine load; prints each, the ratio per round and its median, and the machine.
#
#     PYTHON=… bash tests/reference/mujoco/step_ratio.sh [ROUNDS]    # default 3
#
# From the repository root. Needs python3 with mujoco 3.3.7 (README.md here). Writes
# nothing but criterion's own `target/criterion`.
set -euo pipefail
PYTHON=${PYTHON:-python3}
ROUNDS=${1:-3}
HERE=tests/reference/mujoco
ESTIMATES=target/criterion/physics_step_1ms_mixed6/new/estimates.json
cargo bench --locked --bench physics --no-run > /dev/null 2>&1
ratios=()
for k in $(seq 1 "$ROUNDS"); do
  cargo bench --locked --bench physics -- physics_step_1ms_mixed6 > /dev/null 2>&1
  twin_us=$("$PYTHON" -c "import json; print(json.load(open('$ESTIMATES'))['mean']['point_estimate'] / 1e3)")
  line=$("$PYTHON" "$HERE/time_step.py")
  mujoco_us=$(echo "$line" | sed -E 's/.*: ([0-9.]+) µs.*/\1/')
  ratio=$("$PYTHON" -c "print(f'{$twin_us / $mujoco_us:.2f}')")
  printf 'round %d: twin %.2f µs, MuJoCo %.2f µs, ratio %s\n' "$k" "$twin_us" "$mujoco_us" "$ratio"
  ratios+=("$ratio")
done
"$PYTHON" -c "import statistics, sys; print('median ratio', statistics.median(map(float, sys.argv[1:])))" "${ratios[@]}"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(uname -r)"
