//! Process plumbing shared by the launchers (`piper train`'s distributed
//! launcher, `piper reproduce`) and the in-process trainer: children that
//! die with their parent, and SIGINT/SIGTERM caught into a flag.

use anyhow::{Context, Result};
use std::process::Command;
use std::sync::atomic::{AtomicI32, Ordering};

/// Makes the child receive SIGTERM when this process dies, however it dies
/// (a SIGKILLed parent cannot stop its children itself): Linux's
/// `PR_SET_PDEATHSIG`, set between fork and exec. With `own_group` the
/// child also gets its own process group, so a terminal's Ctrl-C reaches
/// only the parent, which then stops its children itself.
pub fn die_with_parent(c: &mut Command, own_group: bool) {
    use std::os::unix::process::CommandExt;
    let parent = std::process::id();
    // SAFETY: the closure runs in the forked child before exec and calls
    // only async-signal-safe functions (setpgid, prctl, getppid, kill).
    unsafe {
        c.pre_exec(move || {
            if own_group && libc::setpgid(0, 0) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The parent may have died before prctl: then act on it now.
            if libc::getppid() != parent as libc::pid_t {
                libc::kill(libc::getpid(), libc::SIGTERM);
            }
            Ok(())
        });
    }
}

/// The signal that asked this process to stop (0: none).
static STOP: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    STOP.store(sig, Ordering::SeqCst);
}

/// Catches SIGINT and SIGTERM into the flag [`stop_requested`] reads.
pub fn catch_stop_signals() -> Result<()> {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: `on_signal` only stores to an atomic (async-signal-safe);
        // the sigaction struct is fully initialised before the call.
        let rc = unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(sig, &sa, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error()).context("install a signal handler");
        }
    }
    Ok(())
}

/// The caught SIGINT/SIGTERM, if one arrived.
pub fn stop_requested() -> Option<i32> {
    match STOP.load(Ordering::SeqCst) {
        0 => None,
        sig => Some(sig),
    }
}
