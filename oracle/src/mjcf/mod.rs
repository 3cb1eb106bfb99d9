//! MuJoCo MJCF front end: `<include>`, `<default>` classes, `<frame>`s,
//! every orientation form, inertia from geoms, and MuJoCo's numbering.
//!
//! Supported and modelled: `compiler` (angle, eulerseq, inertiafromgeom,
//! autolimits; meshdir/assetdir accepted), `option` (timestep, gravity, the
//! gravity/spring/damper flags), `default`, `include`, `worldbody`, `body`,
//! `frame`, `joint` (hinge, slide, ball, free), `freejoint`, `inertial`
//! (diaginertia, fullinertia), `geom` (primitives with size/fromto, mass or
//! density; meshes kept by name), `site`, `actuator` (motor, position,
//! velocity, general with a joint transmission), `equality` (weld, connect,
//! joint), `contact/exclude`, mocap bodies. Purely visual elements (cameras,
//! lights, textures, materials, visual, statistic, sensors, keyframes) are
//! accepted and ignored. Anything else that would change the dynamics is an
//! error naming the element and its line.

mod attrs;
mod compile;
mod defaults;
pub(crate) mod geom_inertia;
mod schema;
mod tree;

use crate::error::Result;
use crate::model::Model;
use std::path::Path;
use std::sync::Arc;

/// Reads and compiles the MJCF file `path` (includes resolve relative to its directory).
pub fn load(path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    let root = tree::load(path)?;
    compile::compile(&root, Arc::new(path.to_path_buf()))
}

/// Compiles MJCF text; `path` names it in errors, and includes resolve
/// relative to `path`'s directory.
pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    let dir = path.parent().unwrap_or(Path::new("."));
    let root = tree::parse_text(text, path, dir)?;
    compile::compile(&root, Arc::new(path.to_path_buf()))
}
