//! Where the learner's tensors live: `net.device = "cpu"` (burn's `flex`
//! backend; the default, and the only backend CI and the README's commands
//! build) or `"gpu"` (burn's `wgpu` backend: Vulkan, Metal or DX12, in a
//! build with `--features gpu`).
//!
//! The rest of the crate names no backend: every network, optimiser and
//! batch is created on the [`burn::prelude::Device`] [`open`] returns.
//! Random draws are host-side ([`crate::noise`]), so a checkpoint written on
//! one device continues on the other with the same replay and noise.

use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// The compute device of a run (`[net] device`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ComputeDevice {
    /// burn's `flex` CPU backend, single-threaded.
    #[default]
    Cpu,
    /// burn's `wgpu` backend on the best adapter wgpu finds
    /// (`CUBECL_WGPU_DEFAULT_DEVICE` overrides the choice).
    Gpu,
}

/// Whether this build has the GPU backend (`--features gpu`).
pub const GPU_BUILT: bool = cfg!(feature = "gpu");

/// What a build without the GPU backend says of `net.device = "gpu"`.
pub const NOT_BUILT: &str = "\"gpu\" needs a binary built with `cargo build --release --features gpu` \
     (or set net.device = \"cpu\")";

/// A device that cannot be opened.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DeviceError {
    /// `gpu` asked of a build without the feature.
    #[error("net.device: {NOT_BUILT}")]
    NotBuilt,
    /// The wgpu runtime found no adapter or could not start on it.
    #[error("net.device = \"gpu\": no usable GPU adapter: {0}")]
    NoAdapter(String),
}

/// The burn device for `kind`. The GPU runtime is initialised once per
/// process; later calls return the same device (or the same error).
pub fn open(kind: ComputeDevice) -> Result<Device, DeviceError> {
    match kind {
        ComputeDevice::Cpu => Ok(Device::flex()),
        ComputeDevice::Gpu => gpu(),
    }
}

#[cfg(feature = "gpu")]
fn gpu() -> Result<Device, DeviceError> {
    use std::sync::OnceLock;
    static GPU: OnceLock<Result<Device, DeviceError>> = OnceLock::new();
    GPU.get_or_init(|| {
        Device::wgpu_options()
            .init()
            .map_err(|e| DeviceError::NoAdapter(e.to_string()))
    })
    .clone()
}

#[cfg(not(feature = "gpu"))]
fn gpu() -> Result<Device, DeviceError> {
    Err(DeviceError::NotBuilt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_a_missing_backend_is_named() {
        #[derive(Deserialize)]
        struct T {
            device: ComputeDevice,
        }
        for (name, kind) in [("cpu", ComputeDevice::Cpu), ("gpu", ComputeDevice::Gpu)] {
            let t: T = toml::from_str(&format!("device = \"{name}\"")).expect("parses");
            assert_eq!(t.device, kind);
        }
        assert!(toml::from_str::<T>("device = \"tpu\"").is_err());
        assert!(open(ComputeDevice::Cpu).is_ok());
        if !GPU_BUILT {
            let err = open(ComputeDevice::Gpu).expect_err("not built");
            assert_eq!(err, DeviceError::NotBuilt);
            assert!(err.to_string().contains("--features gpu"), "{err}");
        }
    }
}
