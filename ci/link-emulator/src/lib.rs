//! The serial path's test rig: a UART link emulator between two pseudo-terminals that moves
//! bytes at the true byte rate of a baud rate and framing ([`wire`], [`relay`]), and the Rust
//! controller loop on a tty ([`tty_controller`]). A pty on its own moves bytes instantly
//! whatever baud is set; through the emulator a run sees what a real 115200-baud link allows.

pub mod pty;
pub mod relay;
pub mod tty_controller;
pub mod wire;

pub use relay::Emulator;
pub use wire::{Framing, LineConfig};
