"""SQL storage of jobs, plans, cache entries and API keys (SQLAlchemy 2; SQLite by default, PostgreSQL)."""
