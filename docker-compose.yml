# For users of the project (no Docker engine runs in our own CI): PostgreSQL, Redis, the offline LLM stand-in,
# the service and two Celery workers. Point MECO_LLM_BASE_URL (and MECO_LLM_API_KEY) at a real endpoint to
# plan with an LLM, e.g. https://api.deepseek.com with MECO_LLM_MODEL=deepseek-chat. The first start prints an admin key in the api's log;
# make more with `docker compose exec api meco keys create --role submit`.
x-meco: &meco
  build: .
  environment:
    MECO_DATABASE_URL: postgresql+psycopg://meco:meco@postgres:5432/meco
    MECO_REDIS_URL: redis://redis:6379/0
    MECO_LLM_BASE_URL: ${MECO_LLM_BASE_URL:-http://standin:8800/v1}
    MECO_LLM_MODEL: ${MECO_LLM_MODEL:-meco-standin}  # the stand-in's name; deepseek-chat with api.deepseek.com
    MECO_LLM_API_KEY: ${MECO_LLM_API_KEY:-}
    MUJOCO_GL: egl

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

  standin:
    <<: *meco
    command: ["meco", "standin-llm", "--host", "0.0.0.0", "--port", "8800"]

  api:
    <<: *meco
    command: ["meco", "serve", "--host", "0.0.0.0", "--port", "8000"]
    ports:
      - "8000:8000"
    depends_on:
      postgres: {condition: service_healthy}
      redis: {condition: service_healthy}
    healthcheck:
      test: ["CMD", "python", "-c", "import httpx; httpx.get('http://127.0.0.1:8000/healthz').raise_for_status()"]
      interval: 3s
      retries: 40

  worker1:
    <<: *meco
    command: ["meco", "worker", "--concurrency", "2", "--name", "worker1@%h"]
    depends_on:
      api: {condition: service_healthy}

  worker2:
    <<: *meco
    command: ["meco", "worker", "--concurrency", "2", "--name", "worker2@%h"]
    depends_on:
      api: {condition: service_healthy}

volumes:
  pgdata:
  redisdata:
