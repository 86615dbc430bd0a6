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

/// A BVH hierarchy of `n` joints side by side under the root (each with an end site), one
/// frame: the parse is linear in `n` (issue 23: each name was compared with every earlier one).
fn wide_bvh(n: usize) -> String {
    let mut s = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n");
    for k in 0..n {
        s += &format!("JOINT j{k}\n{{\nOFFSET 0 0.001 0\nCHANNELS 0\nEnd Site\n{{\nOFFSET 0 0 0\n}}\n}}\n");
    }
    s + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n"
}

#[divan::bench(args = [1_000, 10_000, 100_000], sample_count = 10)]
fn parse_wide_bvh(b: Bencher, n: usize) {
    let text = wide_bvh(n);
    b.counter(ItemsCount::new(n))
        .bench(|| mcplan_mocap::readers::bvh::parse_bvh(black_box(&text)).unwrap());
}
