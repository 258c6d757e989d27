-- One row per replica, written by /readyz to learn whether a write would be committed now.
CREATE TABLE storage_probe (
    replica TEXT PRIMARY KEY,
    at TEXT NOT NULL,
    pad TEXT NOT NULL
);
