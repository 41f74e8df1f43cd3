//! Integration tests of the ingest stage: the bad-input corpus, PLX-DAQ
//! traits, the limits of real logs (tagged rows, headerless columns, a
//! wandering loop), and the real logs in tests/data/realdata.

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod fast_path;
mod limits;
mod plxdaq;
mod realdata;
