//! Record and replay (stub).
