#!/usr/bin/env bash
# The main job on the embedded default (SQLite in var/, local worker processes, the offline LLM stand-in):
# set up, start the service and send it a short run of tasks, printing each plan's source and metrics;
# then render each family's scene into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl}
.venv/bin/meco demo
mkdir -p out
for family in $(.venv/bin/python -c "from sim.families import ALL; print(' '.join(sorted(ALL)))"); do
  .venv/bin/meco sim render --family "$family" --seed 0 --out "out/${family}_seed0.png"
done
