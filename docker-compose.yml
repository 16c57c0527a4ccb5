# For users of the project (no Docker engine runs in our own CI): PostgreSQL, Redis, the offline LLM stand-in,
# the service and two Celery workers, all from one image built once (by `migrate`). Point MECO_LLM_BASE_URL
# (and MECO_LLM_API_KEY) at a real endpoint to plan with an LLM, e.g. https://api.deepseek.com with
# MECO_LLM_MODEL=deepseek-chat. The first start prints an admin key in the api's log; make more with
# `docker compose exec api meco keys create --role submit`.
x-meco: &meco
  image: meco:0.2.0
  pull_policy: never  # built here by `migrate`, never pulled
  environment:
    MECO_DATABASE_URL: postgresql+psycopg://meco:meco@postgres:5432/meco
    MECO_REDIS_URL: redis://redis:6379/0
    MECO_LLM_BASE_URL: ${MECO_LLM_BASE_URL:-http://standin:8800/v1}
    MECO_LLM_MODEL: ${MECO_LLM_MODEL:-meco-standin}  # the stand-in's name; deepseek-chat with api.deepseek.com
    MECO_LLM_API_KEY: ${MECO_LLM_API_KEY:-}
    MUJOCO_GL: egl

x-worker: &worker
  <<: *meco
  depends_on:  # not on the api: the api is ready only once a worker answers
    migrate: {condition: service_completed_successfully}
    redis: {condition: service_healthy}

services:
  postgres:
    image: postgres:16-bookworm
    environment:
      POSTGRES_USER: meco
      POSTGRES_PASSWORD: meco
      POSTGRES_DB: meco
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U meco -d meco"]
      interval: 2s
      retries: 30

  redis:
    image: redis:7-bookworm
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redisdata:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 2s
      retries: 30

  migrate:  # the schema, once, before the service and the workers
    <<: *meco
    build: .
    pull_policy: build
    command: ["meco", "migrate"]
    depends_on:
      postgres: {condition: service_healthy}

  standin:
    <<: *meco
    command: ["meco", "standin-llm", "--host", "0.0.0.0", "--port", "8800"]
    healthcheck:
      test: ["CMD", "python", "-c", "import httpx; httpx.get('http://127.0.0.1:8800/v1/models').raise_for_status()"]
      interval: 3s
      retries: 20

  api:
    <<: *meco
    command: ["meco", "serve", "--host", "0.0.0.0", "--port", "8000"]
    ports:
      - "8000:8000"
    depends_on:
      migrate: {condition: service_completed_successfully}
      redis: {condition: service_healthy}
      standin: {condition: service_healthy}
    healthcheck:  # ready: the database, Redis and a worker answer
      test: ["CMD", "python", "-c", "import httpx; httpx.get('http://127.0.0.1:8000/readyz').raise_for_status()"]
      interval: 3s
      retries: 60

  worker1:
    <<: *worker
    command: ["meco", "worker", "--concurrency", "2", "--name", "worker1@%h"]
    healthcheck:  # the worker itself answers Celery's ping
      test: ["CMD-SHELL", "celery -A worker.jobs.celery_worker:app inspect ping -d worker1@$$(hostname) --timeout 5"]
      interval: 10s
      retries: 30

  worker2:
    <<: *worker
    command: ["meco", "worker", "--concurrency", "2", "--name", "worker2@%h"]
    healthcheck:
      test: ["CMD-SHELL", "celery -A worker.jobs.celery_worker:app inspect ping -d worker2@$$(hostname) --timeout 5"]
      interval: 10s
      retries: 30

volumes:
  pgdata:
  redisdata:
