-- A record names the check as its caller did (label) and the file its trajectory came from.
ALTER TABLE records ADD COLUMN label TEXT;
ALTER TABLE records ADD COLUMN file_name TEXT;
CREATE INDEX records_by_label ON records (label, created_at);
