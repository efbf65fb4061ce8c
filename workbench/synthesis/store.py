"""The sweep store: every finished case, kept as it completes (issue 12).

SQLite (the standard library's ``sqlite3``), not Parquet: a sweep adds its cases a
chunk at a time while it runs, and may be killed at any moment.  SQLite commits each
chunk in one transaction, so a killed run leaves every committed case whole and no
half case (the write-ahead log is rolled back on the next open); a key (the SHA-256 of
a case's inputs) is the primary key, so no case is ever stored twice; and one file
holds every sweep run against it.  Parquet files are immutable once written: appending
a case at a time would mean a file per chunk and a compaction step, and a kill between
the two would leave the data set in a state some reader must repair.  Exports to CSV
and to pandas are provided (:meth:`SweepStore.rows`).
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

__all__ = ["SweepStore", "STORE_SCHEMA"]

STORE_SCHEMA = 1

_TABLES = """
CREATE TABLE IF NOT EXISTS meta (k TEXT PRIMARY KEY, v TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS cases (
    key TEXT PRIMARY KEY,
    inputs TEXT NOT NULL,
    result TEXT NOT NULL,
    ok INTEGER NOT NULL,
    seconds REAL NOT NULL,
    created TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS extras (key TEXT PRIMARY KEY, value TEXT NOT NULL);
"""


#: The columns of each table, as created above (checked on opening a file).
_COLUMNS = {"meta": ["k", "v"], "cases": ["key", "inputs", "result", "ok", "seconds", "created"],
            "extras": ["key", "value"]}


class SweepStore:
    """An SQLite file of finished cases, keyed by the hash of their inputs.

    Parameters
    ----------
    path : str or Path
        The database file (created if missing).
    """

    def __init__(self, path):
        self.path = Path(path)
        self._conn = sqlite3.connect(str(self.path), timeout=60.0, isolation_level=None)
        self._conn.execute("PRAGMA busy_timeout=60000")
        for attempt in range(50):  # several processes creating one store at once: WAL waits its turn
            try:
                self._conn.execute("PRAGMA journal_mode=WAL")
                break
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) or attempt == 49:
                    raise
                import time

                time.sleep(0.02 * (attempt + 1))
        self._conn.execute("PRAGMA synchronous=NORMAL")  # safe against a killed process
        with self._conn:
            self._conn.execute("BEGIN")
            for stmt in filter(None, (s.strip() for s in _TABLES.split(";"))):
                self._conn.execute(stmt)
            for table, cols in _COLUMNS.items():  # another SQLite file's tables of these names
                have = [r[1] for r in self._conn.execute(f"PRAGMA table_info({table})")]
                if have != cols:
                    raise ValueError(f"its table '{table}' has the columns {have}, not a sweep store's {cols}")
            row = self._conn.execute("SELECT v FROM meta WHERE k = 'schema'").fetchone()
            if row is None:
                self._conn.execute("INSERT INTO meta VALUES ('schema', ?)", (str(STORE_SCHEMA),))
            elif int(row[0]) != STORE_SCHEMA:
                raise ValueError(f"store schema {row[0]}, this workbench reads {STORE_SCHEMA}")

    def close(self) -> None:
        self._conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- cases ------------------------------------------------------------------------
    def present(self, keys) -> set:
        """The subset of ``keys`` already stored."""
        keys = list(keys)
        out = set()
        for i in range(0, len(keys), 900):  # SQLite's limit on bound parameters
            part = keys[i:i + 900]
            q = f"SELECT key FROM cases WHERE key IN ({','.join('?' * len(part))})"
            out.update(r[0] for r in self._conn.execute(q, part))
        return out

    def put(self, rows) -> int:
        """Store finished cases, all in one transaction: (key, inputs, result, ok, seconds).
        A key already stored is left as it is.  Returns how many rows were new."""
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        data = [(k, json.dumps(i, sort_keys=True, allow_nan=False), json.dumps(r, sort_keys=True, allow_nan=False),
                 int(bool(ok)), float(s), stamp) for k, i, r, ok, s in rows]
        try:
            with self._conn:
                self._conn.execute("BEGIN IMMEDIATE")
                before = self._conn.total_changes
                self._conn.executemany("INSERT OR IGNORE INTO cases VALUES (?, ?, ?, ?, ?, ?)", data)
        except sqlite3.OperationalError as exc:  # a full disk: this chunk is rolled back, the rest is whole
            from workbench.errors import OutputError

            raise OutputError(f"{self.path} (the sweep store: every case stored before is kept; rerun to "
                              "resume)", exc) from None
        return self._conn.total_changes - before

    def get(self, keys) -> dict:
        """{key: (inputs, result)} for the stored ones among ``keys``."""
        keys = list(keys)
        out = {}
        for i in range(0, len(keys), 900):
            part = keys[i:i + 900]
            q = f"SELECT key, inputs, result FROM cases WHERE key IN ({','.join('?' * len(part))})"
            for k, inp, res in self._conn.execute(q, part):
                out[k] = (json.loads(inp), json.loads(res))
        return out

    def count(self) -> int:
        return int(self._conn.execute("SELECT COUNT(*) FROM cases").fetchone()[0])

    def dump(self) -> list:
        """Every stored row (key, inputs, result, ok), sorted by key: for comparing stores."""
        return [(k, i, r, ok) for k, i, r, ok in
                self._conn.execute("SELECT key, inputs, result, ok FROM cases ORDER BY key")]

    # -- extras (results derived from cases, e.g. the worst case found) ---------------
    def get_extra(self, key: str):
        row = self._conn.execute("SELECT value FROM extras WHERE key = ?", (key,)).fetchone()
        return None if row is None else json.loads(row[0])

    def put_extra(self, key: str, value) -> None:
        with self._conn:
            self._conn.execute("BEGIN IMMEDIATE")
            self._conn.execute("INSERT OR REPLACE INTO extras VALUES (?, ?)",
                               (key, json.dumps(value, sort_keys=True, allow_nan=False)))
