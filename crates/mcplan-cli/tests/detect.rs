//! `mcplan detect`: a recording → its contact sequence table and file; bad input is a one-line
//! error with nothing written.

mod util;

use util::{Sandbox, assets};

fn mocap(name: &str) -> String {
    assets().join("mocap").join(name).display().to_string()
}

#[test]
fn the_playground_climb_prints_its_table_and_writes_json_and_toml() {
    let s = Sandbox::new();
    for ext in ["json", "toml"] {
        let out = s.path(&format!("seq.{ext}"));
        let run = s.run(&[
            "detect",
            "--mocap",
            &mocap("cmu_01_08_playground_climb_iclone.bvh"),
            "--mapping",
            "iclone_cc3_bvh",
            "--out",
            out.to_str().unwrap(),
        ]);
        let table = run.ok();
        assert!(table.starts_with("cmu_01_08_playground_climb_iclone.bvh: "), "{table}");
        assert!(table.contains("surface plateau3"), "{table}");
        assert!(table.contains("state       frames"), "{table}");
        assert!(table.contains("place RFoot on plateau1"), "{table}");
        assert!(
            table.contains("note: frame") || table.contains("note: surface"),
            "{table}"
        );
        let text = std::fs::read_to_string(&out).unwrap();
        let seq = if ext == "json" {
            mcplan_plan::ContactSequence::from_json(&text).unwrap()
        } else {
            mcplan_plan::ContactSequence::from_toml(&text).unwrap()
        };
        assert_eq!(seq.source, "cmu_01_08_playground_climb_iclone.bvh");
        let rows: Vec<&str> = table
            .lines()
            .filter(|l| l.split_whitespace().next().is_some_and(|w| w.parse::<usize>().is_ok()))
            .collect();
        assert_eq!(seq.states.len(), rows.len());
        // Each written state keeps the frames and times the table prints for it.
        for (state, row) in seq.states.iter().zip(&rows) {
            let r = state.recorded.expect("a detected state carries its recorded span");
            let printed: Vec<&str> = row.split_whitespace().skip(1).take(2).collect();
            assert_eq!(printed[0], format!("{}–{}", r.frames[0], r.frames[1]), "{row}");
            assert_eq!(printed[1], format!("{:.3}–{:.3}", r.time[0], r.time[1]), "{row}");
        }
        assert!(!s.path("seq.partial").exists());
    }
}

#[test]
fn a_scene_gives_the_surfaces() {
    let s = Sandbox::new();
    let run = s.run(&[
        "detect",
        "--mocap",
        &mocap("deepmimic/humanoid3d_crawl.txt"),
        "--mapping",
        "deepmimic_humanoid3d",
        "--scene",
        "thesis_simulation",
    ]);
    let table = run.ok();
    assert!(table.contains("surface box.top"), "{table}");
    assert!(table.contains("LKnee@ground"), "{table}");
}

#[test]
fn malformed_recordings_and_mappings_are_one_line_errors_and_write_nothing() {
    let s = Sandbox::new();
    let good = std::fs::read(mocap("cmu_85_12_breakdance_long.c3d")).unwrap();
    let truncated = s.path("cut.c3d");
    std::fs::write(&truncated, &good[..good.len() / 2]).unwrap();
    let bvh = std::fs::read_to_string(mocap("cmu_05_11_dance_dazfriendly.bvh")).unwrap();
    let bad_bvh = s.write("bad.bvh", &bvh.replacen("Frames:\t592", "Frames:\t600", 1));
    let bad_mapping = s.write("m.toml", "name = \"m\"\n[contact.LFoot]\npoints = [\"nope\"]\n");
    let syntax = s.write("s.toml", "name = \n");
    let out = s.path("never.json");
    let out_s = out.to_str().unwrap();
    for (args, what) in [
        (
            vec!["--mocap", truncated.to_str().unwrap(), "--mapping", "cmu41_c3d"],
            "truncated",
        ),
        (
            vec!["--mocap", bad_bvh.to_str().unwrap(), "--mapping", "cgspeed_cmu_bvh"],
            "Frames: 600",
        ),
        (
            vec![
                "--mocap",
                &mocap("cmu_85_12_breakdance_long.c3d"),
                "--mapping",
                bad_mapping.to_str().unwrap(),
            ],
            "point \"nope\"",
        ),
        (
            vec![
                "--mocap",
                &mocap("cmu_85_12_breakdance_long.c3d"),
                "--mapping",
                syntax.to_str().unwrap(),
            ],
            "line 1",
        ),
        (
            vec!["--mocap", &mocap("cmu_85_12_breakdance_long.c3d"), "--mapping", "vicon"],
            "unknown mapping",
        ),
        (vec!["--mocap", "missing.c3d", "--mapping", "cmu41_c3d"], "missing.c3d"),
        (
            vec!["--mocap", &mocap("README.md"), "--mapping", "cmu41_c3d"],
            "unknown recording format",
        ),
    ] {
        let mut full = vec!["detect"];
        full.extend(&args);
        full.extend(["--out", out_s]);
        let run = s.run(&full);
        let line = run.error_line();
        assert!(line.starts_with("mcplan: ") && line.contains(what), "{args:?}: {line}");
        assert!(!out.exists(), "{args:?} wrote {out_s}");
    }
    let run = s.run(&[
        "detect",
        "--mocap",
        &mocap("cmu_85_12_breakdance_long.c3d"),
        "--mapping",
        "cmu41_c3d",
        "--out",
        s.path("x.yaml").to_str().unwrap(),
    ]);
    assert!(run.error_line().contains(".json or .toml"));
    let run = s.run(&["detect", "--mapping", "cmu41_c3d"]);
    assert_eq!(run.code, 2, "usage error: {}", run.stderr);
}
