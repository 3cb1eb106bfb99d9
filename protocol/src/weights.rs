//! The weights message: a [`WeightsHeader`] followed by the policy's flat
//! `f32` vector (the layout of [`crate::policy`]), broadcast by the learner
//! to every actor.
//!
//! The header is the iceoryx2 *user header* of a `[f32]` slice sample, so it
//! is `#[repr(C)]`, fixed-size (72 bytes) and made of integers only. Codes are
//! stored as `u32`, never as Rust enums: a byte pattern read from shared
//! memory must not be able to form an invalid enum value. [`WeightsHeader::validate`]
//! is the boundary check an actor runs before it touches the payload.
//!
//! `policy_version` counts broadcasts of one learner. A restarted learner
//! starts again at 0, so actors compare versions with `!=`, never `>`.

use crate::policy::{PolicyKind, PolicySpec};

/// Layout version of [`WeightsHeader`]: bump whenever a field changes.
pub const WEIGHTS_LAYOUT_VERSION: u32 = 2;
/// Most hidden layers a header can describe.
pub const MAX_HIDDEN_LAYERS: usize = 4;
/// Largest accepted network input width.
pub const MAX_INPUT_DIM: u32 = 256;
/// Largest accepted action width (the transition record's `MAX_ACTION`).
pub const MAX_ACTION_DIM: u32 = crate::transition::MAX_ACTION as u32;
/// Largest accepted hidden layer width.
pub const MAX_HIDDEN_WIDTH: u32 = 4096;
/// Largest accepted parameter count (64 M floats, 256 MB).
pub const MAX_PARAM_COUNT: u64 = 1 << 26;

/// The training algorithm: what a run's configuration names (`sac`, `td3`,
/// `tqc`, `ppo`, `crossq`) and what produced a weights message (wire code of
/// [`WeightsHeader::algo`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum Algo {
    /// Soft actor–critic.
    Sac = 1,
    /// Twin delayed DDPG.
    Td3 = 2,
    /// Truncated quantile critics.
    Tqc = 3,
    /// Proximal policy optimisation.
    Ppo = 4,
    /// SAC with batch-normalised critics and no target networks (CrossQ).
    Crossq = 5,
}

impl Algo {
    /// Every algorithm, in wire-code order.
    pub const ALL: [Algo; 5] = [Algo::Sac, Algo::Td3, Algo::Tqc, Algo::Ppo, Algo::Crossq];

    /// From the wire code.
    pub fn from_code(code: u32) -> Option<Algo> {
        Algo::ALL.into_iter().find(|a| a.code() == code)
    }

    /// The kind of policy the algorithm trains and the actors run.
    pub fn policy_kind(self) -> PolicyKind {
        match self {
            Algo::Sac | Algo::Tqc | Algo::Crossq => PolicyKind::SquashedGaussian,
            Algo::Td3 => PolicyKind::Deterministic,
            Algo::Ppo => PolicyKind::Gaussian,
        }
    }

    /// The wire code.
    pub fn code(self) -> u32 {
        self as u32
    }

    /// Lower-case name (configuration files, command line, run names).
    pub fn name(self) -> &'static str {
        match self {
            Algo::Sac => "sac",
            Algo::Td3 => "td3",
            Algo::Tqc => "tqc",
            Algo::Ppo => "ppo",
            Algo::Crossq => "crossq",
        }
    }

    /// The name as the literature writes it (reports, figure legends).
    pub fn label(self) -> &'static str {
        match self {
            Algo::Sac => "SAC",
            Algo::Td3 => "TD3",
            Algo::Tqc => "TQC",
            Algo::Ppo => "PPO",
            Algo::Crossq => "CrossQ",
        }
    }
}

impl std::fmt::Display for Algo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algo {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let lower = s.to_ascii_lowercase();
        Algo::ALL
            .into_iter()
            .find(|a| a.name() == lower)
            .ok_or_else(|| {
                let names: Vec<&str> = Algo::ALL.iter().map(|a| a.name()).collect();
                format!("unknown algorithm '{lower}' ({})", names.join(", "))
            })
    }
}

