#!/usr/bin/env bash
# The main job on the embedded default: set up, then run each family's expert plans through the twin
# (validation, OMPL motion planning, MuJoCo physics) and render a picture of each family's scene.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl}
mkdir -p out
for family in sort_cubes pack_grocery; do
  .venv/bin/meco sim check --family "$family" --seeds "${SEEDS:-0-9}"
  .venv/bin/meco sim render --family "$family" --seed 0 --out "out/${family}_seed0.png"
  .venv/bin/meco sim render --family "$family" --seed 0 --after --out "out/${family}_seed0_after.png"
done
