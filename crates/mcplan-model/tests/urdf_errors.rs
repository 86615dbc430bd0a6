//! Malformed URDFs: each gives a clear error, never a panic or an abort.

mod common;

use mcplan_model::{ModelError, UrdfOptions, model_from_urdf};

fn link(name: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#
    )
}

fn joint(name: &str, parent: &str, child: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 0.1"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!(r#"<robot name="t">{}</robot>"#, parts.concat())
}

fn load(xml: &str) -> Result<mcplan_model::Model, ModelError> {
    model_from_urdf(xml, &UrdfOptions::floating(), None)
}

fn message(xml: &str) -> String {
    let e = load(xml).expect_err("must be rejected").to_string();
    assert!(!e.contains('\n'), "one-line message: {e:?}");
    e
}

#[test]
fn a_valid_chain_loads() {
    let m = load(&robot(&[link("a"), link("b"), joint("j", "a", "b", "0 0 1")])).unwrap();
    assert_eq!(m.joints.len(), 1);
}

#[test]
fn unknown_parent_link() {
    let e = message(&robot(&[link("a"), link("b"), joint("j", "nope", "b", "0 0 1")]));
    assert_eq!(e, r#"joint "j" has unknown parent link "nope""#);
}

#[test]
fn unknown_child_link() {
    let e = message(&robot(&[link("a"), joint("j", "a", "ghost", "0 0 1")]));
    assert!(e.contains("unknown child link \"ghost\""), "{e}");
}

#[test]
fn a_cycle() {
    // a is the root; b -> c -> b is a loop hanging nowhere.
    let e = message(&robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("j1", "b", "c", "0 0 1"),
        joint("j2", "c", "b", "0 0 1"),
    ]));
    assert!(e.contains("cycle"), "{e}");
    // A link with two parents closes a loop too.
    let e = message(&robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("j1", "a", "b", "0 0 1"),
        joint("j2", "a", "c", "0 0 1"),
        joint("j3", "b", "c", "0 0 1"),
    ]));
    assert!(e.contains("child of two joints"), "{e}");
}

#[test]
fn two_roots() {
    let e = message(&robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("j", "a", "b", "0 0 1"),
    ]));
    assert_eq!(e, "URDF has 2 root links (a, c); a robot is one tree");
}

