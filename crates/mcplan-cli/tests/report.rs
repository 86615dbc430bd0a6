//! `report.html` of a plan folder without simulation, checked in headless Chromium; `mcplan
//! report` and `mcplan export` on good and bad folders. (The simulated climb's report is
//! checked in `execution.rs`, where that climb is simulated anyway.)

mod browser;
mod util;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

use mcplan_robot::ModelConfiguration;
use mcplan_trajectory::Motion;
use util::Sandbox;

/// The shipped climb planned once for the whole binary (`climb --no-simulate --out`).
fn plan_folder() -> &'static Path {
    static PLAN: OnceLock<(Sandbox, PathBuf)> = OnceLock::new();
    let (_, dir) = PLAN.get_or_init(|| {
        let s = Sandbox::new();
        let dir = s.path("plan");
        s.run(&["climb", "--no-simulate", "--json", "--out", dir.to_str().unwrap()])
            .ok();
        (s, dir)
    });
    dir
}

fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap()
}

/// A copy of the plan folder, to break.
fn copy_of_plan(s: &Sandbox) -> PathBuf {
    let dir = s.path("copy");
    std::fs::create_dir_all(&dir).unwrap();
    for e in std::fs::read_dir(plan_folder()).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
    }
    dir
}

/// `mcplan kinematics` of the planned configuration at `t`: the world position of `frame`.
fn kinematics(s: &Sandbox, motion: &Motion, t: f64, frame: &str) -> [f64; 3] {
    let mut joints = vec![0.0; motion.trajectory.joint_count()];
    motion.trajectory.position_at(t, &mut joints);
    let config = mcplan_trajectory::NamedConfiguration {
        base: motion.base_at(t),
        joints: motion.trajectory.joint_names.iter().cloned().zip(joints).collect(),
    };
    let path = s.write("q.json", &serde_json::to_string(&config).unwrap());
    let out = s.run(&[
        "kinematics",
        "--robot",
        &motion.robot,
        "--config",
        path.to_str().unwrap(),
        "--frames",
        frame,
    ]);
    let v: serde_json::Value = serde_json::from_str(out.ok()).unwrap();
    serde_json::from_value(v["frames"][0]["position"].clone()).unwrap()
}

#[test]
fn the_report_of_a_plan_without_simulation_plays_the_plan_in_a_browser() {
    let dir = plan_folder();
    let page = dir.join("report.html");
    assert!(page.is_file(), "climb --out writes report.html");
    let chromium = browser::Chromium::start();
    let (tab, errors) = chromium.open(&page);
    let load = browser::wait_ready(&tab, &errors, Duration::from_secs(5));
    let (paint, frame) = browser::paint_times(&tab);
    eprintln!("ready after {load:?}; first contentful paint {paint:.0} ms, first 3-D frame {frame:.0} ms");
    assert_eq!(
        browser::eval(
            &tab,
            "String(window.mcplan.renderer.getContext() instanceof WebGL2RenderingContext)"
        ),
        "true"
    );
    let motion = Motion::from_json(&read(dir, "motion.json")).unwrap();
    // The planned robot's hands where `mcplan kinematics` puts them (sample times: 25 Hz).
    let s = Sandbox::new();
    for t in [40.0, 200.0, 360.0] {
        for frame in ["LHand", "RHand"] {
            let page = browser::world_position(&tab, "planned", &format!("contact:{frame}"), t);
            let fk = kinematics(&s, &motion, t, frame);
            let d = (0..3).map(|k| (page[k] - fk[k]).powi(2)).sum::<f64>().sqrt();
            assert!(d < 1e-3, "{frame} at {t} s: page {page:?}, kinematics {fk:?}");
        }
    }
    // The robot's part of the picture moves; the rest of the scene does not.
    let moved = browser::changed_pixels(&tab, 40.0, 200.0, true);
    let still = browser::changed_pixels(&tab, 40.0, 200.0, false);
    assert!(
        moved > 2000 && still == 0,
        "changed pixels: {moved} with the robot, {still} without"
    );
    // No simulation: no simulated robot, no simulation plots.
    assert_eq!(
        browser::eval(&tab, "String(!!window.mcplan.scene.getObjectByName('simulated'))"),
        "false"
    );
    let ids = browser::eval_json(&tab, "window.mcplan.plotIds()");
    assert_eq!(ids, serde_json::json!(["keyframes", "com_margin", "contacts"]));
    check_plan_plots(&tab, dir, &motion);
    let seen = errors.lock().unwrap().clone();
    assert!(seen.is_empty(), "{seen:?}");
}

