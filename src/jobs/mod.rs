//! Durable fleet batch jobs: a lease-based queue in the database.