/// User header of the weights message; the payload is `param_count` floats.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct WeightsHeader {
    /// [`WEIGHTS_LAYOUT_VERSION`] of the writer.
    pub layout_version: u32,
    /// [`Algo`] code.
    pub algo: u32,
    /// [`PolicyKind`] code: how the actor turns the network output into an action.
    pub kind: u32,
    /// Network input width (observation + goal, + goal error).
    pub input_dim: u32,
    /// 1: the input appends the goal error ([`PolicySpec::goal_error`]); 0: not.
    pub goal_error: u32,
    /// Action width.
    pub action_dim: u32,
    /// Number of used entries of `hidden`.
    pub n_hidden: u32,
    /// Hidden layer widths; entries from `n_hidden` on are 0.
    pub hidden: [u32; MAX_HIDDEN_LAYERS],
    /// Zero (keeps the `u64` fields aligned without implicit padding).
    pub reserved: u32,
    /// Length of the payload (`PolicySpec::flat_len`).
    pub param_count: u64,
    /// [`layout_hash`] of (kind, dims, hidden).
    pub layout_hash: u64,
    /// Broadcast counter of the learner (compare with `!=`).
    pub policy_version: u64,
}

/// Why a weights message was rejected; names the offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WeightsError {
    /// Written with another header layout.
    #[error("weights layout_version {got}, expected {expected}")]
    Version {
        /// Ours.
        expected: u32,
        /// Theirs.
        got: u32,
    },
    /// An unknown enum code.
    #[error("weights {field} code {got} is unknown")]
    UnknownCode {
        /// The field (`algo`, `kind`, `goal_error` or `reserved`).
        field: &'static str,
        /// The code.
        got: u32,
    },
    /// A dimension is 0 or above its maximum.
    #[error("weights {field} = {got} is out of range 1..={max}")]
    Dimension {
        /// The field.
        field: &'static str,
        /// The value.
        got: u64,
        /// The largest accepted value.
        max: u64,
    },
    /// `hidden[index]` is 0 inside `n_hidden`, or non-zero after it.
    #[error("weights hidden[{index}] = {got} does not agree with n_hidden")]
    Hidden {
        /// The index.
        index: usize,
        /// The value.
        got: u32,
    },
    /// `param_count` is not what the layout needs, or not the payload length.
    #[error("weights param_count = {got}, expected {expected} ({reason})")]
    ParamCount {
        /// The layout's (or the payload's) count.
        expected: u64,
        /// The header's.
        got: u64,
        /// Which check failed: "layout" or "payload".
        reason: &'static str,
    },
    /// `layout_hash` does not match the layout fields (or the expected layout).
    #[error("weights layout_hash = {got:#018x}, expected {expected:#018x}")]
    LayoutHash {
        /// Computed from the fields (or the subscriber's expected layout).
        expected: u64,
        /// The header's.
        got: u64,
    },
    /// A NaN or infinite weight.
    #[error("weights payload[{index}] is not finite ({value})")]
    NonFinite {
        /// Index of the first bad value.
        index: usize,
        /// The value.
        value: f32,
    },
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

fn fnv1a(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(FNV_PRIME);
    }
    h
}

/// FNV-1a (64-bit) over the little-endian bytes of `kind`, `input_dim`,
/// `goal_error`, `action_dim`, `hidden.len()` and the hidden widths padded with zeros to
/// [`MAX_HIDDEN_LAYERS`]. Stable across builds and machines; a change of
/// this function is a [`WEIGHTS_LAYOUT_VERSION`] bump. Widths beyond
/// [`MAX_HIDDEN_LAYERS`] are ignored (such a layout fails validation anyway).
pub fn layout_hash(
    kind: u32,
    input_dim: u32,
    goal_error: u32,
    action_dim: u32,
    hidden: &[u32],
) -> u64 {
    let n = hidden.len().min(MAX_HIDDEN_LAYERS);
    let mut padded = [0u32; MAX_HIDDEN_LAYERS];
    padded[..n].copy_from_slice(&hidden[..n]);
    let mut h = FNV_OFFSET;
    for v in [kind, input_dim, goal_error, action_dim, n as u32] {
        h = fnv1a(h, &v.to_le_bytes());
    }
    for v in padded {
        h = fnv1a(h, &v.to_le_bytes());
    }
    h
}

/// Index and value of the first non-finite float, if any.
pub fn first_non_finite(values: &[f32]) -> Option<(usize, f32)> {
    values
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .map(|(i, &v)| (i, v))
}