#[test]
fn a_zero_axis() {
    let e = message(&robot(&[link("a"), link("b"), joint("j", "a", "b", "0 0 0")]));
    assert_eq!(e, r#"joint "j" has a zero or non-finite axis"#);
}

#[test]
fn a_mesh_that_cannot_be_read() {
    let xml = robot(&[
        r#"<link name="a"><collision><geometry><mesh filename="missing.stl"/></geometry></collision></link>"#
            .to_string(),
    ]);
    let mut loader = |name: &str| -> Result<Vec<u8>, String> { Err(format!("cannot open {name}")) };
    let e = model_from_urdf(&xml, &UrdfOptions::floating(), Some(&mut loader))
        .unwrap_err()
        .to_string();
    assert_eq!(e, r#"mesh "missing.stl" of link "a": cannot open missing.stl"#);
    let mut garbage = |_: &str| -> Result<Vec<u8>, String> { Ok(b"not a mesh".to_vec()) };
    let e = model_from_urdf(&xml, &UrdfOptions::floating(), Some(&mut garbage))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not an STL file"), "{e}");
    let dae = xml.replace("missing.stl", "x.dae");
    let e = model_from_urdf(&dae, &UrdfOptions::floating(), Some(&mut garbage))
        .unwrap_err()
        .to_string();
    assert!(e.contains("only STL"), "{e}");
}

#[test]
fn bad_numbers() {
    let neg_mass = robot(&[r#"<link name="a"><inertial><mass value="-2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#.to_string()]);
    assert!(message(&neg_mass).contains("mass -2"));
    let inverted = robot(&[
        link("a"),
        link("b"),
        joint("j", "a", "b", "0 0 1").replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#),
    ]);
    assert!(message(&inverted).contains("inverted limits"));
    let nan_origin = robot(&[
        link("a"),
        link("b"),
        joint("j", "a", "b", "0 0 1").replace(r#"xyz="0 0 0.1""#, r#"xyz="0 NaN 0.1""#),
    ]);
    assert_eq!(
        message(&nan_origin),
        r#"attribute xyz="0 NaN 0.1" holds a non-finite number"#
    );
    let zero_box = robot(&[
        r#"<link name="a"><collision><geometry><box size="0 1 1"/></geometry></collision></link>"#.to_string(),
    ]);
    assert!(message(&zero_box).contains("must be positive"));
}

#[test]
fn duplicate_names_and_unsupported_joints() {
    assert!(message(&robot(&[link("a"), link("a")])).contains("duplicate link name"));
    let e = message(&robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("j", "a", "b", "0 0 1"),
        joint("j", "a", "c", "0 0 1"),
    ]));
    assert!(e.contains("duplicate joint name"), "{e}");
    let floating = robot(&[
        link("a"),
        link("b"),
        joint("j", "a", "b", "0 0 1").replace("revolute", "floating"),
    ]);
    assert!(message(&floating).contains("unsupported type floating"));
}

#[test]
fn not_xml_and_empty() {
    assert!(message("this is not xml").starts_with("invalid URDF"));
    assert!(message(r#"<robot name="x"></robot>"#).contains("no links"));
    assert!(message("").starts_with("invalid URDF"));
}

#[test]
fn deep_nesting_is_refused_before_parsing() {
    // urdf-rs would overflow its stack (an uncatchable abort) on this.
    let depth = 100_000;
    let xml = format!(
        r#"<robot name="x">{}{}</robot>"#,
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    assert!(message(&xml).contains("nested deeper"));
}

fn link_with(name: &str, mass: &str, inertia: &str) -> String {
    format!(r#"<link name="{name}"><inertial><mass value="{mass}"/><inertia {inertia}/></inertial></link>"#)
}

/// Issue 23: impossible values, each refused at load with one message. The ones refused before
/// the plausibility pass are named here too, so the class is in one place.
#[test]
fn physically_impossible_models_are_refused() {
    let chain = |b: String| robot(&[link("a"), b, joint("j", "a", "b", "0 0 1")]);
    // A negative principal moment (ixx < 0), as on the diagonal and through a product.
    let e = message(&chain(link_with(
        "b",
        "1",
        r#"ixx="-0.1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#,
    )));
    assert!(
        e.starts_with(r#"link "b" has an impossible inertia: principal moment"#) && e.contains("not positive definite"),
        "{e}"
    );
    let e = message(&chain(link_with(
        "b",
        "1",
        r#"ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1""#,
    )));
    assert!(e.contains("negative"), "{e}");
    // Mass without rotational inertia (a point mass): singular.
    let e = message(&chain(link_with(
        "b",
        "1",
        r#"ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0""#,
    )));
    assert!(e.contains("not positive definite"), "{e}");
    // The triangle inequality: izz > ixx + iyy.
    let e = message(&chain(link_with(
        "b",
        "1",
        r#"ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.3""#,
    )));
    assert!(e.contains("triangle inequality"), "{e}");
    // A thin disc sits on it, and loads.
    load(&chain(link_with(
        "b",
        "1",
        r#"ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.2""#,
    )))
    .unwrap();
    // Refused before this pass: negative mass, lower > upper, a zero axis, mesh scale 0.
    let neg_mass = chain(link_with(
        "b",
        "-2",
        r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#,
    ));
    assert_eq!(
        message(&neg_mass),
        r#"link "b" has mass -2; masses must be finite and non-negative"#
    );
    let inverted = robot(&[
        link("a"),
        link("b"),
        joint("j", "a", "b", "0 0 1").replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#),
    ]);
    assert_eq!(message(&inverted), r#"joint "j" has inverted limits [1, -1]"#);
    assert_eq!(
        message(&robot(&[link("a"), link("b"), joint("j", "a", "b", "0 0 0")])),
        r#"joint "j" has a zero or non-finite axis"#
    );
    let scaled = robot(&[
        r#"<link name="a"><collision><geometry><mesh filename="m.stl" scale="1 0 1"/></geometry></collision></link>"#
            .to_string(),
    ]);
    let mut loader = |_: &str| -> Result<Vec<u8>, String> { Ok(Vec::new()) };
    let e = model_from_urdf(&scaled, &UrdfOptions::floating(), Some(&mut loader))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with(r#"mesh "m.stl" of link "a": bad scale"#), "{e}");
}

/// A massless link between two joints (a 2-DOF hip) keeps loading; a massless moving link
/// that carries nothing does not, nor does a floating robot without any mass.
#[test]
fn massless_links_are_refused_only_where_they_carry_nothing() {
    let massless = |name: &str| format!(r#"<link name="{name}"/>"#);
    let hip = robot(&[
        link("pelvis"),
        massless("hip_roll_link"),
        link("thigh"),
        joint("roll", "pelvis", "hip_roll_link", "1 0 0"),
        joint("pitch", "hip_roll_link", "thigh", "0 1 0"),
    ]);
    assert_eq!(load(&hip).unwrap().joints.len(), 2);
    // Massless through a fixed joint too: the sensor frame joins its body.
    let sensor = robot(&[
        link("a"),
        link("b"),
        massless("imu"),
        joint("j", "a", "b", "0 0 1"),
        r#"<joint name="f" type="fixed"><parent link="b"/><child link="imu"/></joint>"#.to_string(),
    ]);
    load(&sensor).unwrap();
    // A massless chain end on a moving joint, after a massless link: refused at the first.
    let dangling = robot(&[
        link("a"),
        massless("b"),
        massless("c"),
        joint("j", "a", "b", "0 0 1"),
        joint("k", "b", "c", "0 1 0"),
    ]);
    assert_eq!(
        message(&dangling),
        r#"link "b" has no mass and carries nothing with inertia, so joint "j" moves nothing (give it or a link below it a mass)"#
    );
    // Its mass may come through a fixed child.
    let welded = robot(&[
        link("a"),
        massless("b"),
        link("tool"),
        joint("j", "a", "b", "0 0 1"),
        r#"<joint name="f" type="fixed"><parent link="b"/><child link="tool"/><origin xyz="0 0 0.2"/></joint>"#
            .to_string(),
    ]);
    load(&welded).unwrap();
    let e = message(&robot(&[massless("a")]));
    assert!(e.contains("the floating root moves nothing"), "{e}");
    let fixed = mcplan_model::RootJoint::Fixed(mcplan_model::math::Iso3::identity());
    let options = UrdfOptions {
        root: fixed,
        cylinders_as_capsules: false,
    };
    model_from_urdf(&robot(&[massless("a")]), &options, None).unwrap();
}

/// The shipped robots pass every plausibility check (each link's inertia and each subtree).
#[test]
fn the_shipped_models_are_plausible() {
    for xml in [
        common::COMAN23,
        common::COMAN23_CAPSULES,
        common::COMAN29,
        common::COMAN29_CAPSULES,
    ] {
        load(xml).unwrap();
    }
}

/// A non-finite number anywhere in an attribute is refused, whether or not the loader uses it
/// (limits, dynamics, visuals); names may read like numbers.
#[test]
fn non_finite_numbers_are_refused_in_every_attribute() {
    let base = robot(&[link("a"), link("b"), joint("j", "a", "b", "0 0 1")]);
    for (from, to) in [
        (r#"effort="1""#, r#"effort="nan""#),
        (r#"velocity="1""#, r#"velocity="inf""#),
        (r#"xyz="0 0 0.1""#, r#"xyz="0 0 1e999""#),
        (r#"ixx="1""#, r#"ixx="-inf""#),
    ] {
        let e = message(&base.replacen(from, to, 1));
        assert!(e.contains("holds a non-finite number"), "{to}: {e}");
    }
    let visual = base.replacen(
        "</link>",
        r#"<visual><origin xyz="nan 0 0"/><geometry><box size="1 1 1"/></geometry></visual></link>"#,
        1,
    );
    assert_eq!(message(&visual), r#"attribute xyz="nan 0 0" holds a non-finite number"#);
    load(
        &base
            .replace(r#"link name="b""#, r#"link name="inf""#)
            .replace(r#"child link="b""#, r#"child link="inf""#),
    )
    .unwrap();
}
