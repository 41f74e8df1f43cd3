//! Integration tests of the ingest stage: the bad-input corpus, PLX-DAQ
//! traits, and the real logs in tests/data/realdata.

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod fast_path;
mod plxdaq;
mod realdata;
