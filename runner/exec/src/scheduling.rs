//! Real-time scheduling for the threads that pace a real-time loop (PROTOCOL.md §5.3, §13).
//!
//! Why: a real-time run measures the link and the controller, not the host. A thread under the
//! normal scheduler (SCHED_OTHER) can be descheduled for milliseconds by any other busy process,
//! and at 500 Hz pipelined a period has 0.53 ms of slack beyond the wire time. A board's
//! controller is never descheduled; the plant's loop, the link emulator's relays and a
//! controller on the host should not be either.
//!
//! What it asks for: SCHED_FIFO at [`FIFO_PRIORITY`] (50 of 1–99: above every normal thread,
//! below the kernel's own real-time threads), and `mlockall(MCL_CURRENT | MCL_FUTURE)` so that
//! a page fault does not stall the loop — the memory lock only where the lock cannot make a
//! later allocation fail (CAP_IPC_LOCK, or an unlimited RLIMIT_MEMLOCK) — and a CPU wake-up
//! latency of 0 (`/dev/cpu_dma_latency`, as cyclictest does) so that no CPU sleeps deeply.
//!
//! The fallback: without the permission (root, CAP_SYS_NICE, or an RLIMIT_RTPRIO of at least
//! 50) the thread stays under the normal scheduler and the run goes on; [`Scheduling::name`]
//! says which it got (`fifo-50` or `normal`), for summary.json's `timing.scheduling`.

/// The SCHED_FIFO priority asked for: modest, in the middle of Linux's 1–99.
pub const FIFO_PRIORITY: i32 = 50;

/// The scheduling a thread or process got.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheduling {
    /// SCHED_FIFO at this priority.
    Fifo(i32),
    /// The normal scheduler (SCHED_OTHER): SCHED_FIFO was not permitted.
    Normal,
}

impl Scheduling {
    /// `fifo-50` or `normal`, as summary.json writes it.
    pub fn name(self) -> String {
        match self {
            Scheduling::Fifo(priority) => format!("fifo-{priority}"),
            Scheduling::Normal => "normal".to_string(),
        }
    }
}

/// The calling thread under SCHED_FIFO until the guard drops, which restores the thread's
/// earlier policy (a worker thread may run a lockstep scenario next). The memory stays locked.
pub struct RealTimeThread {
    got: Scheduling,
    earlier: Option<(libc::c_int, libc::sched_param)>,
}

impl RealTimeThread {
    /// Asks for SCHED_FIFO at [`FIFO_PRIORITY`] for the calling thread and locks the process's
    /// memory where permitted; falls back to the normal scheduler otherwise.
    pub fn enter() -> RealTimeThread {
        lock_memory();
        hold_cpus_awake();
        let thread = unsafe { libc::pthread_self() };
        let mut policy: libc::c_int = 0;
        let mut earlier = libc::sched_param { sched_priority: 0 };
        // SAFETY: `thread` is the calling thread; both out-pointers are valid locals.
        let read = unsafe { libc::pthread_getschedparam(thread, &mut policy, &mut earlier) } == 0;
        let param = libc::sched_param {
            sched_priority: FIFO_PRIORITY,
        };
        // SAFETY: `param` is a valid sched_param for SCHED_FIFO.
        let set = unsafe { libc::pthread_setschedparam(thread, libc::SCHED_FIFO, &param) } == 0;
        RealTimeThread {
            got: if set {
                Scheduling::Fifo(FIFO_PRIORITY)
            } else {
                Scheduling::Normal
            },
            earlier: (set && read).then_some((policy, earlier)),
        }
    }

    /// What the thread got.
    pub fn scheduling(&self) -> Scheduling {
        self.got
    }
}

impl Drop for RealTimeThread {
    fn drop(&mut self) {
        if let Some((policy, param)) = self.earlier {
            // SAFETY: restores the calling thread's own earlier policy and parameter.
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), policy, &param) };
        }
    }
}

/// Puts the process `pid` (e.g. a controller the test harness spawned) under SCHED_FIFO at
/// [`FIFO_PRIORITY`] where permitted; what it got.
pub fn make_process_real_time(pid: u32) -> Scheduling {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return Scheduling::Normal;
    };
    let param = libc::sched_param {
        sched_priority: FIFO_PRIORITY,
    };
    // SAFETY: `param` is a valid sched_param; an unknown pid is an error return, not UB.
    if unsafe { libc::sched_setscheduler(pid, libc::SCHED_FIFO, &param) } == 0 {
        Scheduling::Fifo(FIFO_PRIORITY)
    } else {
        Scheduling::Normal
    }
}

