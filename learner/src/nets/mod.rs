//! burn networks and parameter utilities.

pub mod bn_critic;
pub mod critic;
pub mod mlp;
pub mod params;
pub mod policy;

use burn::prelude::Device;
use std::sync::Mutex;

static INIT: Mutex<()> = Mutex::new(());

/// Runs `build` with burn's process-global generator seeded with `seed`,
/// holding a process-wide lock so that concurrent builders (threads, tests
/// run in parallel) cannot interleave their draws. `build` must initialise
/// every parameter it creates before returning (burn draws lazily, at first
/// use; `params::flat_params` touches them all).
pub fn seeded_init<T>(device: &Device, seed: u64, build: impl FnOnce() -> T) -> T {
    let _guard = INIT.lock().unwrap_or_else(|e| e.into_inner());
    device.seed(seed);
    build()
}
