# The service and its workers in one image (see docker-compose.yml). Debian's EGL/Mesa for offscreen rendering.
FROM python:3.11-slim-bookworm
RUN apt-get update -q && apt-get install -y -q --no-install-recommends libegl1 libegl-mesa0 libgl1-mesa-dri \
      libosmesa6 && rm -rf /var/lib/apt/lists/*
WORKDIR /app
COPY . .
RUN pip install --no-cache-dir -e .
ENV MUJOCO_GL=egl MECO_DATA_DIR=/data
EXPOSE 8000
CMD ["meco", "serve", "--host", "0.0.0.0", "--port", "8000"]
