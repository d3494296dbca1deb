//! The lockstep hand-off: how a SITL process waits for the message its peer is about to send.
//!
//! Blocking on the iceoryx2 event costs a futex sleep and a wake-up (tens of µs on a VM) at
//! each of the three hand-offs of a cycle. A process may instead poll the subscriber for a
//! bounded time before blocking: when it shares one CPU with its peers (`sitl` pins the three
//! processes to one) by yielding the CPU at each poll, so the peer that must answer runs at
//! once; with CPUs of its own by spinning. The default is still the plain blocking wait (see
//! [`Handoff::for_this_process`]: not yet measured to win on this machine). Either way the blocking wait is still there once the budget is spent,
//! so a slow or stalled peer costs the cores nothing beyond the budget. Results do not depend
//! on which of these wins: the stamps decide, not the timing.
//!
//! `ROTORSIM_HANDOFF` chooses another strategy (for measuring, e.g. `examples/bench_sitl`):
//! `block` (no poll), `spin:US` (spin up to US µs), `yield:N` (yield the CPU up to N times).

use std::time::{Duration, Instant};

/// How a process polls for its peer's message before blocking on the event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Handoff {
    /// Look once, then block.
    Block,
    /// Poll, spinning, for up to this long.
    Spin(Duration),
    /// Poll, yielding the CPU between polls, up to this many times.
    Yield(u32),
}

/// Spin budget with CPUs to spare: longer than an estimator's or controller's answer (a few
/// µs to a few tens), far shorter than the blocking wake-up it replaces is rare.
const DEFAULT_SPIN: Duration = Duration::from_micros(100);
/// Yields on a shared CPU: each lets every runnable peer run once.
const DEFAULT_YIELDS: u32 = 50;

impl Handoff {
    /// The strategy for this process: `ROTORSIM_HANDOFF` if set (an unreadable value is named
    /// on stderr and the default stands), else the blocking wait. Polling is opt-in until it is
    /// measured to win here: on the shared machine this was written on, yielding a pinned CPU
    /// handed it to other users' builds (cycle p99 13.6 ms) and the blocking runs timed out at
    /// tick 0 under the same load, so no comparison could be made. [`Handoff::suggested`] is
    /// what to try first.
    pub fn for_this_process() -> Handoff {
        if let Ok(v) = std::env::var("ROTORSIM_HANDOFF") {
            match Handoff::parse(&v) {
                Some(h) => return h,
                None => eprintln!(
                    "rotorsim: warning: ROTORSIM_HANDOFF={v:?} is not block, spin:US or yield:N; using the blocking wait"
                ),
            }
        }
        Handoff::Block
    }

    /// The strategy to try first on a quiet machine: yield when the process may run on one CPU
    /// only, spin when it has more.
    pub fn suggested() -> Handoff {
        if allowed_cpus() <= 1 {
            Handoff::Yield(DEFAULT_YIELDS)
        } else {
            Handoff::Spin(DEFAULT_SPIN)
        }
    }

    /// Parses `block`, `spin:US` or `yield:N`.
    pub fn parse(s: &str) -> Option<Handoff> {
        let (kind, arg) = s.split_once(':').unwrap_or((s, ""));
        match kind {
            "block" if arg.is_empty() => Some(Handoff::Block),
            "spin" => arg.parse().ok().map(|us| Handoff::Spin(Duration::from_micros(us))),
            "yield" => arg.parse().ok().map(Handoff::Yield),
            _ => None,
        }
    }

    /// Polls `ready` until it gives a value or the budget is spent (then `None`: block);
    /// [`Handoff::Block`] looks once.
    pub fn poll<T, E>(&self, mut ready: impl FnMut() -> Result<Option<T>, E>) -> Result<Option<T>, E> {
        match *self {
            // Still looks once: the message may already be there.
            Handoff::Block => ready(),
            Handoff::Spin(budget) => {
                let start = Instant::now();
                loop {
                    if let Some(v) = ready()? {
                        return Ok(Some(v));
                    }
                    if start.elapsed() >= budget {
                        return Ok(None);
                    }
                    for _ in 0..64 {
                        std::hint::spin_loop();
                    }
                }
            }
            Handoff::Yield(n) => {
                for _ in 0..n {
                    if let Some(v) = ready()? {
                        return Ok(Some(v));
                    }
                    std::thread::yield_now();
                }
                ready()
            }
        }
    }
}

/// CPUs this process may run on (its affinity mask).
fn allowed_cpus() -> usize {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; sched_getaffinity writes at most its
    // size into it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return 1;
        }
        libc::CPU_COUNT(&set) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strategies_parse_and_bad_ones_do_not() {
        assert_eq!(Handoff::parse("block"), Some(Handoff::Block));
        assert_eq!(
            Handoff::parse("spin:80"),
            Some(Handoff::Spin(Duration::from_micros(80)))
        );
        assert_eq!(Handoff::parse("yield:7"), Some(Handoff::Yield(7)));
        for bad in ["", "spin", "spin:x", "yield:-1", "block:3", "sleep:5"] {
            assert_eq!(Handoff::parse(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn a_poll_returns_what_arrives_within_the_budget_and_gives_up_after_it() {
        for h in [Handoff::Spin(Duration::from_millis(50)), Handoff::Yield(1000)] {
            let mut calls = 0;
            let got: Result<Option<u32>, ()> = h.poll(|| {
                calls += 1;
                Ok((calls == 5).then_some(42))
            });
            assert_eq!(got, Ok(Some(42)), "{h:?}");
        }
        let never: Result<Option<u32>, ()> = Handoff::Spin(Duration::from_micros(200)).poll(|| Ok(None));
        assert_eq!(never, Ok(None));
        let never: Result<Option<u32>, ()> = Handoff::Yield(3).poll(|| Ok(None));
        assert_eq!(never, Ok(None));
        let blocked: Result<Option<u32>, ()> = Handoff::Block.poll(|| Ok(Some(1)));
        assert_eq!(blocked, Ok(Some(1)), "block looks once");
        let err: Result<Option<u32>, &str> = Handoff::Yield(3).poll(|| Err("gone"));
        assert_eq!(err, Err("gone"));
    }
}
