//! The run directory's checkpoint, one format and one write protocol for
//! both trainers (in-process and distributed): `checkpoint/` holds the
//! learner's files and `trainer.json` (the trainer's state).
//!
//! A write goes into `checkpoint.tmp`; then the previous `checkpoint` is
//! moved to `checkpoint.old`, the new one into place, and the old one
//! removed. A crash at any point leaves a complete checkpoint: `checkpoint`,
//! or `checkpoint.old` during the swap, which [`dir_to_load`] falls back to.

use anyhow::{Context, Result};
use piper_learner::learner::Learner;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Writes `out/checkpoint` from `learner` and the trainer's `state`.
pub fn write(out: &Path, learner: &Learner, state: &impl Serialize) -> Result<PathBuf> {
    let tmp = out.join("checkpoint.tmp");
    let dst = out.join("checkpoint");
    let old = out.join("checkpoint.old");
    // A stale .tmp is always garbage; .old only when `checkpoint` is
    // complete (otherwise .old is the one complete checkpoint left).
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).with_context(|| format!("clear {}", tmp.display()))?;
    }
    if old.exists() && dst.exists() {
        std::fs::remove_dir_all(&old).with_context(|| format!("clear {}", old.display()))?;
    }
    learner.save(&tmp)?;
    let path = tmp.join("trainer.json");
    std::fs::write(&path, serde_json::to_string(state)?)
        .with_context(|| format!("write {}", path.display()))?;
    if dst.exists() {
        std::fs::rename(&dst, &old).with_context(|| format!("move {}", dst.display()))?;
    }
    std::fs::rename(&tmp, &dst).with_context(|| format!("move {}", tmp.display()))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).with_context(|| format!("remove {}", old.display()))?;
    }
    Ok(dst)
}

/// The checkpoint to resume from: `out/checkpoint`, or `checkpoint.old` if a
/// crash hit the swap; `None` if there is neither.
pub fn dir_to_load(out: &Path) -> Option<PathBuf> {
    [out.join("checkpoint"), out.join("checkpoint.old")]
        .into_iter()
        .find(|d| d.join("trainer.json").exists())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crash_during_the_swap_leaves_the_old_checkpoint_to_resume() {
        let out = std::env::temp_dir().join(format!("piper-ckpt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(out.join("checkpoint.old")).expect("mkdir");
        std::fs::write(out.join("checkpoint.old/trainer.json"), "{}").expect("write");
        // The crash hit after `checkpoint` was moved aside: only .old (and
        // maybe a half-written .tmp) are left.
        std::fs::create_dir_all(out.join("checkpoint.tmp")).expect("mkdir");
        assert_eq!(dir_to_load(&out), Some(out.join("checkpoint.old")));
        std::fs::create_dir_all(out.join("checkpoint")).expect("mkdir");
        assert_eq!(
            dir_to_load(&out),
            Some(out.join("checkpoint.old")),
            "an empty checkpoint/ is not a checkpoint"
        );
        std::fs::write(out.join("checkpoint/trainer.json"), "{}").expect("write");
        assert_eq!(dir_to_load(&out), Some(out.join("checkpoint")));
        let _ = std::fs::remove_dir_all(&out);
    }
}
