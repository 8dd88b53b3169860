-- Compact results (issue 23): a finished job's result is kept as zstd bytes
-- behind a format byte (src/jobs/store/compact.rs) in result_z. Rows written
-- before keep their JSON text in result and read as they were, until the TTL
-- takes them; no row is rewritten here, so the migration takes no time however
-- many jobs the table holds. EXTERNAL: a large value goes out of line without
-- TOAST's own pglz pass, which would only spend time on compressed bytes.
ALTER TABLE jobs ADD COLUMN result_z BYTEA;
ALTER TABLE jobs ALTER COLUMN result_z SET STORAGE EXTERNAL;