/// The plan's plots hold the numbers of the files they were made from.
fn check_plan_plots(tab: &headless_chrome::Tab, dir: &Path, motion: &Motion) {
    let keyframes: mcplan_plan::KeyFrames = serde_json::from_str(&read(dir, "keyframes.json")).unwrap();
    let series = browser::plot_series(tab, "keyframes");
    let states: Vec<f64> = keyframes.states.iter().map(|k| k.index as f64).collect();
    let cost: Vec<Option<f64>> = keyframes
        .states
        .iter()
        .map(|k| k.cost_history.last().copied())
        .collect();
    assert_eq!((&series[0].0[..], &series[0].1, &series[0].2), ("Ls", &states, &cost));
    for (name, x, y) in &series[1..] {
        let contact = name.strip_prefix("d ").unwrap();
        let (xs, ys): (Vec<f64>, Vec<Option<f64>>) = keyframes
            .states
            .iter()
            .filter_map(|k| {
                k.contacts
                    .iter()
                    .find(|c| c.name == contact)
                    .map(|c| (k.index as f64, Some(c.projection_distance)))
            })
            .unzip();
        assert_eq!((x, y), (&xs, &ys), "{name}");
    }
    // The planned CoM margin never goes below the validation's minimum (at 100 Hz, the plot
    // at 25 Hz), and comes within 5 mm of it.
    let summary: serde_json::Value = serde_json::from_str(&read(dir, "summary.json")).unwrap();
    let min = summary["validation"]["min_com_margin"]["value"].as_f64().unwrap();
    let (_, x, y) = &browser::plot_series(tab, "com_margin")[0];
    assert_eq!(x.last().copied(), Some(motion.duration));
    let lowest = y.iter().flatten().fold(f64::INFINITY, |a, &b| a.min(b));
    assert!(
        lowest >= min - 1e-6 && lowest < min + 5e-3,
        "plot {lowest}, validation {min}"
    );
    // The contact timeline's bars are motion.json's phases.
    let gantt = browser::eval_json(tab, "window.mcplan.plot('contacts')");
    let rows: Vec<String> = serde_json::from_value(gantt["rows"].clone()).unwrap();
    let bars: Vec<(String, f64, f64)> = gantt["intervals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            (
                rows[i["row"].as_u64().unwrap() as usize].clone(),
                i["start"].as_f64().unwrap(),
                i["end"].as_f64().unwrap(),
            )
        })
        .collect();
    let phases: Vec<(String, f64, f64)> = motion
        .contact_phases
        .iter()
        .map(|p| (p.contact.clone(), p.start, p.end))
        .collect();
    assert_eq!(bars, phases);
}

/// A plan folder (`nowhere`: none), the file broken and its text, and what the error says.
type Case<'a> = (&'a str, Option<(&'a str, &'a str)>, &'a str);

