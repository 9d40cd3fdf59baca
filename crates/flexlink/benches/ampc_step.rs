//! `cargo bench`: the same measurements as `flexlink bench` (medians, one run), so that
//! the figures quoted in the README come from one place.

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    print!("{}", flexlink::bench::run(quick).table());
}
