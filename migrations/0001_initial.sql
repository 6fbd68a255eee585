-- ecoroute schema, portable between SQLite and PostgreSQL (sqlx's Any driver):
-- only TEXT and BIGINT columns, timestamps as epoch milliseconds (BIGINT), ids made by
-- the application (uuid v4 as TEXT), JSON documents as TEXT. No BOOLEAN (SQLite has none),
-- no BLOB (PostgreSQL calls it BYTEA), no SERIAL/AUTOINCREMENT (they differ).

-- A fleet: everything below is scoped to one.
CREATE TABLE tenants (
    id TEXT PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    created_ms BIGINT NOT NULL
);

-- API keys: only the SHA-256 of the key is kept (hex). `key_prefix` is the first few
-- characters, enough for a person to tell keys apart, useless for authenticating.
CREATE TABLE api_keys (
    id TEXT PRIMARY KEY,
    tenant_id TEXT NOT NULL REFERENCES tenants (id) ON DELETE CASCADE,
    key_hash TEXT NOT NULL UNIQUE,
    key_prefix TEXT NOT NULL,
    created_ms BIGINT NOT NULL,
    revoked_ms BIGINT
);
CREATE INDEX api_keys_tenant ON api_keys (tenant_id);

-- Stored profiles: custom vehicle and driver parameters as JSON documents. `version`
-- starts at 1 and grows by one on every update (optimistic concurrency).
CREATE TABLE vehicles (
    id TEXT PRIMARY KEY,
    tenant_id TEXT NOT NULL REFERENCES tenants (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    document TEXT NOT NULL,
    version BIGINT NOT NULL,
    created_ms BIGINT NOT NULL,
    updated_ms BIGINT NOT NULL
);
CREATE INDEX vehicles_tenant ON vehicles (tenant_id, created_ms);

CREATE TABLE drivers (
    id TEXT PRIMARY KEY,
    tenant_id TEXT NOT NULL REFERENCES tenants (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    document TEXT NOT NULL,
    version BIGINT NOT NULL,
    created_ms BIGINT NOT NULL,
    updated_ms BIGINT NOT NULL
);
CREATE INDEX drivers_tenant ON drivers (tenant_id, created_ms);

-- Durable fleet jobs. status: queued | running | done | failed. A running job belongs to
-- `lease_owner` until `lease_expires_ms`; after that any worker may claim it again.
-- callback_status: none | pending | delivered | failed.
CREATE TABLE jobs (
    id TEXT PRIMARY KEY,
    tenant_id TEXT NOT NULL REFERENCES tenants (id) ON DELETE CASCADE,
    kind TEXT NOT NULL,
    request TEXT NOT NULL,
    status TEXT NOT NULL,
    items_total BIGINT NOT NULL,
    items_done BIGINT NOT NULL,
    lease_owner TEXT,
    lease_expires_ms BIGINT,
    attempts BIGINT NOT NULL,
    max_attempts BIGINT NOT NULL,
    error TEXT,
    callback_url TEXT,
    callback_status TEXT NOT NULL,
    callback_attempts BIGINT NOT NULL,
    callback_error TEXT,
    created_ms BIGINT NOT NULL,
    updated_ms BIGINT NOT NULL,
    started_ms BIGINT,
    finished_ms BIGINT
);
CREATE INDEX jobs_claim ON jobs (status, created_ms);
CREATE INDEX jobs_tenant ON jobs (tenant_id, created_ms);

-- One row per item of a job. The primary key makes a second write of the same item a
-- no-op (INSERT ... ON CONFLICT DO NOTHING), so a worker that re-runs an item after a
-- crash cannot duplicate it. Exactly one of `result` / `error` is set.
CREATE TABLE job_results (
    job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    idx BIGINT NOT NULL,
    result TEXT,
    error TEXT,
    created_ms BIGINT NOT NULL,
    PRIMARY KEY (job_id, idx)
);
