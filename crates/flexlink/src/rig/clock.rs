//! Absolute deadlines on the monotonic clock: a paced loop sleeps until `start + k dt`
//! (`clock_nanosleep` with `TIMER_ABSTIME` on Linux), so that its period does not drift
//! by the time each sample took. Elsewhere (Windows) it is `std::thread::sleep` of what
//! is left, whose granularity is the system timer's (about 1 ms, 15.6 ms by default on
//! Windows): the paced rig loop is for Linux.

#[cfg(target_os = "linux")]
use std::time::Duration;
use std::time::Instant;

/// Sleep until `deadline` (returns at once if it has passed).
pub fn sleep_until(deadline: Instant) {
    let now = Instant::now();
    if deadline <= now {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        // Instant is CLOCK_MONOTONIC on Linux: the deadline as that clock's time.
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: a valid out-pointer for clock_gettime.
        unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        let target = Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32) + (deadline - now);
        let abs = libc::timespec {
            tv_sec: target.as_secs() as libc::time_t,
            tv_nsec: target.subsec_nanos() as libc::c_long,
        };
        loop {
            // SAFETY: valid timespec; a null remainder is allowed with TIMER_ABSTIME.
            let r = unsafe {
                libc::clock_nanosleep(
                    libc::CLOCK_MONOTONIC,
                    libc::TIMER_ABSTIME,
                    &abs,
                    std::ptr::null_mut(),
                )
            };
            if r != libc::EINTR {
                return;
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    std::thread::sleep(deadline - now);
}
