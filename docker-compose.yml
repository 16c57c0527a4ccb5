# For users of the project (no Docker engine runs in our own CI). At this stage the project is the MuJoCo twin;
# the service, its workers, PostgreSQL and Redis join this file as they land.
services:
  twin-check:
    image: python:3.11-slim-bookworm
    working_dir: /app
    volumes:
      - .:/app
    environment:
      MUJOCO_GL: egl
    command: >
      bash -c "apt-get update -q && apt-get install -y -q --no-install-recommends libegl1 libegl-mesa0 libgl1-mesa-dri
      && pip install -q -e . && meco sim check --family sort_cubes --seeds 0-9
      && meco sim check --family pack_grocery --seeds 0-9"
