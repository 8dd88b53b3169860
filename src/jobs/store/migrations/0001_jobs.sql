-- Jobs and the rasters of reachability jobs, as the SQLite store keeps them.
-- Ids compare bytewise (COLLATE "C"), as in SQLite, so that list cursors
-- `(created_ms, id)` order the same in both stores.
CREATE TABLE jobs (
    id           TEXT COLLATE "C" PRIMARY KEY,
    owner        TEXT NOT NULL,
    status       TEXT NOT NULL,
    priority     BIGINT NOT NULL,
    created_ms   BIGINT NOT NULL,
    started_ms   BIGINT,
    finished_ms  BIGINT,
    deadline_ms  BIGINT,
    request      TEXT NOT NULL,
    result       TEXT,
    error        TEXT,
    terrain_id   TEXT NOT NULL,
    algorithm    TEXT NOT NULL,
    idem_key     TEXT,
    idem_hash    TEXT
);
CREATE INDEX jobs_owner_created ON jobs (owner, created_ms, id);
-- Only unfinished rows: the claim and recovery scans stay small however many
-- finished jobs the TTL keeps.
CREATE INDEX jobs_unfinished ON jobs (priority DESC, created_ms, id)
    WHERE status IN ('queued', 'running');
CREATE INDEX jobs_finished ON jobs (finished_ms) WHERE finished_ms IS NOT NULL;
CREATE UNIQUE INDEX jobs_idem ON jobs (owner, idem_key) WHERE idem_key IS NOT NULL;
CREATE TABLE rasters (
    job_id     TEXT COLLATE "C" PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    rows       BIGINT NOT NULL,
    cols       BIGINT NOT NULL,
    cost       BYTEA NOT NULL,
    from_codes BYTEA NOT NULL
);
