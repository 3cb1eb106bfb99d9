//! Integration tests of PIPER across crates and processes live in `tests/`.
