//! Resource bounds (issue 23, ARCHITECTURE.md "Hostile input and limits"): the largest
//! recording, text input, scene, plan and simulated motion the tools accept; beyond them a
//! one-line error naming the limit, and nothing written. Oversized files are sparse (their
//! size is refused before a byte is read).

mod util;

use util::Sandbox;

fn sparse(s: &Sandbox, name: &str, bytes: u64) -> String {
    let p = s.path(name);
    std::fs::File::create(&p).unwrap().set_len(bytes).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn oversized_files_are_refused_naming_the_limit() {
    let s = Sandbox::new();
    let out = s.path("never.json");
    let big_c3d = sparse(&s, "big.c3d", (256 << 20) + 1);
    let run = s.run(&[
        "detect",
        "--mocap",
        &big_c3d,
        "--mapping",
        "cmu41_c3d",
        "--out",
        out.to_str().unwrap(),
    ]);
    let line = run.error_line();
    assert!(
        line.contains("larger than the 268435456 byte limit for recordings (MAX_FILE_BYTES)"),
        "{line}"
    );
    let big_scene = sparse(&s, "big.toml", (64 << 20) + 1);
    let run = s.run(&["climb", "--no-simulate", "--scene", &big_scene, "--out", "never"]);
    let line = run.error_line();
    assert!(
        line.contains("more than the 64 MiB limit for input files (MAX_TEXT_BYTES)"),
        "{line}"
    );
    assert!(!out.exists() && !s.path("never").exists());
}

#[test]
fn a_scene_of_too_many_obstacles_and_a_plan_of_too_many_states_are_refused() {
    let s = Sandbox::new();
    let mut scene = String::from("[ground]\nheight = 0.0\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n");
    for k in 0..=mcplan_scene::MAX_OBSTACLES {
        scene += &format!(
            "[[obstacle]]\nname = \"b{k}\"\ncenter = [{}, 2.0, 0.05]\nsize = [0.05, 0.05, 0.1]\nyaw = 0.0\nfriction = 0.8\n",
            1.0 + 0.1 * k as f64
        );
    }
    let path = s.write("crowded.toml", &scene);
    let line = s
        .run(&["climb", "--no-simulate", "--scene", path.to_str().unwrap()])
        .error_line()
        .to_string();
    assert!(line.contains("257 obstacles, more than the limit of 256"), "{line}");

    let state = "[[state]]\nlabel = \"G\"\naction = \"stand\"\n[[state.contact]]\nname = \"LFoot\"\nsurface = \"ground\"\nposition = [0.0, 0.1, 0.0]\n";
    let demo = format!("source = \"authored\"\nscale = 1.0\n{}", state.repeat(1001));
    let path = s.write("long.toml", &demo);
    let line = s
        .run(&["climb", "--no-simulate", "--demo", path.to_str().unwrap()])
        .error_line()
        .to_string();
    assert!(line.contains("1001 states, more than the limit of 1000"), "{line}");
}

/// A BVH whose joints cost no bytes per frame: 8193 joints (and their end sites) over 2100
/// one-value frames would be 34 M samples from a 0.4 MB file.
#[test]
fn a_recording_of_too_many_samples_is_refused_before_it_is_built() {
    let mut bvh = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n");
    for k in 0..8192 {
        bvh += &format!("JOINT j{k}\n{{\nOFFSET 0 0.001 0\nCHANNELS 0\nEnd Site\n{{\nOFFSET 0 0 0\n}}\n}}\n");
    }
    bvh += "}\nMOTION\nFrames: 2100\nFrame Time: 0.01\n";
    bvh += &"0\n".repeat(2100);
    let options = mcplan_mocap::ReadOptions {
        units: Some(mcplan_mocap::LengthUnit::Metre),
        ..mcplan_mocap::ReadOptions::default()
    };
    let e = mcplan_mocap::read_bytes("x.bvh", bvh.as_bytes(), &options)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!(
            "more than the limit of {} samples",
            mcplan_mocap::MAX_RECORDING_SAMPLES
        )),
        "{e}"
    );
}
