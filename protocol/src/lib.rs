//! What crosses a PIPER process boundary.
//!
//! This crate will hold the fixed-size transition record, the weights message,
//! the stats records and the iceoryx2 service names (see `DESIGN.md`). Today it
//! only fixes the naming scheme that every other crate agrees on.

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
