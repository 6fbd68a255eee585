//! Persistence on sqlx: SQLite by default, PostgreSQL by URL.
