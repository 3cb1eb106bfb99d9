//! PIPER learner: networks, algorithms, replay with HER and the physics penalty.
//!
//! Not implemented yet (issues: learner, PIPER). The crate exists so the
//! dependency direction of `DESIGN.md` holds from the start.
