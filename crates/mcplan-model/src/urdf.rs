//! URDF → [`Model`], through urdf-rs, with the validation urdf-rs does not do.
//!
//! urdf-rs accepts cycles, duplicate names, two roots, unknown links, zero axes, NaN origins,
//! negative masses and inverted limits, and overflows its stack on deeply nested XML
//! (DESIGN.md §6). Every one of those is checked here before a [`Model`] exists, and so is
//! physical plausibility (`plausibility.rs`: inertias, moving joints that carry nothing).

use std::collections::HashMap;

use crate::error::ModelError;
use crate::math::{Iso3, Real, Vec3, iso, rot_from_rpy, unit};
use crate::model::{Body, BodyId, Frame, FrameKind, Inertia, Joint, JointKind, Model, RootJoint};
use crate::shape::{CollisionShape, Geometry, parse_stl};

/// Largest URDF accepted (bytes). COMAN's is 60 kB.
pub const MAX_URDF_BYTES: usize = 16 << 20;
/// Deepest XML element nesting accepted; URDF needs about 5.
pub const MAX_XML_DEPTH: usize = 64;

/// How to read a URDF.
#[derive(Clone, Copy, Debug)]
pub struct UrdfOptions {
    /// Free-flyer or fixed root.
    pub root: RootJoint,
    /// Read every collision `<cylinder>` as a capsule (COMAN's `*_capsules.urdf`).
    pub cylinders_as_capsules: bool,
}

impl UrdfOptions {
    /// A free-flying humanoid with the URDF's own shapes.
    pub fn floating() -> Self {
        Self {
            root: RootJoint::FreeFlyer,
            cylinders_as_capsules: false,
        }
    }
}

/// Supplies the bytes of a mesh named in the URDF (`filename` as written there). The edge of
/// the program decides where files live; this crate never opens one.
pub type MeshLoader<'a> = dyn FnMut(&str) -> Result<Vec<u8>, String> + 'a;

/// Builds a [`Model`] from URDF text.
///
/// Fixed joints are merged: their child links become frames of the parent body and their
/// masses and shapes join it. `meshes` reads mesh collision shapes (binary or ASCII STL);
/// with `None` mesh shapes are left out.
pub fn model_from_urdf(
    xml: &str,
    options: &UrdfOptions,
    meshes: Option<&mut MeshLoader<'_>>,
) -> Result<Model, ModelError> {
    precheck_xml(xml)?;
    crate::plausibility::check_finite_numbers(xml)?;
    let robot = urdf_rs::read_from_string(xml).map_err(|e| ModelError::Parse(one_line(&e.to_string())))?;
    build(&robot, options, meshes)
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Bounds size and nesting depth so the XML parser cannot overflow its stack.
fn precheck_xml(xml: &str) -> Result<(), ModelError> {
    if xml.len() > MAX_URDF_BYTES {
        return Err(ModelError::TooComplex(format!(
            "{} bytes, the limit is {}",
            xml.len(),
            MAX_URDF_BYTES
        )));
    }
    let bytes = xml.as_bytes();
    let mut depth: usize = 0;
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'<' {
            let next = bytes.get(i + 1).copied();
            let end = match memchr_gt(&bytes[i..]) {
                Some(e) => i + e,
                None => break, // the parser reports the truncation
            };
            match next {
                Some(b'/') => depth = depth.saturating_sub(1),
                Some(b'?') | Some(b'!') => {}
                _ => {
                    if bytes[end - 1] != b'/' {
                        depth += 1;
                        if depth > MAX_XML_DEPTH {
                            return Err(ModelError::TooComplex(format!(
                                "XML nested deeper than {MAX_XML_DEPTH} elements"
                            )));
                        }
                    }
                }
            }
            i = end + 1;
        } else {
            i += 1;
        }
    }
    Ok(())
}

fn memchr_gt(s: &[u8]) -> Option<usize> {
    s.iter().position(|&b| b == b'>')
}

fn vec3(v: &urdf_rs::Vec3) -> Vec3 {
    Vec3::new(v.0[0], v.0[1], v.0[2])
}

