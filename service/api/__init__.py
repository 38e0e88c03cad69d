"""The REST transport (FastAPI)."""
