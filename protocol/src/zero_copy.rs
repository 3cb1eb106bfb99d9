//! `ZeroCopySend` for every record that crosses shared memory, implemented
//! by hand against the dependency-free `iceoryx2-bb-elementary-traits`, so
//! this crate does not need iceoryx2 itself (the orphan rule puts the impls
//! here). The pinned type names carry the layout version: iceoryx2 matches
//! services on type name, size and alignment, so two builds with different
//! layouts refuse to talk (`IncompatibleTypes`) instead of misreading.

use crate::control::{CONTROL_LAYOUT_VERSION, Control};
use crate::stats::{ActorStats, LearnerStats, STATS_LAYOUT_VERSION};
use crate::transition::{Contact, LAYOUT_VERSION, Transition};
use crate::weights::{WEIGHTS_LAYOUT_VERSION, WeightsHeader};
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

// The names below carry the layout versions: a bump must update them.
const _: () = assert!(LAYOUT_VERSION == 3);
const _: () = assert!(WEIGHTS_LAYOUT_VERSION == 2);
const _: () = assert!(STATS_LAYOUT_VERSION == 3);
const _: () = assert!(CONTROL_LAYOUT_VERSION == 1);
const _: () = assert!(core::mem::size_of::<Transition>() == 1360);
const _: () = assert!(core::mem::size_of::<WeightsHeader>() == 72);
const _: () = assert!(core::mem::size_of::<ActorStats>() == 104);
const _: () = assert!(core::mem::size_of::<LearnerStats>() == 80);
const _: () = assert!(core::mem::size_of::<Control>() == 40);

// SAFETY (all impls): each type is #[repr(C)], made only of integers, floats,
// arrays of them and other such #[repr(C)] structs; no pointers, references,
// handles or enums, so every byte pattern is a valid value in any process.
unsafe impl ZeroCopySend for Contact {
    unsafe fn type_name() -> &'static str {
        "piper::Contact@3"
    }
}
// SAFETY: see above.
unsafe impl ZeroCopySend for Transition {
    unsafe fn type_name() -> &'static str {
        "piper::Transition@3"
    }
}
// SAFETY: see above.
unsafe impl ZeroCopySend for WeightsHeader {
    unsafe fn type_name() -> &'static str {
        "piper::WeightsHeader@2"
    }
}
// SAFETY: see above.
unsafe impl ZeroCopySend for ActorStats {
    unsafe fn type_name() -> &'static str {
        "piper::ActorStats@3"
    }
}
// SAFETY: see above.
unsafe impl ZeroCopySend for LearnerStats {
    unsafe fn type_name() -> &'static str {
        "piper::LearnerStats@3"
    }
}
// SAFETY: see above.
unsafe impl ZeroCopySend for Control {
    unsafe fn type_name() -> &'static str {
        "piper::Control@1"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name<T: ZeroCopySend>() -> &'static str {
        // SAFETY: reading the pinned name has no preconditions.
        unsafe { <T as ZeroCopySend>::type_name() }
    }

    #[test]
    fn type_names_are_pinned() {
        assert_eq!(name::<Transition>(), "piper::Transition@3");
        assert_eq!(name::<WeightsHeader>(), "piper::WeightsHeader@2");
        assert_eq!(name::<Control>(), "piper::Control@1");
        assert_eq!(name::<ActorStats>(), "piper::ActorStats@3");
        assert_eq!(name::<LearnerStats>(), "piper::LearnerStats@3");
    }
}
