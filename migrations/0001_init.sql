-- hexguard's one schema, written for both SQLite and PostgreSQL (TEXT, BIGINT, DOUBLE
-- PRECISION only; times are RFC 3339 UTC text, which sorts as time does; ids are UUIDs).

-- Registered platform and payload descriptions: immutable revisions 1, 2, ... per name.
CREATE TABLE descriptions (
    kind TEXT NOT NULL,
    name TEXT NOT NULL,
    revision BIGINT NOT NULL,
    sha256 TEXT NOT NULL,
    description TEXT NOT NULL,
    created_at TEXT NOT NULL,
    created_by TEXT,
    PRIMARY KEY (kind, name, revision)
);

-- Retired names: their revisions stay readable (records refer to them); a new PUT revives.
CREATE TABLE retired (
    kind TEXT NOT NULL,
    name TEXT NOT NULL,
    retired_at TEXT NOT NULL,
    PRIMARY KEY (kind, name)
);

-- One row per recorded screening.
CREATE TABLE records (
    id TEXT PRIMARY KEY,
    created_at TEXT NOT NULL,
    requester TEXT,
    platform TEXT NOT NULL,
    platform_revision BIGINT,
    platform_sha256 TEXT NOT NULL,
    payload TEXT,
    payload_revision BIGINT,
    payload_sha256 TEXT,
    trajectory_sha256 TEXT NOT NULL,
    duration_s DOUBLE PRECISION NOT NULL,
    options TEXT NOT NULL,
    verdict TEXT NOT NULL,
    summary TEXT NOT NULL,
    violation_count BIGINT NOT NULL,
    report TEXT NOT NULL,
    job_id TEXT
);
CREATE INDEX records_by_time ON records (created_at);
CREATE INDEX records_by_platform ON records (platform, created_at);

-- Check jobs: queued -> running -> done | failed | cancelled.
CREATE TABLE jobs (
    id TEXT PRIMARY KEY,
    created_at TEXT NOT NULL,
    requester TEXT,
    state TEXT NOT NULL,
    request TEXT NOT NULL,
    record BIGINT NOT NULL,
    claimed_by TEXT,
    heartbeat_at TEXT,
    started_at TEXT,
    finished_at TEXT,
    done_units BIGINT NOT NULL,
    total_units BIGINT NOT NULL,
    attempts BIGINT NOT NULL,
    result TEXT,
    problem TEXT
);
CREATE INDEX jobs_by_state ON jobs (state, created_at);
