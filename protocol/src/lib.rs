//! What crosses a PIPER process boundary.
//!
//! Today: the fixed-size [`transition::Transition`] record and the service
//! naming scheme. To come (distributed issue): the weights message, stats
//! records and the iceoryx2 `ZeroCopySend` derivations.

pub mod transition;

/// Prefix of every iceoryx2 service of a run: `piper/<run>/<service>`.
pub const SERVICE_PREFIX: &str = "piper";

/// The service name of `service` in run `run`, e.g. `piper/exp1/transitions`.
pub fn service_name(run: &str, service: &str) -> String {
    format!("{SERVICE_PREFIX}/{run}/{service}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn service_names_are_namespaced_by_run() {
        assert_eq!(service_name("a", "weights"), "piper/a/weights");
        assert_ne!(service_name("a", "weights"), service_name("b", "weights"));
    }
}
