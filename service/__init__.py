"""The HTTP edge of the MeCo planning service: FastAPI routes, schemas, auth, dashboard and metrics."""
