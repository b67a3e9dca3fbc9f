//! End-to-end test helpers shared by the integration tests in `tests/tests`.
