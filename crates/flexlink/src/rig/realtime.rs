//! What `--realtime` asks of the system for a loop thread: the FIFO scheduler, memory
//! locked against paging, a CPU of its own. Each request may be refused (no privilege, a
//! container); the loop then runs on, and [`Granted`] says what it got.

use serde::Serialize;

/// What the system granted.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Granted {
    /// `"fifo"` (SCHED_FIFO at `priority`) or `"other"` (the default scheduler).
    pub sched: &'static str,
    /// The FIFO priority, when granted.
    pub priority: Option<i32>,
    /// Whether `mlockall` succeeded.
    pub memory_locked: bool,
    /// The CPU the thread is pinned to, when pinned.
    pub cpu: Option<usize>,
    /// What was refused, and why, in words.
    pub refused: Vec<String>,
}

impl Granted {
    /// Nothing asked for.
    pub fn none() -> Granted {
        Granted {
            sched: "other",
            priority: None,
            memory_locked: false,
            cpu: None,
            refused: Vec::new(),
        }
    }
}

/// FIFO priority asked for (Linux allows 1..=99): above PREEMPT_RT's interrupt threads
/// (50 by default), below the kernel's own watchdogs (99).
pub const FIFO_PRIORITY: i32 = 80;

/// Ask for the FIFO scheduler, locked memory and, with `cpu`, that CPU, for the calling
/// thread.
pub fn request(cpu: Option<usize>) -> Granted {
    let mut g = Granted::none();
    #[cfg(target_os = "linux")]
    {
        let why = || std::io::Error::last_os_error().to_string();
        let param = libc::sched_param {
            sched_priority: FIFO_PRIORITY,
        };
        // SAFETY: plain syscalls on the calling thread with valid arguments.
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
            g.sched = "fifo";
            g.priority = Some(FIFO_PRIORITY);
        } else {
            g.refused.push(format!("SCHED_FIFO: {}", why()));
        }
        // SAFETY: as above.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
            g.memory_locked = true;
        } else {
            g.refused.push(format!("mlockall: {}", why()));
        }
        if let Some(n) = cpu {
            if n >= libc::CPU_SETSIZE as usize {
                g.refused.push(format!("cpu {n}: beyond CPU_SETSIZE"));
            } else {
                // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET within range.
                let ok = unsafe {
                    let mut set: libc::cpu_set_t = std::mem::zeroed();
                    libc::CPU_SET(n, &mut set);
                    libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0
                };
                if ok {
                    g.cpu = Some(n);
                } else {
                    g.refused.push(format!("pin to cpu {n}: {}", why()));
                }
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        // Windows and macOS: no FIFO class, no mlockall; the loop runs as it is.
        let _ = cpu;
        g.refused
            .push("real-time scheduling is only asked for on Linux".into());
    }
    g
}
