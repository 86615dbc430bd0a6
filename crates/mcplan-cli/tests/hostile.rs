//! Hostile input (issue 23), a short run in the test suite: structure-aware mutations of the
//! shipped files of every reader (`hostile_input/mod.rs`, shared with the fuzz targets in `fuzz/`)
//! end in success or a one-line error, and the mutations that must be refused are refused.
//! The long, coverage-guided runs are `scripts/fuzz.sh SECONDS`.

mod hostile_input;

use hostile_input::{Mutation, READERS, Reader, judge, mutate};
use proptest::prelude::*;

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<u32>().prop_map(Mutation::Truncate),
        any::<u32>().prop_map(Mutation::InflateCount),
        any::<u32>().prop_map(Mutation::NonFinite),
        Just(Mutation::UnknownUnit),
        any::<u32>().prop_map(Mutation::ShortRow),
        (any::<u32>(), any::<u8>(), any::<u8>()).prop_map(|(a, n, b)| Mutation::Overwrite(a, n, b)),
        any::<u32>().prop_map(Mutation::DeleteLine),
        any::<u32>().prop_map(Mutation::DuplicateLine),
    ]
}

/// Every seed reads as it is: a mutation's refusal is the mutation's doing.
#[test]
fn every_seed_is_accepted() {
    for reader in READERS {
        for (k, seed) in reader.seeds().iter().enumerate() {
            reader
                .read(seed)
                .unwrap_or_else(|e| panic!("{} seed {k}: {e}", reader.name()));
        }
    }
}

/// Each listed mutation applies to the readers it is meant for (so the property below is not
/// vacuous), and is refused there.
#[test]
fn each_listed_mutation_applies_where_it_should() {
    let applies = |reader: Reader, m: Mutation| {
        let seed = &reader.seeds()[0];
        let bytes = mutate(reader, seed, m).unwrap_or_else(|| panic!("{} {m:?} does not apply", reader.name()));
        judge(reader, &bytes, true).unwrap_or_else(|e| panic!("{m:?}: {e}"));
    };
    for reader in READERS {
        applies(reader, Mutation::Truncate(12345));
    }
    for reader in [Reader::C3d, Reader::Bvh, Reader::Trc, Reader::Motive] {
        applies(reader, Mutation::InflateCount(7));
    }
    for reader in READERS {
        applies(reader, Mutation::NonFinite(3));
    }
    for reader in [Reader::C3d, Reader::Trc, Reader::Motive, Reader::Mapping] {
        applies(reader, Mutation::UnknownUnit);
    }
    for reader in [Reader::Bvh, Reader::Trc, Reader::Motive, Reader::Csv, Reader::DeepMimic] {
        applies(reader, Mutation::ShortRow(99));
    }
}

proptest! {
    // 48 cases in the suite (about 3 s); MCPLAN_HOSTILE_CASES=N for a longer run.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("MCPLAN_HOSTILE_CASES").ok().and_then(|n| n.parse().ok()).unwrap_or(48),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_inputs_end_in_success_or_one_line_errors(
        k in 0..READERS.len(),
        seed in any::<prop::sample::Index>(),
        m in mutation(),
    ) {
        let reader = READERS[k];
        let seeds = reader.seeds();
        let seed = &seeds[seed.index(seeds.len())];
        if let Some(bytes) = mutate(reader, seed, m)
            && let Err(e) = judge(reader, &bytes, m.must_refuse())
        {
            prop_assert!(false, "{m:?} at {}: {e}", hostile_input::first_difference(seed, &bytes));
        }
    }
}

/// Every fuzz finding, kept as a regression (`hostile_input/regressions/READER-what`, the
/// fuzz input as libFuzzer saved it), replays cleanly.
#[test]
fn fuzz_findings_stay_fixed() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/hostile_input/regressions");
    let mut replayed = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let reader = READERS
            .into_iter()
            .find(|r| name.starts_with(&format!("{}-", r.name())))
            .unwrap_or_else(|| panic!("{name}: names no reader"));
        hostile_input::fuzz_one(reader, &std::fs::read(&path).unwrap());
        replayed += 1;
    }
    assert!(replayed > 0);
}
