//! Physical plausibility of a model, checked once when it is loaded: inertias a body could
//! have, and no moving joint that carries nothing (its row of the mass matrix would be zero and
//! a simulator divides by it).
//!
//! Massless links are common in vendor URDFs (between the two joints of a hip or a wrist, or
//! as sensor frames): they are refused only where nothing with inertia hangs below them.

use crate::error::ModelError;
use crate::math::Real;
use crate::model::{Model, RootJoint};

/// Relative slack of the eigenvalue and triangle-inequality tests: inertias exported from CAD
/// are rounded (a thin plate sits exactly on `I₁ + I₂ = I₃`).
const RELATIVE_TOLERANCE: Real = 1e-6;

/// A link's inertia as written (mass, and the rotational inertia about its centre of mass in
/// the inertial frame's axes). With a mass, the rotational inertia must be positive definite
/// and its principal moments must satisfy the triangle inequality (`I₁ + I₂ ≥ I₃`: a body's
/// mass lies at some distance from each axis); without, it must not be negative (it is not
/// used: a massless link has no inertia).
pub(crate) fn check_link_inertia(
    link: &str,
    mass: Real,
    rotational: &nalgebra::Matrix3<Real>,
) -> Result<(), ModelError> {
    let bad = |why: String| {
        Err(ModelError::InvalidValue(format!(
            "link {link:?} has an impossible inertia: {why}"
        )))
    };
    let moments = rotational.symmetric_eigenvalues();
    let scale = moments.iter().map(|m| m.abs()).fold(0.0, Real::max);
    let slack = RELATIVE_TOLERANCE * scale;
    let (smallest, largest) = (moments.min(), moments.max());
    if smallest < -slack {
        return bad(format!(
            "principal moment {smallest:.3e} kg·m² is negative (the inertia is not positive definite)"
        ));
    }
    if mass == 0.0 {
        return Ok(());
    }
    if smallest <= slack {
        return bad(format!(
            "mass {mass} kg with principal moments {:.3e}, {:.3e}, {:.3e} kg·m² (not positive definite)",
            moments[0], moments[1], moments[2]
        ));
    }
    let sum = moments.sum();
    if sum - largest < largest - slack {
        return bad(format!(
            "principal moments {:.3e}, {:.3e}, {:.3e} kg·m² break the triangle inequality (the largest exceeds the sum of the others)",
            moments[0], moments[1], moments[2]
        ));
    }
    Ok(())
}

/// Every moving body must carry a subtree (itself and every body below it) with a regular
/// spatial inertia: a massless chain end on a moving joint has nothing for the joint to move.
/// Each link with a mass has a positive definite inertia ([`check_link_inertia`]), so a
/// subtree's inertia is regular exactly when it has a mass. The root moves too under a
/// free-flyer.
pub(crate) fn check_moving_subtrees(model: &Model) -> Result<(), ModelError> {
    for (b, body) in model.bodies.iter().enumerate() {
        let moving = b > 0 || model.root == RootJoint::FreeFlyer;
        if moving && model.subtree_mass[b] <= 0.0 {
            let what = if b == 0 {
                "the floating root".to_string()
            } else {
                format!("joint {:?}", model.joints[b - 1].name)
            };
            return Err(ModelError::InvalidValue(format!(
                "link {:?} has no mass and carries nothing with inertia, so {what} moves nothing (give it or a link below it a mass)",
                body.name
            )));
        }
    }
    Ok(())
}

/// Attributes whose values are names, not numbers.
const NAME_ATTRIBUTES: [&str; 7] = ["name", "link", "filename", "type", "joint", "version", "encoding"];

/// No attribute holds a non-finite number (`nan`, `inf`, `1e999`), wherever it is: urdf-rs
/// reads them as numbers, and limits, dynamics and visuals are not checked one by one.
pub(crate) fn check_finite_numbers(xml: &str) -> Result<(), ModelError> {
    let b = xml.as_bytes();
    let mut i = 0;
    while let Some(q) = b[i..].iter().position(|&c| c == b'"').map(|q| i + q) {
        let Some(end) = b[q + 1..].iter().position(|&c| c == b'"').map(|e| q + 1 + e) else {
            return Ok(()); // unterminated: the parser reports it
        };
        let before = xml[..q].trim_end().strip_suffix('=').map(str::trim_end);
        // The name before `=`, looked for in the last 64 bytes only (linear time).
        let attribute = before.map_or("", |s| {
            let tail = &s.as_bytes()[s.len().saturating_sub(64)..];
            let start = tail
                .iter()
                .rposition(|&c| c.is_ascii_whitespace() || c == b'<')
                .map_or(0, |k| k + 1);
            std::str::from_utf8(&tail[start..]).unwrap_or("")
        });
        if before.is_some() && !NAME_ATTRIBUTES.contains(&attribute) {
            let value = &xml[q + 1..end];
            if value
                .split_whitespace()
                .any(|t| t.parse::<Real>().is_ok_and(|v| !v.is_finite()))
            {
                return Err(ModelError::InvalidValue(format!(
                    "attribute {attribute}=\"{value}\" holds a non-finite number"
                )));
            }
        }
        i = end + 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn a_box_passes_and_a_rod_sits_on_the_triangle_inequality() {
        // A 1 × 2 × 3 box of 6 kg: I = m/12 (b² + c², …).
        let box_ = Matrix3::from_diagonal(&nalgebra::Vector3::new(6.5, 5.0, 2.5));
        assert!(check_link_inertia("b", 6.0, &box_).is_ok());
        // A thin disc: I₁ + I₂ = I₃ exactly, and rotated.
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let disc = r * Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, 2.0)) * r.transpose();
        assert!(check_link_inertia("d", 1.0, &disc).is_ok());
        let beyond = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, 2.01));
        let e = check_link_inertia("x", 1.0, &beyond).unwrap_err().to_string();
        assert!(e.contains("triangle inequality"), "{e}");
    }

    #[test]
    fn negative_and_singular_inertias_are_refused() {
        let neg = Matrix3::from_diagonal(&nalgebra::Vector3::new(-0.01, 0.02, 0.02));
        assert!(
            check_link_inertia("n", 1.0, &neg)
                .unwrap_err()
                .to_string()
                .contains("negative")
        );
        // Negative through a product of inertia: diagonal positive, eigenvalue 1 − 2 < 0.
        let off = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(
            check_link_inertia("o", 1.0, &off)
                .unwrap_err()
                .to_string()
                .contains("negative")
        );
        assert!(
            check_link_inertia("o", 0.0, &off).is_err(),
            "negative even without mass"
        );
        let point = Matrix3::zeros();
        assert!(
            check_link_inertia("p", 1.0, &point)
                .unwrap_err()
                .to_string()
                .contains("not positive definite")
        );
        assert!(
            check_link_inertia("p", 0.0, &point).is_ok(),
            "a massless link has no inertia"
        );
    }
}
