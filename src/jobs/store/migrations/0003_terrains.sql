-- Stored terrains, the keys that may use each, and the layers each key uploaded
-- for it: shared by every replica on the database. A terrain is its content
-- (the id is derived from it, and derived again on load to catch damage);
-- heights are f64 little-endian, row 0 (south) first, as `format` says.
CREATE TABLE terrains (
    id         TEXT COLLATE "C" PRIMARY KEY,
    format     TEXT NOT NULL,
    rows       BIGINT NOT NULL,
    cols       BIGINT NOT NULL,
    cell_size  DOUBLE PRECISION NOT NULL,
    origin_x   DOUBLE PRECISION NOT NULL,
    origin_y   DOUBLE PRECISION NOT NULL,
    crs        JSONB,
    heights    BYTEA NOT NULL,
    created_at TIMESTAMPTZ NOT NULL DEFAULT now()
);
-- A terrain goes with its last owner (one transaction: `store/terrain_pg.rs`).
CREATE TABLE terrain_owners (
    terrain_id TEXT COLLATE "C" NOT NULL REFERENCES terrains (id) ON DELETE CASCADE,
    owner      TEXT NOT NULL,
    granted_at TIMESTAMPTZ NOT NULL DEFAULT now(),
    PRIMARY KEY (terrain_id, owner)
);
-- An owner's layers go with its access; names compare bytewise, as file names do.
CREATE TABLE layers (
    terrain_id  TEXT COLLATE "C" NOT NULL,
    owner       TEXT NOT NULL,
    name        TEXT COLLATE "C" NOT NULL,
    info        JSONB NOT NULL,
    cell_values BYTEA NOT NULL,
    PRIMARY KEY (terrain_id, owner, name),
    FOREIGN KEY (terrain_id, owner) REFERENCES terrain_owners (terrain_id, owner) ON DELETE CASCADE
);
