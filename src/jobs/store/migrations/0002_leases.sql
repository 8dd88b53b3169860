-- Claiming across replicas: the node that runs a job, its lease (a token the
-- finisher must still hold, and when it runs out), a cancel asked for from
-- another replica, and the progress its runner last wrote.
ALTER TABLE jobs
    ADD COLUMN node TEXT,
    ADD COLUMN lease_token TEXT,
    ADD COLUMN lease_until TIMESTAMPTZ,
    ADD COLUMN cancel_requested BOOLEAN NOT NULL DEFAULT false,
    ADD COLUMN progress BIGINT;
-- Owner fairness: owners take turns, the one served longest ago first.
CREATE SEQUENCE owner_turn_seq;
CREATE TABLE owner_turns (
    owner  TEXT PRIMARY KEY,
    served BIGINT NOT NULL
);
