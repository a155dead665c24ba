//! The domain: an impact scenario in SI units, built only through validating constructors.
//!
//! A [`Scenario`] holds two bodies (body 1, the head; body 2, the impactor), [`Shell`]s in the
//! paper's model or [`RigidBody`]s in the whole-impact one ([`Model`]), and the [`Contact`] law
//! between them; an [`ImpactCase`] adds the output times and the head mass.
//! Every constructor returns `Result` with [`FieldError`]s that name the offending field by its
//! JSON path (`head.thickness`, `contact.gamma`, ...), so a value of these types is always
//! physically admissible and every derived quantity of it is finite. The scenario's numeric
//! fields are listed once, in [`FIELDS`]. No serde, no HTTP: the
//! request contract lives in [`crate::contract`].

mod bodies;
mod case;
mod derived;
mod error;
mod fields;
mod scenario;

pub use bodies::{Contact, RigidBody, Shell};
pub use case::{HeadMass, ImpactCase, OutputSpec};
pub use derived::{BodyDerived, BodyDynamics, Derived, Dynamics, ModelDerived, RigidDerived};
pub use error::{FieldError, Num};
pub use fields::{
    Bound, Field, FieldSpec, Model, Models, Part, FIELDS, RIGID_FIELDS, SHELLS_FIELDS,
};
pub use scenario::{Bodies, Scenario};
