-- A screening: many files checked as one request, one job per file on the job queue.
CREATE TABLE screenings (
    id TEXT PRIMARY KEY,
    created_at TEXT NOT NULL,
    requester TEXT,
    files BIGINT NOT NULL
);
-- A job of a screening: which, its file's name and place in it, and its summary row
-- (service::screening::Outcome as JSON) once final.
ALTER TABLE jobs ADD COLUMN screening_id TEXT;
ALTER TABLE jobs ADD COLUMN name TEXT;
ALTER TABLE jobs ADD COLUMN position BIGINT;
ALTER TABLE jobs ADD COLUMN outcome TEXT;
CREATE INDEX jobs_by_screening ON jobs (screening_id, position);
-- A running job's fraction done as last shown: it never goes back, though the work known
-- grows (the advice's checks) or a job taken back from a stopped replica starts again.
ALTER TABLE jobs ADD COLUMN progress DOUBLE PRECISION;
-- What a recorded verdict covers (certified: every instant; samples), for the listing.
ALTER TABLE records ADD COLUMN coverage TEXT;
