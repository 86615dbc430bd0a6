//! Contact stability for humanoid multi-contact planning.
//!
//! Three levels of answer to "does this set of contacts hold the robot?":
//!
//! * [`contact_stability`]: the per-contact test of thesis §4.2.3. The mass a
//!   kinematic chain supports (shoulder for an arm, hip for a leg) is
//!   projected onto the contact surface; with `d` the distance from that
//!   projection to the contact and `l` the distance from the contact to the
//!   mass, the contact angle `θ` satisfies `l sin θ = d` (eq. 4.17). The
//!   angle classifies the contact as a [`ContactPhase`]: support (`θ ≈ 0`),
//!   reach-to-support (`θ ≤ θm = atan µ`) or sliding.
//! * [`SupportPolygon`]: the 2-D convex hull ([`convex_hull`]) of the
//!   supporting contact points; the centre of mass must project inside it.
//!   [`SupportPolygon::signed_margin`] measures by how much, and
//!   [`SupportPolygon::half_planes`] is the linear form an inverse-kinematics
//!   centre-of-mass constraint consumes.
//! * [`static_equilibrium`]: a certificate that contact forces inside
//!   (linearised) Coulomb friction cones balance gravity, force and moment,
//!   with a robustness [margin](Equilibrium::margin). It also covers
//!   non-coplanar contacts (hands on a wall, knees on a box) where the
//!   support polygon does not apply.
//!
//! ```
//! use mcplan_stability::{ContactForcePoint, EquilibriumSettings, SupportPolygon, static_equilibrium};
//! use nalgebra::{Vector2, Vector3};
//!
//! // A 0.2 m × 0.1 m foot flat on the ground, CoM 0.8 m above its centre.
//! let corners = [(0.1, 0.05), (-0.1, 0.05), (-0.1, -0.05), (0.1, -0.05)];
//! let polygon = SupportPolygon::from_points(&corners.map(|(x, y)| Vector2::new(x, y)));
//! assert!((polygon.signed_margin(&Vector2::zeros()) - 0.05).abs() < 1e-12);
//!
//! let contacts = corners.map(|(x, y)| ContactForcePoint::new(Vector3::new(x, y, 0.0), Vector3::z(), 0.5));
//! let com = Vector3::new(0.0, 0.0, 0.8);
//! let eq = static_equilibrium(&contacts, &com, 30.0, &EquilibriumSettings::default()).unwrap();
//! assert!(eq.feasible && eq.margin > 0.0);
//! let total: Vector3<f64> = eq.forces.iter().sum();
//! assert!((total - Vector3::new(0.0, 0.0, 30.0 * 9.81)).norm() < 1e-6);
//! ```

mod contact;
mod ellipse;
mod equilibrium;
mod error;
mod hull;
mod polygon;

pub use contact::{ContactPhase, ContactStability, PhaseLimits, contact_stability};
pub use ellipse::{EllipseFit, SupportEllipse};
pub use equilibrium::{ContactForcePoint, Equilibrium, EquilibriumSettings, static_equilibrium};
pub use error::StabilityError;
pub use hull::convex_hull;
pub use polygon::SupportPolygon;