fn pose(p: &urdf_rs::Pose, what: &str) -> Result<Iso3, ModelError> {
    let xyz = vec3(&p.xyz);
    if !xyz.iter().chain(p.rpy.0.iter()).all(|c| c.is_finite()) {
        return Err(ModelError::InvalidValue(format!("{what} has a non-finite origin")));
    }
    Ok(iso(xyz, rot_from_rpy(p.rpy.0)))
}

fn positive(value: Real, what: impl Fn() -> String) -> Result<Real, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::InvalidValue(format!(
            "{} must be positive, got {value}",
            what()
        )))
    }
}

fn build(
    robot: &urdf_rs::Robot,
    options: &UrdfOptions,
    mut meshes: Option<&mut MeshLoader<'_>>,
) -> Result<Model, ModelError> {
    if robot.links.is_empty() {
        return Err(ModelError::Empty);
    }
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::DuplicateName {
                what: "link",
                name: l.name.clone(),
            });
        }
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    // parent_joint[link] = index of the joint whose child it is.
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (k, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(ModelError::DuplicateName {
                what: "joint",
                name: j.name.clone(),
            });
        }
        let parent = *link_index
            .get(j.parent.link.as_str())
            .ok_or_else(|| ModelError::UnknownLink {
                joint: j.name.clone(),
                role: "parent",
                link: j.parent.link.clone(),
            })?;
        let child = *link_index
            .get(j.child.link.as_str())
            .ok_or_else(|| ModelError::UnknownLink {
                joint: j.name.clone(),
                role: "child",
                link: j.child.link.clone(),
            })?;
        if let Some(first) = parent_joint[child] {
            return Err(ModelError::TwoParents {
                link: j.child.link.clone(),
                first: robot.joints[first].name.clone(),
                second: j.name.clone(),
            });
        }
        parent_joint[child] = Some(k);
        children[parent].push(k);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&l| parent_joint[l].is_none()).collect();
    match roots.len() {
        1 => {}
        0 => {
            return Err(ModelError::Cycle(crate::error::some_names(
                robot.links.iter().map(|l| l.name.as_str()),
            )));
        }
        count => {
            return Err(ModelError::SeveralRoots {
                count,
                names: crate::error::some_names(roots.iter().map(|&r| robot.links[r].name.as_str())),
            });
        }
    }
    let root = roots[0];

    let mut model = Model {
        name: robot.name.clone(),
        root: options.root,
        bodies: Vec::new(),
        joints: Vec::new(),
        frames: Vec::new(),
        support: Vec::new(),
        subtree_mass: Vec::new(),
        placement_is_translation: Vec::new(),
        frame_is_translation: Vec::new(),
    };
    // Depth-first from the root, children in file order: this fixes the joint order of q
    // (each limb's joints contiguous, as in Pinocchio). A body is created when its link is
    // popped, so a parent body always precedes its children.
    let mut visited = vec![false; robot.links.len()];
    let mut stack: Vec<(usize, Via)> = vec![(root, Via::Root)];
    while let Some((link, via)) = stack.pop() {
        visited[link] = true;
        let (body, body_from_link) = match via {
            Via::Root => {
                model.bodies.push(Body {
                    name: robot.links[root].name.clone(),
                    parent: None,
                    inertia: Inertia::zero(),
                    collisions: Vec::new(),
                });
                (BodyId(0), Iso3::identity())
            }
            Via::Fixed(body, body_from_link) => (body, body_from_link),
            Via::Moving(joint) => {
                let parent = joint.parent;
                model.joints.push(joint);
                model.bodies.push(Body {
                    name: robot.links[link].name.clone(),
                    parent: Some(parent),
                    inertia: Inertia::zero(),
                    collisions: Vec::new(),
                });
                (BodyId(model.bodies.len() - 1), Iso3::identity())
            }
        };
        add_link(
            &mut model,
            &robot.links[link],
            body,
            &body_from_link,
            options,
            &mut meshes,
        )?;
        // Reverse so that the first child in the file is visited first.
        for &k in children[link].iter().rev() {
            let j = &robot.joints[k];
            let child = link_index[j.child.link.as_str()];
            let origin = pose(&j.origin, &format!("joint {:?}", j.name))?;
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute => Some(JointKind::Revolute),
                urdf_rs::JointType::Continuous => Some(JointKind::Continuous),
                urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
                ref other => {
                    return Err(ModelError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            match kind {
                None => stack.push((child, Via::Fixed(body, body_from_link * origin))),
                Some(kind) => {
                    let axis = unit(vec3(&j.axis.xyz)).ok_or_else(|| ModelError::ZeroAxis(j.name.clone()))?;
                    let (lower, upper) = match kind {
                        JointKind::Continuous => (Real::NEG_INFINITY, Real::INFINITY),
                        _ => (j.limit.lower, j.limit.upper),
                    };
                    if lower.is_nan() || upper.is_nan() || lower > upper {
                        return Err(ModelError::InvalidValue(format!(
                            "joint {:?} has inverted limits [{lower}, {upper}]",
                            j.name
                        )));
                    }
                    let positive_or_inf = |x: Real| if x.is_finite() && x > 0.0 { x } else { Real::INFINITY };
                    let joint = Joint {
                        name: j.name.clone(),
                        kind,
                        axis: axis.into_inner(),
                        parent: body,
                        parent_from_joint: body_from_link * origin,
                        lower,
                        upper,
                        velocity_limit: positive_or_inf(j.limit.velocity),
                        effort_limit: positive_or_inf(j.limit.effort),
                    };
                    stack.push((child, Via::Moving(joint)));
                }
            }
        }
    }
    let unreachable: Vec<&str> = (0..robot.links.len())
        .filter(|&l| !visited[l])
        .map(|l| robot.links[l].name.as_str())
        .collect();
    if !unreachable.is_empty() {
        return Err(ModelError::Cycle(crate::error::some_names(unreachable.into_iter())));
    }
    model.finish();
    crate::plausibility::check_moving_subtrees(&model)?;
    Ok(model)
}

/// How the depth-first walk reached a link.
enum Via {
    Root,
    /// Through a fixed joint: the link joins `body` at this placement.
    Fixed(BodyId, Iso3),
    /// Through a moving joint: the link starts a new body.
    Moving(Joint),
}

fn add_link(
    model: &mut Model,
    link: &urdf_rs::Link,
    body: BodyId,
    body_from_link: &Iso3,
    options: &UrdfOptions,
    meshes: &mut Option<&mut MeshLoader<'_>>,
) -> Result<(), ModelError> {
    model.frames.push(Frame {
        name: link.name.clone(),
        body,
        body_from_frame: *body_from_link,
        kind: FrameKind::Link,
    });
    let inertial = &link.inertial;
    let mass = inertial.mass.value;
    if !mass.is_finite() || mass < 0.0 {
        return Err(ModelError::InvalidValue(format!(
            "link {:?} has mass {mass}; masses must be finite and non-negative",
            link.name
        )));
    }
    let i = &inertial.inertia;
    let tensor = nalgebra::Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    if !tensor.iter().all(|c| c.is_finite()) {
        return Err(ModelError::InvalidValue(format!(
            "link {:?} has a non-finite inertia",
            link.name
        )));
    }
    crate::plausibility::check_link_inertia(&link.name, mass, &tensor)?;
    if mass > 0.0 {
        let link_from_inertial = pose(&inertial.origin, &format!("inertial of link {:?}", link.name))?;
        let r = link_from_inertial.rotation.matrix();
        let in_link = Inertia {
            mass,
            com: link_from_inertial.translation.vector,
            rotational: r * tensor * r.transpose(),
        };
        let b = &mut model.bodies[body.0];
        b.inertia = b.inertia.merged(&in_link, body_from_link);
    }
    for c in &link.collision {
        let what = format!("collision of link {:?}", link.name);
        let link_from_shape = pose(&c.origin, &what)?;
        let Some(geometry) = geometry(&c.geometry, &link.name, options.cylinders_as_capsules, meshes)? else {
            continue;
        };
        model.bodies[body.0].collisions.push(CollisionShape {
            link: link.name.clone(),
            body_from_shape: body_from_link * link_from_shape,
            geometry,
        });
    }
    Ok(())
}

/// A URDF geometry element as a [`Geometry`]; `None` for a mesh when no loader is given.
fn geometry(
    g: &urdf_rs::Geometry,
    link: &str,
    cylinders_as_capsules: bool,
    meshes: &mut Option<&mut MeshLoader<'_>>,
) -> Result<Option<Geometry>, ModelError> {
    let what = || format!("geometry size of link {link:?}");
    Ok(Some(match g {
        urdf_rs::Geometry::Box { size } => {
            let s = vec3(size);
            for k in 0..3 {
                positive(s[k], what)?;
            }
            Geometry::Box { half_extents: s / 2.0 }
        }
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
            radius: positive(*radius, what)?,
        },
        urdf_rs::Geometry::Cylinder { radius, length } => {
            let (radius, half_length) = (positive(*radius, what)?, positive(*length, what)? / 2.0);
            if cylinders_as_capsules {
                Geometry::Capsule { radius, half_length }
            } else {
                Geometry::Cylinder { radius, half_length }
            }
        }
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
            radius: positive(*radius, what)?,
            half_length: positive(*length, what)? / 2.0,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let Some(loader) = meshes.as_mut() else {
                return Ok(None);
            };
            let mesh_err = |reason: String| ModelError::Mesh {
                link: link.to_string(),
                file: filename.clone(),
                reason,
            };
            let scale = scale.as_ref().map(vec3).unwrap_or(Vec3::new(1.0, 1.0, 1.0));
            if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
                return Err(mesh_err(format!("bad scale {scale:?}")));
            }
            if !filename.to_ascii_lowercase().ends_with(".stl") {
                return Err(mesh_err("only STL meshes are supported".into()));
            }
            let bytes = loader(filename).map_err(mesh_err)?;
            let (vertices, triangles) = parse_stl(&bytes, scale).map_err(|e| mesh_err(e.to_string()))?;
            Geometry::Mesh { vertices, triangles }
        }
    }))
}

