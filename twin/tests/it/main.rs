//! The twin's integration tests, one binary: contacts and calibration against the profiles.

mod calibration;
mod contacts;
mod floor_turn;