impl WeightsHeader {
    /// The header of policy `spec` trained by `algo`, broadcast number
    /// `policy_version`; `param_count` is `spec.flat_len()`. Fails if the
    /// spec does not fit the header (too many layers, dims out of range).
    pub fn for_spec(
        algo: Algo,
        spec: &PolicySpec,
        policy_version: u64,
    ) -> Result<WeightsHeader, WeightsError> {
        if spec.hidden.len() > MAX_HIDDEN_LAYERS {
            return Err(WeightsError::Dimension {
                field: "n_hidden",
                got: spec.hidden.len() as u64,
                max: MAX_HIDDEN_LAYERS as u64,
            });
        }
        let narrow = |field: &'static str, v: usize, max: u32| {
            u32::try_from(v)
                .ok()
                .filter(|&v| v <= max)
                .ok_or(WeightsError::Dimension {
                    field,
                    got: v as u64,
                    max: u64::from(max),
                })
        };
        let mut hidden = [0u32; MAX_HIDDEN_LAYERS];
        for (h, &w) in hidden.iter_mut().zip(&spec.hidden) {
            *h = narrow("hidden", w, MAX_HIDDEN_WIDTH)?;
        }
        let kind = spec.kind as u32;
        let input_dim = narrow("input_dim", spec.input_dim, MAX_INPUT_DIM)?;
        let action_dim = narrow("action_dim", spec.action_dim, MAX_ACTION_DIM)?;
        let n_hidden = spec.hidden.len();
        let goal_error = u32::from(spec.goal_error);
        let header = WeightsHeader {
            layout_version: WEIGHTS_LAYOUT_VERSION,
            algo: algo.code(),
            kind,
            input_dim,
            goal_error,
            action_dim,
            n_hidden: n_hidden as u32,
            hidden,
            reserved: 0,
            param_count: spec.flat_len() as u64,
            layout_hash: layout_hash(kind, input_dim, goal_error, action_dim, &hidden[..n_hidden]),
            policy_version,
        };
        header.validate(spec.flat_len())?;
        Ok(header)
    }

    /// The used hidden widths (`hidden[..n_hidden]`, clamped to the array).
    pub fn hidden_widths(&self) -> &[u32] {
        &self.hidden[..(self.n_hidden as usize).min(MAX_HIDDEN_LAYERS)]
    }

    /// [`layout_hash`] of this header's layout fields.
    pub fn compute_layout_hash(&self) -> u64 {
        layout_hash(
            self.kind,
            self.input_dim,
            self.goal_error,
            self.action_dim,
            self.hidden_widths(),
        )
    }

    /// The policy spec the header describes (`obs_clip` is not part of the
    /// message). Call after [`WeightsHeader::validate`]; `None` for an unknown kind.
    pub fn spec(&self, obs_clip: f32) -> Option<PolicySpec> {
        Some(PolicySpec {
            kind: PolicyKind::from_code(self.kind)?,
            input_dim: self.input_dim as usize,
            goal_error: self.goal_error == 1,
            hidden: self.hidden_widths().iter().map(|&h| h as usize).collect(),
            action_dim: self.action_dim as usize,
            obs_clip,
        })
    }

    /// Checks every header field and that a payload of `payload_len` floats
    /// is what the layout needs: version, codes, dimension ranges, the
    /// `hidden`/`n_hidden` agreement, `param_count` against the layout and
    /// the payload, and `layout_hash`. The payload's values are not read
    /// (see [`first_non_finite`]).
    pub fn validate(&self, payload_len: usize) -> Result<(), WeightsError> {
        if self.layout_version != WEIGHTS_LAYOUT_VERSION {
            return Err(WeightsError::Version {
                expected: WEIGHTS_LAYOUT_VERSION,
                got: self.layout_version,
            });
        }
        if Algo::from_code(self.algo).is_none() {
            return Err(WeightsError::UnknownCode {
                field: "algo",
                got: self.algo,
            });
        }
        let Some(kind) = PolicyKind::from_code(self.kind) else {
            return Err(WeightsError::UnknownCode {
                field: "kind",
                got: self.kind,
            });
        };
        for (field, got, max) in [
            ("input_dim", self.input_dim, MAX_INPUT_DIM),
            ("action_dim", self.action_dim, MAX_ACTION_DIM),
        ] {
            if got == 0 || got > max {
                return Err(WeightsError::Dimension {
                    field,
                    got: u64::from(got),
                    max: u64::from(max),
                });
            }
        }
        // goal_error is a flag (0 or 1); reserved must stay 0.
        for (field, got, max) in [
            ("goal_error", self.goal_error, 1),
            ("reserved", self.reserved, 0),
        ] {
            if got > max {
                return Err(WeightsError::UnknownCode { field, got });
            }
        }
        let n_hidden = self.n_hidden as usize;
        if n_hidden > MAX_HIDDEN_LAYERS {
            return Err(WeightsError::Dimension {
                field: "n_hidden",
                got: u64::from(self.n_hidden),
                max: MAX_HIDDEN_LAYERS as u64,
            });
        }
        for (index, &got) in self.hidden.iter().enumerate() {
            let used = index < n_hidden;
            if (used && (got == 0 || got > MAX_HIDDEN_WIDTH)) || (!used && got != 0) {
                return Err(WeightsError::Hidden { index, got });
            }
        }
        if self.param_count > MAX_PARAM_COUNT {
            return Err(WeightsError::Dimension {
                field: "param_count",
                got: self.param_count,
                max: MAX_PARAM_COUNT,
            });
        }
        let spec = PolicySpec {
            kind,
            input_dim: self.input_dim as usize,
            goal_error: self.goal_error == 1,
            hidden: self.hidden_widths().iter().map(|&h| h as usize).collect(),
            action_dim: self.action_dim as usize,
            obs_clip: 0.0,
        };
        let needed = spec.flat_len() as u64;
        if self.param_count != needed {
            return Err(WeightsError::ParamCount {
                expected: needed,
                got: self.param_count,
                reason: "layout",
            });
        }
        if self.param_count != payload_len as u64 {
            return Err(WeightsError::ParamCount {
                expected: payload_len as u64,
                got: self.param_count,
                reason: "payload",
            });
        }
        let expected = self.compute_layout_hash();
        if self.layout_hash != expected {
            return Err(WeightsError::LayoutHash {
                expected,
                got: self.layout_hash,
            });
        }
        Ok(())
    }

    /// [`WeightsHeader::validate`] plus a finiteness check of `payload`.
    pub fn validate_message(&self, payload: &[f32]) -> Result<(), WeightsError> {
        self.validate(payload.len())?;
        match first_non_finite(payload) {
            Some((index, value)) => Err(WeightsError::NonFinite { index, value }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(kind: PolicyKind, hidden: Vec<usize>) -> PolicySpec {
        PolicySpec {
            kind,
            input_dim: 28,
            goal_error: false,
            hidden,
            action_dim: 4,
            obs_clip: 5.0,
        }
    }

    #[test]
    fn algorithms_round_trip_through_their_code_and_name() {
        for a in Algo::ALL {
            assert_eq!(Algo::from_code(a.code()), Some(a));
            assert_eq!(a.name().parse::<Algo>(), Ok(a));
            assert_eq!(a.name().to_ascii_uppercase().parse::<Algo>(), Ok(a));
        }
        assert_eq!(Algo::from_code(0), None);
        let err = "dqn".parse::<Algo>().expect_err("unknown");
        assert_eq!(err, "unknown algorithm 'dqn' (sac, td3, tqc, ppo, crossq)");
    }

    #[test]
    fn header_is_72_bytes_without_padding() {
        assert_eq!(std::mem::size_of::<WeightsHeader>(), 72);
        assert_eq!(std::mem::align_of::<WeightsHeader>(), 8);
    }

    #[test]
    fn layout_hash_is_stable() {
        // Pinned values: a change here breaks actors of another build.
        assert_eq!(layout_hash(0, 0, 0, 0, &[]), 0x943c_f288_4143_4e75);
        let h = layout_hash(1, 28, 0, 4, &[256, 256]);
        assert_eq!(h, 0xf82f_0677_7b94_e8ce);
        // Order and every field matter; trailing zeros are not a layer.
        assert_ne!(h, layout_hash(1, 4, 0, 28, &[256, 256]));
        assert_ne!(h, layout_hash(2, 28, 0, 4, &[256, 256]));
        assert_ne!(h, layout_hash(1, 28, 1, 4, &[256, 256]));
        assert_ne!(h, layout_hash(1, 28, 0, 4, &[256, 256, 0]));
        assert_ne!(
            layout_hash(1, 28, 0, 4, &[64, 128]),
            layout_hash(1, 28, 0, 4, &[128, 64])
        );
    }

    #[test]
    fn header_for_spec_validates_and_round_trips() {
        let s = spec(PolicyKind::SquashedGaussian, vec![256, 256]);
        let h = WeightsHeader::for_spec(Algo::Sac, &s, 7).expect("fits");
        assert_eq!(h.param_count, s.flat_len() as u64);
        assert_eq!(h.param_count, 75_328);
        assert_eq!(h.layout_hash, layout_hash(1, 28, 0, 4, &[256, 256]));
        assert_eq!(h.validate(s.flat_len()), Ok(()));
        assert_eq!(h.spec(5.0), Some(s.clone()));
        let e = PolicySpec {
            input_dim: 31,
            goal_error: true,
            ..s.clone()
        };
        let he = WeightsHeader::for_spec(Algo::Crossq, &e, 7).expect("fits");
        assert_eq!((he.goal_error, he.validate(e.flat_len())), (1, Ok(())));
        assert_eq!(he.spec(5.0), Some(e));
        let tqc = spec(PolicyKind::SquashedGaussian, vec![512, 512, 512]);
        let ht = WeightsHeader::for_spec(Algo::Tqc, &tqc, 0).expect("fits");
        assert_eq!(ht.param_count, 544_320);
        assert!(
            WeightsHeader::for_spec(Algo::Sac, &spec(PolicyKind::Gaussian, vec![8; 5]), 0).is_err()
        );
    }

    #[test]
    fn validation_names_the_field() {
        let s = spec(PolicyKind::Deterministic, vec![64, 64]);
        let n = s.flat_len();
        let h = WeightsHeader::for_spec(Algo::Td3, &s, 1).expect("fits");
        let check = |f: &dyn Fn(&mut WeightsHeader), len: usize| {
            let mut b = h;
            f(&mut b);
            b.validate(len)
        };
        assert!(matches!(
            check(&|b| b.layout_version = 0, n),
            Err(WeightsError::Version { got: 0, .. })
        ));
        assert!(matches!(
            check(&|b| b.algo = 9, n),
            Err(WeightsError::UnknownCode { field: "algo", .. })
        ));
        assert!(matches!(
            check(&|b| b.kind = 0, n),
            Err(WeightsError::UnknownCode { field: "kind", .. })
        ));
        assert!(matches!(
            check(&|b| b.goal_error = 2, n),
            Err(WeightsError::UnknownCode {
                field: "goal_error",
                got: 2
            })
        ));
        assert!(matches!(
            check(&|b| b.reserved = 1, n),
            Err(WeightsError::UnknownCode {
                field: "reserved",
                got: 1
            })
        ));
        assert!(matches!(
            check(&|b| b.input_dim = 0, n),
            Err(WeightsError::Dimension {
                field: "input_dim",
                ..
            })
        ));
        assert!(matches!(
            check(&|b| b.action_dim = 10, n),
            Err(WeightsError::Dimension {
                field: "action_dim",
                ..
            })
        ));
        assert!(matches!(
            check(&|b| b.n_hidden = 5, n),
            Err(WeightsError::Dimension {
                field: "n_hidden",
                ..
            })
        ));
        assert!(matches!(
            check(&|b| b.hidden[3] = 1, n),
            Err(WeightsError::Hidden { index: 3, got: 1 })
        ));
        assert!(matches!(
            check(&|b| b.hidden[1] = 0, n),
            Err(WeightsError::Hidden { index: 1, got: 0 })
        ));
        assert!(matches!(
            check(&|b| b.param_count += 1, n),
            Err(WeightsError::ParamCount {
                reason: "layout",
                ..
            })
        ));
        assert!(matches!(
            check(&|_| {}, n - 1),
            Err(WeightsError::ParamCount {
                reason: "payload",
                ..
            })
        ));
        assert!(matches!(
            check(&|b| b.layout_hash ^= 1, n),
            Err(WeightsError::LayoutHash { .. })
        ));
        // A different but self-consistent layout is valid on its own...
        let other =
            WeightsHeader::for_spec(Algo::Td3, &spec(PolicyKind::Deterministic, vec![64, 32]), 1)
                .expect("fits");
        assert_eq!(other.validate(other.param_count as usize), Ok(()));
        assert_ne!(other.layout_hash, h.layout_hash);
        // ...and the message check finds NaNs, naming the index.
        let mut w = vec![0.0f32; n];
        assert_eq!(h.validate_message(&w), Ok(()));
        w[123] = f32::NAN;
        assert_eq!(
            h.validate_message(&w).map_err(|e| e.to_string()),
            Err("weights payload[123] is not finite (NaN)".to_string())
        );
        assert_eq!(
            check(&|b| b.algo = 9, n).map_err(|e| e.to_string()),
            Err("weights algo code 9 is unknown".to_string())
        );
    }
}
