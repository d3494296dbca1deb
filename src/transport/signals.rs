//! Termination requests for the processes of a SITL run: SIGINT, SIGTERM and SIGHUP end a
//! process's waits (it stops, finishes its records and leaves the instance clean) instead of
//! killing it mid-write; every other signal — SIGCONT after a stop above all — only interrupts
//! a wait, which then resumes.
//!
//! iceoryx2 registers handlers of its own the first time it looks for signals (a wait set's
//! first wait) for most non-fatal signals, keeping only the last one in a single slot: a SIGCONT
//! after a SIGTERM overwrote the SIGTERM there, and its SIGTSTP handler kept Ctrl-Z from stopping
//! the process. [`install`] has iceoryx2 register first and then installs these over it: a
//! sticky record of the first termination signal, and the default (stop) action for the job
//! control signals, so that Ctrl-Z stops the whole process group and `fg` continues it.

use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Once;

/// The first termination signal received (0: none).
static REQUESTED: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_termination(signal: libc::c_int) {
    // Only an atomic store: async-signal-safe. The first signal is the one reported.
    let _ = REQUESTED.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst);
}

/// The signals that ask a process to stop.
const TERMINATION: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

/// Job control: the terminal's stop signals keep their default action (stop the process).
const JOB_CONTROL: [libc::c_int; 3] = [libc::SIGTSTP, libc::SIGTTIN, libc::SIGTTOU];

/// Installs the handlers (once per process; later calls do nothing). A SIGINT inherited as
/// ignored (a process started in the background by a shell) is handled too: whoever sends it
/// to this process by pid means it.
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // iceoryx2's handlers first, so that they never replace these later.
        let _ = iceoryx2_bb_posix::signal::SignalHandler::last_signal();
        for signal in TERMINATION {
            // SAFETY: a zeroed sigaction with a handler that only stores an atomic, no
            // SA_RESTART: a blocking wait returns EINTR and looks at the request.
            unsafe {
                let mut action: libc::sigaction = std::mem::zeroed();
                action.sa_sigaction = on_termination as extern "C" fn(libc::c_int) as libc::sighandler_t;
                libc::sigemptyset(&mut action.sa_mask);
                libc::sigaction(signal, &action, std::ptr::null_mut());
            }
        }
        for signal in JOB_CONTROL {
            // SAFETY: restoring a default disposition.
            unsafe { libc::signal(signal, libc::SIG_DFL) };
        }
    });
}

/// The termination signal received since [`install`], if any (it stays set).
pub fn requested() -> Option<i32> {
    match REQUESTED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// A signal's conventional name ("SIGTERM"), or its number.
pub fn name(signal: i32) -> String {
    match signal {
        libc::SIGHUP => "SIGHUP".into(),
        libc::SIGINT => "SIGINT".into(),
        libc::SIGQUIT => "SIGQUIT".into(),
        libc::SIGKILL => "SIGKILL".into(),
        libc::SIGSEGV => "SIGSEGV".into(),
        libc::SIGTERM => "SIGTERM".into(),
        libc::SIGABRT => "SIGABRT".into(),
        libc::SIGSTOP => "SIGSTOP".into(),
        other => format!("signal {other}"),
    }
}
