//! The rig server's loop allocates nothing per sample: its logs are reserved for the
//! scenario's duration before the first packet, and the controller step allocates
//! nothing. Counted by a global allocator that tallies the allocations of each thread:
//! the server thread's count for a session of 2000 samples equals that for 500 (one
//! allocation per sample would add 1500).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::time::Duration;

use flexlink::rig::{EmulateConfig, RigLog, ServeConfig, Server, emulate};
use flexlink::scenario::Scenario;
use flexlink::sim::Trajectory;

struct Counting;

thread_local! {
    /// Allocations of this thread; const-initialized, so reading it never allocates.
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The server thread's allocations over a lockstep session of `samples` samples of
/// the shipped Quanser scenario (EKF on encoder + strain, AMPC + STISMC, in volts).
fn server_allocations(samples: usize) -> usize {
    let path = format!(
        "{}/../../scenarios/quanser_rfl.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut scenario = Scenario::from_path(Path::new(&path)).unwrap();
    scenario.settings.duration_s = (samples - 1) as f64 * scenario.settings.step_s;
    let server = Server::bind("127.0.0.1:0".parse().unwrap()).unwrap();
    let addr = server.local_addr();
    let cfg = ServeConfig {
        listen: addr,
        peer: None,
        duration_s: None,
        watchdog: Some(Duration::from_secs(5)),
        first_packet: Some(Duration::from_secs(30)),
    };
    let s = scenario.clone();
    let handle = std::thread::spawn(move || {
        let before = COUNT.with(Cell::get);
        let mut log = RigLog::default();
        server.serve(&s, &cfg, &mut log).unwrap();
        let after = COUNT.with(Cell::get);
        assert_eq!(log.t.len(), samples);
        after - before
    });
    let ecfg = EmulateConfig {
        controller: addr,
        duration_s: None,
        answer_timeout: Duration::from_secs(5),
        bind: None,
    };
    emulate(&scenario, &ecfg, &mut Trajectory::default()).unwrap();
    handle.join().unwrap()
}

#[test]
fn the_server_loop_allocates_nothing_per_sample() {
    let (short, long) = (server_allocations(500), server_allocations(2000));
    // The setup allocates (the controller, the logs' room): the counter counts.
    assert!(short > 0);
    assert_eq!(
        short, long,
        "500 samples: {short} allocations, 2000: {long}"
    );
}