#[test]
fn report_rebuilds_the_same_page_and_refuses_bad_folders_with_one_line() {
    let dir = plan_folder();
    let s = Sandbox::new();
    let copy = copy_of_plan(&s);
    std::fs::remove_file(copy.join("report.html")).unwrap();
    let out = s.run(&["report", copy.to_str().unwrap()]);
    assert!(out.ok().starts_with("wrote "), "{}", out.stdout);
    // Same inputs, same page: byte for byte.
    assert!(
        read(&copy, "report.html") == read(dir, "report.html"),
        "report DIR differs from climb's"
    );
    // Optional files missing: still a report.
    for f in ["keyframes.json", "transitions.json", "summary.json", "scene.toml"] {
        std::fs::remove_file(copy.join(f)).unwrap();
    }
    s.run(&["report", copy.to_str().unwrap()]).ok();
    // Broken: one line naming the file, nothing written.
    let missing = s.path("nowhere");
    let cases: Vec<Case> = vec![
        ("nowhere", None, "does not exist"),
        ("copy", Some(("motion.json", "{")), "motion.json is not a valid motion"),
        ("copy", Some(("keyframes.json", "[1, 2]")), "keyframes.json"),
        ("copy", Some(("summary.json", "{\"validation\": 3}")), "summary.json"),
        (
            "copy",
            Some(("simulation.json", "{\"engine\": \"rapier\"}")),
            "simulation.json",
        ),
        ("copy", Some(("scene.toml", "[ground]\nheight = \"x\"")), "scene.toml"),
    ];
    for (folder, broken, expected) in cases {
        let target = if folder == "nowhere" {
            missing.clone()
        } else {
            copy_of_plan(&s)
        };
        if let Some((file, text)) = broken {
            std::fs::write(target.join(file), text).unwrap();
            let _ = std::fs::remove_file(target.join("report.html"));
        }
        let run = s.run(&["report", target.to_str().unwrap()]);
        let line = run.error_line();
        assert!(
            line.starts_with("mcplan: ") && line.contains(expected),
            "{expected}: {line}"
        );
        assert!(!target.join("report.html").exists(), "{expected}: nothing written");
    }
    let empty = s.path("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let line = s.run(&["report", empty.to_str().unwrap()]).error_line().to_string();
    assert!(line.contains("has no motion.json"), "{line}");
}

#[test]
fn export_writes_the_keyframes_as_mjcf_keys_and_the_trajectory_for_mujoco_and_ros2() {
    let dir = plan_folder();
    let s = Sandbox::new();
    let (mj, yaml) = (s.path("mj"), s.path("ros/climb.yaml"));
    let plan = dir.to_str().unwrap();
    s.run(&[
        "export",
        "--plan",
        plan,
        "--mjcf",
        mj.to_str().unwrap(),
        "--ros2",
        yaml.to_str().unwrap(),
    ])
    .ok();
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let keyframes: mcplan_plan::KeyFrames = serde_json::from_str(&read(dir, "keyframes.json")).unwrap();
    let motion = Motion::from_json(&read(dir, "motion.json")).unwrap();
    // One <key> per stable key-frame, its qpos the key-frame's configuration in MuJoCo's order.
    let xml = read(&mj, "climb.xml");
    let keys: Vec<&str> = xml.lines().filter(|l| l.starts_with("<key ")).collect();
    let stable: Vec<&mcplan_plan::keyframe::KeyFrame> = keyframes.stable().collect();
    assert_eq!(keys.len(), stable.len());
    let names = mcplan_sim::mjcf_qpos_names(model);
    for (line, k) in keys.iter().zip(&stable) {
        assert!(line.contains(&format!("name=\"state{}\"", k.index)), "{line}");
        let qpos: Vec<f64> = attribute(line, "qpos").split(' ').map(|v| v.parse().unwrap()).collect();
        assert_eq!(qpos.len(), names.len());
        let q = k.configuration.to_q(model).unwrap();
        for (j, name) in model.joints.iter().enumerate() {
            let at = names.iter().position(|n| *n == name.name).unwrap();
            assert_eq!(qpos[at], q[model.q_index(mcplan_model::JointId(j))], "{}", name.name);
        }
        // The base: position, then the quaternion w first (normalised by to_q).
        let base = k.configuration.base.as_ref().unwrap();
        let [x, y, z, w] = base.quaternion_xyzw;
        let expected = [base.position[0], base.position[1], base.position[2], w, x, y, z];
        assert!(
            qpos[..7].iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-12),
            "{:?}",
            &qpos[..7]
        );
    }
    // trajectory_qpos.csv: time then qpos by name, at 100 Hz, the first row the start.
    let csv = read(&mj, "trajectory_qpos.csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), format!("time,{}", names.join(",")));
    assert_eq!(
        csv.lines().count() - 1,
        (motion.duration * 100.0).floor() as usize + 1 + usize::from((motion.duration * 100.0).fract() > 1e-7)
    );
    let first: Vec<f64> = lines.next().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let q0 = mcplan_sim::initial_configuration(&robot, &motion).unwrap();
    assert_eq!(first[1..], mcplan_sim::mjcf_qpos(model, &q0)[..]);
    // The ROS 2 message: the joint names, one point per waypoint at its knot, at rest.
    let ros = std::fs::read_to_string(&yaml).unwrap();
    check_joint_trajectory(&ros, &motion);
    // Bad requests: one line, nothing written.
    for (args, expected) in [
        (vec!["export", "--plan", plan], "nothing to export"),
        (
            vec!["export", "--plan", "missing", "--ros2", "x.yaml"],
            "does not exist",
        ),
        (
            vec!["export", "--plan", plan, "--ros2", "y.yaml", "--rate", "0"],
            "--rate",
        ),
    ] {
        let line = s.run(&args).error_line().to_string();
        assert!(line.contains(expected), "{args:?}: {line}");
    }
    assert!(!s.path("x.yaml").exists() && !s.path("y.yaml").exists());
}

/// The value of XML attribute `name` on `line`.
fn attribute<'a>(line: &'a str, name: &str) -> &'a str {
    let start = line.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
    &line[start..start + line[start..].find('"').unwrap()]
}

/// `trajectory_msgs/msg/JointTrajectory` YAML against the motion's spline.
fn check_joint_trajectory(yaml: &str, motion: &Motion) {
    let names: Vec<String> = motion.trajectory.joint_names.iter().map(|n| format!("'{n}'")).collect();
    assert!(yaml.contains(&format!("joint_names: [{}]\n", names.join(", "))));
    let list = |line: &str, key: &str| -> Vec<f64> {
        let inner = line
            .trim()
            .strip_prefix(key)
            .unwrap()
            .trim()
            .trim_start_matches('[')
            .trim_end_matches(']');
        inner
            .split(", ")
            .filter(|v| !v.is_empty())
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let lines: Vec<&str> = yaml.lines().collect();
    let starts: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].starts_with("- positions: "))
        .collect();
    assert_eq!(starts.len(), motion.trajectory.waypoints.len());
    for (k, &i) in starts.iter().enumerate() {
        assert_eq!(list(lines[i], "- positions:"), motion.trajectory.waypoints[k]);
        assert!(list(lines[i + 1], "velocities:").iter().all(|&v| v == 0.0));
        let sec: f64 = lines[i + 5].trim().strip_prefix("sec: ").unwrap().parse().unwrap();
        let nanosec: f64 = lines[i + 6].trim().strip_prefix("nanosec: ").unwrap().parse().unwrap();
        assert!(
            (sec + nanosec * 1e-9 - motion.trajectory.knots[k]).abs() < 1e-9,
            "point {k}"
        );
    }
}
