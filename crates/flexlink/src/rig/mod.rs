//! The way to a real arm: the rig protocol's datagrams (the paced loop, the emulator
//! and the safety layer of `flexlink rig` / `flexlink emulate` build on it).

pub mod protocol;
