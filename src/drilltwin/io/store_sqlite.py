"""SQLite backend of the store: one file, WAL journal with synchronous=FULL (each commit
fsyncs the WAL, so an acknowledged flush survives a crash or power loss), one transaction per
flush written with a single executemany, samples in a WITHOUT ROWID table clustered on
(series_id, idx). Several processes may open the same file; writers queue (busy timeout).
A new file is created with mode 0600 (SQLite gives its WAL and shared-memory files the same).
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .store import SCHEMA, UPSERT_SAMPLES, Store


class SQLiteStore(Store):
    """The store in the SQLite file `path` (":memory:" for a private in-memory store)."""

    def __init__(self, path: str, busy_timeout_s: float = 30.0):
        if path != ":memory:":
            folder = Path(path).expanduser().absolute().parent
            if not folder.is_dir():
                raise FileNotFoundError(f"SQLite store {path!r}: folder {str(folder)!r} does not exist")
            os.close(os.open(path, os.O_WRONLY | os.O_CREAT, 0o600))     # an existing file keeps its mode
        self.path = path
        conn = sqlite3.connect(path, timeout=busy_timeout_s, isolation_level=None)  # we BEGIN/COMMIT
        mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if mode != "wal" and path != ":memory:":
            conn.close()
            raise RuntimeError(f"SQLite store {path!r}: cannot switch to WAL journal (got {mode!r})")
        conn.execute("PRAGMA synchronous = FULL")
        conn.execute("PRAGMA foreign_keys = ON")
        super().__init__(conn)

    def _create_schema(self) -> None:
        with self._transaction():
            for statement in SCHEMA.format(id="INTEGER PRIMARY KEY", clustered=" WITHOUT ROWID").split(";"):
                if statement.strip():
                    self._conn.execute(statement)

    @contextmanager
    def _transaction(self) -> Iterator[None]:
        self._conn.execute("BEGIN IMMEDIATE")     # take the write lock now: no upgrade deadlock
        try:
            yield
            self._conn.execute("COMMIT")
        except BaseException:
            if self._conn.in_transaction:
                self._conn.execute("ROLLBACK")
            raise

    def _write_samples(self, rows: list[tuple[int, float, float]]) -> None:
        with self._transaction():
            self._conn.executemany(f"INSERT INTO samples (series_id, idx, value) VALUES (?, ?, ?) {UPSERT_SAMPLES}",
                                   rows)
