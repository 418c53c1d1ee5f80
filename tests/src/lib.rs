//! Workspace-level integration and property tests live in `tests/tests/`; this library
//! holds what they share: random problem generators with known answers.

pub mod planted;
pub mod miqp_gen;
