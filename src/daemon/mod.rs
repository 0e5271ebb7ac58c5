//! The daemon shell (DESIGN.md §1, §2): the companion cycle, and the loops that drive it —
//! `sitl` on simulated time against the simulated autopilot, `run` on the wall clock against
//! PX4. Plain std threads and sockets, no async runtime.

pub mod companion;
pub mod live;
pub mod sitl;
