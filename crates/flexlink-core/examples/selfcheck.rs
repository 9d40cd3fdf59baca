//! The emulator check's lines on the host (`flexlink_core::selfcheck`): built without
//! the `std` feature they are computed with libm, as on a Cortex-M, and CI compares
//! them with what `firmware/qemu-check` prints under QEMU.
//!
//! `cargo run -p flexlink-core --no-default-features --release --example selfcheck`

fn main() {
    let mut out = String::new();
    match flexlink_core::selfcheck::run(&mut out) {
        Ok(()) => print!("{out}"),
        Err(_) => {
            eprintln!("selfcheck: the lines could not be written");
            std::process::exit(1);
        }
    }
}
