//! Named configurations: names checked, quaternions checked, round trip with dense q.

use mcplan_model::testing::{SplitMix64, random_configuration};
use mcplan_robot::ModelConfiguration;
use mcplan_robot::{BasePose, Configuration, builtin};

#[test]
fn named_round_trip() {
    let r = builtin("coman").unwrap();
    let mut rng = SplitMix64::new(5);
    for _ in 0..50 {
        let q = random_configuration(&r.model, &mut rng);
        let named = Configuration::from_q(&r.model, &q);
        let json = serde_json::to_string(&named).unwrap();
        let back: Configuration = serde_json::from_str(&json).unwrap();
        let q2 = back.to_q(&r.model).unwrap();
        let dot: f64 = q.rows(3, 4).dot(&q2.rows(3, 4));
        assert!((dot.abs() - 1.0).abs() < 1e-12);
        assert!((q.rows(0, 3) - q2.rows(0, 3)).amax() < 1e-15);
        assert!((q.rows(7, 23) - q2.rows(7, 23)).amax() == 0.0);
    }
}

#[test]
fn missing_joints_are_zero_and_missing_base_is_the_origin() {
    let r = builtin("coman").unwrap();
    let c: Configuration = serde_json::from_str(r#"{"joints": {"LKneeSag": 0.3}}"#).unwrap();
    let q = c.to_q(&r.model).unwrap();
    assert_eq!(q[r.model.q_index(r.model.joint_id("LKneeSag").unwrap())], 0.3);
    assert_eq!(q.iter().filter(|x| **x != 0.0).count(), 2); // the knee and quaternion w
}

#[test]
fn bad_configurations_are_errors() {
    let r = builtin("coman").unwrap();
    let unknown: Configuration = serde_json::from_str(r#"{"joints": {"LKneeSagg": 0.3}}"#).unwrap();
    let e = unknown.to_q(&r.model).unwrap_err().to_string();
    assert!(e.starts_with(r#"unknown joint "LKneeSagg" (known: "#), "{e}");
    let non_unit = Configuration {
        base: Some(BasePose {
            position: [0.0; 3],
            quaternion_xyzw: [0.0, 0.0, 0.0, 0.9],
        }),
        ..Default::default()
    };
    assert_eq!(
        non_unit.to_q(&r.model).unwrap_err().to_string(),
        "base quaternion [0.0, 0.0, 0.0, 0.9] is not unit length (norm must be 1 within 1e-6)"
    );
    let nan = Configuration {
        base: Some(BasePose {
            position: [f64::NAN, 0.0, 0.0],
            quaternion_xyzw: [0.0, 0.0, 0.0, 1.0],
        }),
        ..Default::default()
    };
    assert!(nan.to_q(&r.model).is_err());
    assert!(serde_json::from_str::<Configuration>(r#"{"joints": {}, "bsae": {}}"#).is_err());
}
