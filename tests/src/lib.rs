//! Shared helpers of the workspace integration tests (the tests live in `tests/tests/`).