/// A visual element of a URDF link, placed on the body of `model` that the link belongs to.
#[derive(Clone, Debug, PartialEq)]
pub struct VisualShape {
    /// The body it moves with.
    pub body: BodyId,
    /// The URDF link it came from.
    pub link: String,
    /// Its placement in the body frame.
    pub body_from_shape: Iso3,
    /// The geometry (meshes scaled, as for collisions).
    pub geometry: Geometry,
    /// Colour (red, green, blue, alpha in 0..1) of its material, when the URDF gives one.
    pub rgba: Option<[Real; 4]>,
}

/// The `<visual>` elements of a URDF, each placed on its link's body of `model` (a model read
/// from a URDF of the same tree: every link is one of its frames). Meshes are read through
/// `meshes`; a material named without a colour takes the colour of the robot-level material of
/// that name.
pub fn visual_shapes(xml: &str, model: &Model, meshes: &mut MeshLoader<'_>) -> Result<Vec<VisualShape>, ModelError> {
    precheck_xml(xml)?;
    let robot = urdf_rs::read_from_string(xml).map_err(|e| ModelError::Parse(one_line(&e.to_string())))?;
    let named: HashMap<&str, [Real; 4]> = robot
        .materials
        .iter()
        .filter_map(|m| m.color.as_ref().map(|c| (m.name.as_str(), c.rgba.0)))
        .collect();
    let mut loader = Some(meshes);
    let mut shapes = Vec::new();
    for link in &robot.links {
        let frame = model
            .frames
            .iter()
            .find(|f| f.kind == FrameKind::Link && f.name == link.name)
            .ok_or_else(|| {
                ModelError::InvalidValue(format!("link {:?} is not in model {:?}", link.name, model.name))
            })?;
        for v in &link.visual {
            let link_from_shape = pose(&v.origin, &format!("visual of link {:?}", link.name))?;
            let Some(geometry) = geometry(&v.geometry, &link.name, false, &mut loader)? else {
                continue;
            };
            let rgba = v.material.as_ref().and_then(|m| {
                m.color
                    .as_ref()
                    .map(|c| c.rgba.0)
                    .or_else(|| named.get(m.name.as_str()).copied())
            });
            shapes.push(VisualShape {
                body: frame.body,
                link: link.name.clone(),
                body_from_shape: frame.body_from_frame * link_from_shape,
                geometry,
                rgba,
            });
        }
    }
    Ok(shapes)
}
