//! One fuzz target for every reader: `MCPLAN_FUZZ_READER=<name>` picks it (the names of
//! `Reader::name`). The readers, seeds and mutations are the test suite's
//! (`crates/mcplan-cli/tests/hostile_input/mod.rs`), so a finding here is replayed there.
#![no_main]

#[path = "../../crates/mcplan-cli/tests/hostile_input/mod.rs"]
mod hostile_input;

use std::sync::OnceLock;

fn reader() -> hostile_input::Reader {
    static READER: OnceLock<hostile_input::Reader> = OnceLock::new();
    *READER.get_or_init(|| {
        let name = std::env::var("MCPLAN_FUZZ_READER").unwrap_or_default();
        hostile_input::READERS
            .into_iter()
            .find(|r| r.name() == name)
            .unwrap_or_else(|| panic!("MCPLAN_FUZZ_READER={name:?} names no reader"))
    })
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| hostile_input::fuzz_one(reader(), data));
