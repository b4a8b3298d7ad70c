//! Plant-controller wire protocol.
#![no_std]