/// The process's PM QoS request for a CPU wake-up latency of 0 µs (`/dev/cpu_dma_latency`),
/// held from the first real-time thread until the process exits; `None` where not permitted.
static CPU_LATENCY_REQUEST: std::sync::OnceLock<Option<std::fs::File>> = std::sync::OnceLock::new();

/// Asks the kernel to keep the CPUs out of idle states that are slow to leave, for as long as the
/// process lives: the request (`0` µs written to `/dev/cpu_dma_latency`) holds while its file
/// stays open. Why: in a virtual machine an idle vCPU halts and waits for the host to resume
/// it, milliseconds at times, so a quiet machine delays every byte a sleeping reader waits for.
/// Without the permission (root) nothing changes.
fn hold_cpus_awake() {
    CPU_LATENCY_REQUEST.get_or_init(|| {
        use std::io::Write as _;
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/cpu_dma_latency")
            .ok()?;
        file.write_all(&0i32.to_ne_bytes()).ok()?;
        Some(file)
    });
}

/// `mlockall(MCL_CURRENT | MCL_FUTURE)` when the lock cannot make a later allocation fail: with
/// CAP_IPC_LOCK or an unlimited RLIMIT_MEMLOCK (a capped limit would turn a large allocation
/// into an out-of-memory abort). Otherwise, or if the call fails, memory stays pageable.
fn lock_memory() {
    if !(has_ipc_lock() || memlock_unlimited()) {
        return;
    }
    // SAFETY: plain system call on the calling process.
    unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
}

fn memlock_unlimited() -> bool {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `limit` is a valid out-pointer.
    let read = unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut limit) } == 0;
    read && limit.rlim_cur == libc::RLIM_INFINITY
}

/// CAP_IPC_LOCK (bit 14) in the process's effective capabilities (`/proc/self/status`).
fn has_ipc_lock() -> bool {
    const CAP_IPC_LOCK: u32 = 14;
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            let line = status.lines().find(|l| l.starts_with("CapEff:"))?;
            u64::from_str_radix(line.trim_start_matches("CapEff:").trim(), 16).ok()
        })
        .is_some_and(|caps| caps & (1 << CAP_IPC_LOCK) != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whatever the permission, the thread gets what it reports, and the guard restores it.
    #[test]
    fn the_thread_gets_what_it_reports_and_the_guard_restores_it() {
        let policy = || {
            let mut policy = 0;
            let mut param = libc::sched_param { sched_priority: 0 };
            unsafe { libc::pthread_getschedparam(libc::pthread_self(), &mut policy, &mut param) };
            (policy, param.sched_priority)
        };
        std::thread::spawn(move || {
            let before = policy();
            let guard = RealTimeThread::enter();
            match guard.scheduling() {
                Scheduling::Fifo(p) => assert_eq!(policy(), (libc::SCHED_FIFO, p)),
                Scheduling::Normal => assert_eq!(policy(), before),
            }
            drop(guard);
            assert_eq!(policy(), before);
        })
        .join()
        .unwrap();
    }

    /// Where the request is permitted (root, as CI runs), the kernel's CPU latency target is 0.
    #[test]
    fn a_real_time_thread_keeps_the_cpus_awake_where_permitted() {
        let _guard = RealTimeThread::enter();
        let held = CPU_LATENCY_REQUEST.get().expect("enter asks").is_some();
        assert_eq!(
            held,
            std::fs::File::open("/dev/cpu_dma_latency").is_ok() && is_root()
        );
        if held {
            let value = std::fs::read("/dev/cpu_dma_latency").unwrap();
            assert_eq!(value.get(..4), Some(&0i32.to_ne_bytes()[..]), "{value:?}");
        }
    }

    fn is_root() -> bool {
        // SAFETY: geteuid has no preconditions.
        unsafe { libc::geteuid() == 0 }
    }

    #[test]
    fn names_are_those_of_the_summary() {
        assert_eq!(Scheduling::Fifo(50).name(), "fifo-50");
        assert_eq!(Scheduling::Normal.name(), "normal");
    }
}
