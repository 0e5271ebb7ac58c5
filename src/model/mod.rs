//! The 14-state morphing vehicle model (paper Section III-A, DESIGN.md §4).

pub mod discretize;
pub mod dual;
pub mod dynamics;
pub mod footprint;
pub mod params;
pub mod pattern;

pub use discretize::{Discretizer, Linearization};
pub use dynamics::{f, hover_input, hover_state, ix, Input, State, NU, NX};
pub use params::VehicleParams;
pub use pattern::JacobianPattern;
