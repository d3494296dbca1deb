//! The process's one Ctrl-C / SIGTERM / SIGHUP handler: it only sets a flag that the
//! long-running commands (`run`, `sitl`, `ardupilot`, `px4`) poll, so they stop their
//! children, finish their records and exit with a message instead of dying mid-write. (The
//! `world`, `estimator` and `controller` processes use `rotorsim::transport::signals`, which
//! sits over iceoryx2's own handlers.)

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, OnceLock};

/// The stop flag, with the handler installed on first use (a process has one handler).
pub fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        // An error means another handler is already installed; the flag then never fires,
        // which only loses the clean stop, not the run.
        let _ = ctrlc::set_handler(move || set.store(true, std::sync::atomic::Ordering::SeqCst));
        flag
    })
    .clone()
}
