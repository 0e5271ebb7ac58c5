//! Stage costs: obstacle cost with the cost reduction factor (Algorithm 2) and the
//! least-squares tracking and control weights.

mod jet;
pub mod obstacle;
pub mod tracking;

pub use obstacle::{ObstacleCost, ObstacleEval, ObstacleParams};
pub use tracking::TrackingWeights;
