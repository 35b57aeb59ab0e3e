//! placeholder while the protocol is written
#![no_std]
