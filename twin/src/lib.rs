//! The physical world of the lab: robot profiles, actuators, traction, the rapier world,
//! the kinematic base, and the overhead camera (calibration and frame renderer). It knows nothing of the controllers: it takes actuator or
//! velocity commands and returns states.

pub mod actuator;
pub mod camera_calibration;
pub mod camera_stream;
pub mod dc_motor;
pub mod frame_degrader;
pub mod frame_renderer;
pub mod free_drive;
pub mod kinematic_base;
pub mod servo_actuator;
pub mod speed_setpoint;
pub mod traction;
pub mod world;

pub use omni_twin_model::{degradation, degradation_preset, planar_state, profile, seed, servo_table};

pub use kinematic_base::KinematicBase;
pub use planar_state::PlanarState;
pub use profile::RobotProfile;
pub use world::TwinWorld;
