//! no_std control laws shared by the simulator, QEMU and the board.
#![no_std]
