//! The twin's models as plain data, validated on load: robot profiles (chassis, wheels,
//! servos, floor), planar states, the camera's degradations and what a frame shows. No
//! physics and no renderer, so that the scene format can read them without either.

pub mod degradation;
pub mod degradation_preset;
pub mod frame_scene;
pub mod planar_state;
pub mod profile;
pub mod seed;
pub mod servo_table;

pub use planar_state::PlanarState;
pub use profile::RobotProfile;
