//! Parsing and contact detection throughput on the 37 s CMU 85_12 C3D file (4499 frames at
//! 120 Hz, 41 markers): frames per second of reading alone, detection alone (no scene:
//! plateau inference included), and both.

use divan::counter::ItemsCount;
use divan::{Bencher, black_box};
use mcplan_mocap::{DetectionSettings, MappingProfile, ReadOptions, detect, read_bytes};

const FILE: &[u8] = include_bytes!("../../../assets/mocap/cmu_85_12_breakdance_long.c3d");
const FRAMES: usize = 4499;

fn main() {
    divan::main();
}

fn mapping() -> MappingProfile {
    MappingProfile::builtin("cmu41_c3d").unwrap().unwrap()
}

#[divan::bench(sample_count = 30)]
fn read_c3d(b: Bencher) {
    b.counter(ItemsCount::new(FRAMES))
        .bench(|| read_bytes("85_12.c3d", black_box(FILE), &ReadOptions::default()).unwrap());
}

#[divan::bench(sample_count = 30)]
fn detect_contacts(b: Bencher) {
    let rec = read_bytes("85_12.c3d", FILE, &ReadOptions::default()).unwrap();
    let m = mapping();
    let settings = DetectionSettings::default();
    b.counter(ItemsCount::new(FRAMES))
        .bench(|| detect(black_box(&rec), &m, None, &settings).unwrap());
}

#[divan::bench(sample_count = 30)]
fn read_and_detect(b: Bencher) {
    let m = mapping();
    let settings = DetectionSettings::default();
    b.counter(ItemsCount::new(FRAMES)).bench(|| {
        let rec = read_bytes("85_12.c3d", black_box(FILE), &m.read_options()).unwrap();
        detect(&rec, &m, None, &settings).unwrap()
    });
}
