//! The physical world of the lab: robot plants, and (in later issues) actuators, rapier
//! chassis and the overhead camera. It knows nothing of the controllers: it takes
//! actuator or velocity commands and returns states.

pub mod kinematic_base;
pub mod planar_state;

pub use kinematic_base::KinematicBase;
pub use planar_state::PlanarState;
