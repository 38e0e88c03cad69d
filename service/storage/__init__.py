"""Durable run state behind one small interface (see `base` for the contract)."""

from service.storage.base import (
    EpochRecord,
    EvaluationRecord,
    RunRecord,
    RunTransaction,
    Storage,
    TransitionRecord,
)
from service.storage.sql import SqlStorage


def open_storage(url: str, sqlite_synchronous: str = "NORMAL") -> Storage:
    """The storage for a database URL (sqlite:///path or postgresql://...)."""
    return SqlStorage(url, sqlite_synchronous=sqlite_synchronous)


__all__ = [
    "EpochRecord",
    "EvaluationRecord",
    "RunRecord",
    "RunTransaction",
    "SqlStorage",
    "Storage",
    "TransitionRecord",
    "open_storage",
]
