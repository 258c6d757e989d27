-- A rerun: a screening made again from another's files (after a platform or payload
-- revision), one call.
ALTER TABLE screenings ADD COLUMN rerun_of TEXT;
-- What a done job's report rests on besides its request (the build that ran it and the
-- revisions it resolved, as JSON): a rerun's file on the same basis takes its result.
ALTER TABLE jobs ADD COLUMN basis TEXT;
-- The job whose result a rerun's file took (its request is the same).
ALTER TABLE jobs ADD COLUMN reused_from TEXT;
