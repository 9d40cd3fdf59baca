//! `cargo bench`: runs `flexlink bench` (medians, one run), so that the figures quoted in
//! the README come from one place.

fn main() {
    let mut args = vec!["bench"];
    if std::env::args().any(|a| a == "--quick") {
        args.push("--quick");
    }
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .args(&args)
        .status()
        .expect("the flexlink binary runs");
    std::process::exit(status.code().unwrap_or(1));
}
