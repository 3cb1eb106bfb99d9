//! Preset resolution: learner defaults ← the task's preset table
//! (`deploy/presets/<task>.toml`, `[<algo>]` or `[<algo>-<variant>]`) ← a
//! user TOML file ← command-line flags. Unknown keys are errors at every
//! layer.

use anyhow::{Context, Result, anyhow, bail};
use piper_learner::config::{Algo, TrainConfig};
use std::path::Path;

const REACH: &str = include_str!("../../presets/reach.toml");
const PUSH: &str = include_str!("../../presets/push.toml");
const SLIDE: &str = include_str!("../../presets/slide.toml");
const PICK_AND_PLACE: &str = include_str!("../../presets/pick_and_place.toml");

/// The preset file of a task id (`FetchPush-v4`, `FetchReachDense-v4`, …).
fn preset_file(task: &str) -> Result<(&'static str, &'static str)> {
    let t = task.to_ascii_lowercase();
    let name = t.split('-').next().unwrap_or("").trim_end_matches("dense");
    Ok(match name {
        "fetchreach" => ("presets/reach.toml", REACH),
        "fetchpush" => ("presets/push.toml", PUSH),
        "fetchslide" => ("presets/slide.toml", SLIDE),
        "fetchpickandplace" => ("presets/pick_and_place.toml", PICK_AND_PLACE),
        _ => bail!(
            "no presets for task '{task}' (FetchReach, FetchPush, FetchSlide, FetchPickAndPlace)"
        ),
    })
}

/// Merges TOML table `over` into `base` (tables recursively, values replaced).
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// The configuration for `task` × `algo` with `preset` (`zoo`, `reduced`,
/// or a path to a TOML file laid over the zoo preset).
pub fn resolve(task: &str, algo: Algo, preset: &str) -> Result<TrainConfig> {
    let (file, text) = preset_file(task)?;
    let tables: toml::Table = toml::from_str(text).with_context(|| format!("embedded {file}"))?;
    let mut merged = toml::Table::new();
    let section = |name: &str| -> Option<toml::Table> {
        tables.get(name).and_then(|v| v.as_table()).cloned()
    };
    if let Some(t) = section(algo.name()) {
        merge(&mut merged, t);
    }
    match preset {
        "zoo" => {}
        "reduced" => {
            if let Some(t) = section(&format!("{}-reduced", algo.name())) {
                merge(&mut merged, t);
            }
        }
        path => {
            let p = Path::new(path);
            let text = std::fs::read_to_string(p).map_err(|e| {
                anyhow!("--preset {path}: not zoo, reduced or a readable file ({e})")
            })?;
            let user: toml::Table = toml::from_str(&text).map_err(|e| anyhow!("{path}: {e}"))?;
            // Keys and types checked on the file itself, so that an error
            // points at its own line (the merged text below has others).
            if let Err(e) = toml::from_str::<TrainConfig>(&text) {
                bail!("{path}: {e}");
            }
            merge(&mut merged, user);
        }
    }
    let mut run = merged
        .remove("run")
        .and_then(|v| v.as_table().cloned())
        .unwrap_or_default();
    run.insert("task".into(), toml::Value::String(task.to_string()));
    run.insert("algo".into(), toml::Value::String(algo.name().to_string()));
    merged.insert("run".into(), toml::Value::Table(run));
    let text = toml::to_string(&merged).context("preset")?;
    let source = if matches!(preset, "zoo" | "reduced") {
        format!(
            "{file} [{}{}]",
            algo.name(),
            if preset == "reduced" { "-reduced" } else { "" }
        )
    } else {
        preset.to_string()
    };
    Ok(TrainConfig::from_toml(&text, &source)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_embedded_preset_parses() {
        for task in [
            "FetchReach-v4",
            "FetchPush-v4",
            "FetchSlide-v4",
            "FetchPickAndPlace-v4",
        ] {
            for algo in Algo::ALL {
                for preset in ["zoo", "reduced"] {
                    let c = resolve(task, algo, preset).expect("parses");
                    assert_eq!(c.run.algo, algo);
                    assert_eq!(c.run.task, task);
                }
            }
        }
        let push = resolve("FetchPush-v4", Algo::Tqc, "zoo").expect("push");
        assert_eq!(push.off_policy.batch_size, 2048);
        assert_eq!(push.net.critic_hidden, vec![512, 512, 512]);
        assert_eq!(push.off_policy.tau, 0.05);
        assert_eq!(push.run.steps, 1_000_000);
        let slide = resolve("FetchSlide-v4", Algo::Tqc, "zoo").expect("slide");
        assert_eq!(slide.run.steps, 3_000_000);
        let reach = resolve("FetchReachDense-v4", Algo::Sac, "zoo").expect("reach");
        assert_eq!(reach.run.steps, 20_000);
        assert_eq!(reach.off_policy.batch_size, 256);
    }

    #[test]
    fn the_push_crossq_preset_is_the_recipe_of_its_results() {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../docs/results/push_crossq_goal_error.toml"
        );
        let recipe = resolve("FetchPush-v4", Algo::Crossq, file).expect("recipe");
        let preset = resolve("FetchPush-v4", Algo::Crossq, "reduced").expect("preset");
        assert_eq!(preset, recipe);
        assert_eq!(preset.off_policy.energy_share, 0.5);
        assert!(preset.net.goal_error);
        assert_eq!(preset.off_policy.demo_share, 0.0);
    }

    #[test]
    fn the_grasped_pick_recipe_is_the_reduced_preset_with_grasped_starts() {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../docs/results/pick_crossq_grasped.toml"
        );
        let task = "FetchPickAndPlace-v4";
        let mut recipe = resolve(task, Algo::Crossq, file).expect("recipe");
        let preset = resolve(task, Algo::Crossq, "reduced").expect("preset");
        assert_eq!(recipe.off_policy.grasped_share, 0.5);
        assert_eq!(preset.off_policy.grasped_share, 0.0);
        recipe.off_policy.grasped_share = 0.0;
        assert_eq!(preset, recipe);
    }

    #[test]
    fn user_files_with_unknown_keys_are_errors() {
        let dir = std::env::temp_dir().join(format!("piper-preset-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let f = dir.join("mine.toml");
        std::fs::write(&f, "# mine\n\n[off_policy]\nbatchsize = 3\n").expect("write");
        let err =
            resolve("FetchReach-v4", Algo::Sac, &f.display().to_string()).expect_err("unknown key");
        let msg = format!("{err:#}");
        assert!(msg.contains("batchsize") && msg.contains("line 4"), "{msg}");
        std::fs::write(&f, "[off_policy]\nbatch_size = 3\n").expect("write");
        let ok = resolve("FetchReach-v4", Algo::Sac, &f.display().to_string()).expect("ok");
        assert_eq!(ok.off_policy.batch_size, 3);
        assert!(resolve("FetchReach-v4", Algo::Sac, "/no/such.toml").is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
