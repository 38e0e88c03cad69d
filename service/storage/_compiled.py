"""SQLAlchemy statements compiled once and run straight on the DBAPI cursor.

The report path runs a handful of fixed statements per call. Through SQLAlchemy's
execution machinery that cost ~640 us per transaction here, against ~110 us for the same
statements on the bare sqlite3 driver. This module keeps SQLAlchemy for what it is good
at (the schema, the dialect's SQL and the column types' own value conversions, so rows
stay in exactly the format SQLAlchemy reads) and skips the rest on the hot path.
"""

from collections.abc import Sequence
from typing import Any

from sqlalchemy import Table
from sqlalchemy.engine import Dialect
from sqlalchemy.sql import ClauseElement


class CompiledStatement:
    """One statement for one dialect: SQL text, parameter order and value converters."""

    def __init__(
        self,
        statement: ClauseElement,
        table: Table,
        dialect: Dialect,
        column_keys: Sequence[str] | None = None,
    ) -> None:
        compiled = statement.compile(
            dialect=dialect, column_keys=list(column_keys) if column_keys is not None else None
        )
        self.sql = compiled.string
        self.order: list[str] | None = list(compiled.positiontup) if compiled.positional else None
        self._bind = {
            column.name: processor
            for column in table.c
            if (processor := column.type.dialect_impl(dialect).bind_processor(dialect)) is not None
        }
        self._dialect = dialect
        self._types = {column.name: column.type.dialect_impl(dialect) for column in table.c}
        # Result converters depend on the driver's type code of each result column (psycopg
        # reports OIDs, sqlite3 None), so they are built from the first cursor description.
        self._result: dict[str, Any] | None = None

    def params(self, values: dict[str, Any]) -> Sequence[Any] | dict[str, Any]:
        converted = {
            key: (processor(value) if (processor := self._bind.get(key)) else value)
            for key, value in values.items()
        }
        return [converted[name] for name in self.order] if self.order is not None else converted

    def execute(self, cursor: Any, values: dict[str, Any]) -> Any:
        cursor.execute(self.sql, self.params(values))
        return cursor

    def fetch_one(self, cursor: Any, values: dict[str, Any]) -> dict[str, Any] | None:
        """The first row as a dict of Python values, or None."""
        self.execute(cursor, values)
        row = cursor.fetchone()
        if row is None:
            return None
        names = [column[0] for column in cursor.description]
        if self._result is None:
            self._result = {
                column[0]: processor
                for column in cursor.description
                if column[0] in self._types
                and (processor := self._types[column[0]].result_processor(self._dialect, column[1]))
                is not None
            }
        return {
            name: (processor(value) if (processor := self._result.get(name)) else value)
            for name, value in zip(names, row, strict=True)
        }
