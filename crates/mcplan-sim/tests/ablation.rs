//! What the two engineering choices of DESIGN.md §7 buy: gravity feed-forward (and its
//! contact share) and implicit actuation / armature. Measured, printed, and bounded.

mod common;

use mcplan_scene::Scene;
use mcplan_sim::{Actuation, GravityCompensation, SimulationReport, SimulationSettings, simulate};

fn flat() -> Scene {
    Scene::from_toml("[ground]\nheight = 0.0\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n").unwrap()
}

fn run(settings: SimulationSettings, seconds: f64, knee: Option<f64>) -> SimulationReport {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = match knee {
        None => common::hold_home(&robot, seconds),
        Some(k) => common::crouch(&robot, k, 0.2),
    };
    let settings = SimulationSettings {
        settle_time: if knee.is_some() { seconds } else { 0.0 },
        ..settings
    };
    match simulate(&robot, &flat(), &motion, &settings) {
        Ok((r, _)) => r,
        Err(e) => panic!("{e}"),
    }
}

fn knee_sag(r: &SimulationReport) -> f64 {
    r.tracking
        .iter()
        .filter(|t| t.joint.contains("Knee"))
        .map(|t| t.max)
        .fold(0.0, f64::max)
}

fn line(name: &str, r: &SimulationReport) {
    eprintln!(
        "{name:40} fell {:?}  knee max err {:.4}  worst rms {:.4}  losses {}",
        r.fell.as_ref().map(|f| (f.time, f.reason.clone())),
        knee_sag(r),
        r.tracking_rms_max,
        r.contact_losses.len()
    );
}

#[test]
fn gravity_compensation_variants_at_home() {
    let contact = run(SimulationSettings::default(), 3.0, None);
    let off = run(
        SimulationSettings {
            gravity_compensation: GravityCompensation::Off,
            ..Default::default()
        },
        3.0,
        None,
    );
    let ignore = run(
        SimulationSettings {
            gravity_compensation: GravityCompensation::IgnoreContacts,
            ..Default::default()
        },
        3.0,
        None,
    );
    line("home, contact-aware compensation", &contact);
    line("home, thesis gains alone", &off);
    line("home, compensation ignoring contacts", &ignore);
    // Measured (DESIGN.md §7 saw the same in MuJoCo): the thesis gains alone let the knees
    // sag ~0.26 rad and the robot falls within 2 s; compensation that ignores the contacts
    // pushes the legs the wrong way and it falls too; with the contact share it stands.
    assert!(contact.fell.is_none());
    assert!(knee_sag(&contact) < 0.01);
    assert!(knee_sag(&off) > 10.0 * knee_sag(&contact));
    assert!(off.fell.as_ref().is_some_and(|f| f.time < 3.0), "{:?}", off.fell);
    assert!(ignore.fell.as_ref().is_some_and(|f| f.time < 3.0), "{:?}", ignore.fell);
}

#[test]
fn explicit_actuation_needs_armature() {
    let implicit = run(SimulationSettings::default(), 2.0, None);
    let explicit = run(
        SimulationSettings {
            actuation: Actuation::Explicit,
            ..Default::default()
        },
        2.0,
        None,
    );
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::hold_home(&robot, 2.0);
    let bare = simulate(
        &robot,
        &flat(),
        &motion,
        &SimulationSettings {
            actuation: Actuation::Explicit,
            armature: 0.0,
            settle_time: 0.0,
            ..Default::default()
        },
    );
    line("implicit, armature 0.01", &implicit);
    line("explicit, armature 0.01", &explicit);
    match &bare {
        Ok((r, _)) => line("explicit, no armature", r),
        Err(e) => eprintln!("explicit, no armature: {e}"),
    }
    // Measured: explicit Kd 20 on light links diverges within ten steps without armature.
    assert!(implicit.fell.is_none() && explicit.fell.is_none());
    let bare_failed = match &bare {
        Err(mcplan_sim::SimError::Diverged { .. }) => true,
        Ok((r, _)) => r.fell.is_some(),
        Err(e) => panic!("{e}"),
    };
    assert!(bare_failed, "explicit PD without armature held up");
}
