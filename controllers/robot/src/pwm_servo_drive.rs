//! The thesis' robot body: three continuous servos on Linux PWM channels
//! (`/sys/class/pwm/pwmchipN/pwmM`: `period`, `duty_cycle`, `enable`, in ns).

use super::drive::{Drive, DriveError};
use super::servo_pulse::ServoPulse;
use omni_protocol::{WheelCommand, WheelState};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Where one wheel's servo is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PwmChannel {
    /// The chip's folder, e.g. `/sys/class/pwm/pwmchip0`.
    pub chip: PathBuf,
    /// The channel on it (the `M` of `pwmM`).
    pub channel: u32,
    /// -1 where the servo is mounted the other way round.
    #[serde(default = "forward")]
    pub direction: f64,
}

fn forward() -> f64 {
    1.0
}

/// Three servos, wheel 1 to 3, and their pulses.
#[derive(Debug)]
pub struct PwmServoDrive {
    channels: [PathBuf; 3],
    directions: [f64; 3],
    pulse: ServoPulse,
}

/// How long to wait for the kernel to create `pwmM` after an export.
const EXPORT_WAIT: Duration = Duration::from_secs(2);

fn write(path: &Path, value: &str) -> Result<(), DriveError> {
    std::fs::write(path, value).map_err(|source| DriveError::Io {
        path: path.to_path_buf(),
        source,
    })
}

impl PwmServoDrive {
    /// Exports the channels if need be, sets their period and neutral pulse and enables
    /// them: the servos stand still until the first command.
    pub fn open(channels: &[PwmChannel; 3], pulse: ServoPulse) -> Result<Self, DriveError> {
        Self::open_waiting(channels, pulse, EXPORT_WAIT)
    }

    /// [`Self::open`], waiting up to `export_wait` for each exported channel.
    fn open_waiting(channels: &[PwmChannel; 3], pulse: ServoPulse, export_wait: Duration) -> Result<Self, DriveError> {
        pulse.validate().map_err(DriveError::Setup)?;
        let mut dirs = Vec::with_capacity(3);
        for (k, c) in channels.iter().enumerate() {
            if c.direction != 1.0 && c.direction != -1.0 {
                return Err(DriveError::Setup(format!(
                    "wheel {}: direction {} must be 1 or -1",
                    k + 1,
                    c.direction
                )));
            }
            let dir = c.chip.join(format!("pwm{}", c.channel));
            if !dir.is_dir() {
                write(&c.chip.join("export"), &c.channel.to_string())?;
                let started = Instant::now();
                while !dir.is_dir() && started.elapsed() < export_wait {
                    std::thread::sleep(Duration::from_millis(10));
                }
                if !dir.is_dir() {
                    return Err(DriveError::Setup(format!(
                        "wheel {}: {} did not appear after exporting channel {} (is the PWM overlay loaded, and may this user write there?)",
                        k + 1,
                        dir.display(),
                        c.channel
                    )));
                }
            }
            // The duty cycle may never exceed the period, whatever was there before.
            write(&dir.join("duty_cycle"), "0")?;
            write(&dir.join("period"), &pulse.period_ns.to_string())?;
            write(&dir.join("duty_cycle"), &pulse.neutral_ns.to_string())?;
            write(&dir.join("enable"), "1")?;
            dirs.push(dir);
        }
        Ok(Self {
            channels: dirs.try_into().expect("three channels"),
            directions: std::array::from_fn(|k| channels[k].direction),
            pulse,
        })
    }

    /// Sets each servo's pulse for servo commands `commands`.
    fn pulses(&mut self, commands: [f64; 3]) -> Result<(), DriveError> {
        for (k, dir) in self.channels.iter().enumerate() {
            let width = self.pulse.width_ns(commands[k] * self.directions[k]);
            write(&dir.join("duty_cycle"), &width.to_string())?;
        }
        Ok(())
    }
}

impl Drive for PwmServoDrive {
    fn command(&mut self, command: &WheelCommand) -> Result<(), DriveError> {
        self.pulses(command.servo_commands)
    }

    /// Servos without encoders report nothing.
    fn state(&mut self) -> Option<WheelState> {
        None
    }

    fn stop(&mut self) -> Result<(), DriveError> {
        self.pulses([0.0; 3])
    }
}

impl Drop for PwmServoDrive {
    /// The servos stand still and the channels are disabled when the program ends.
    fn drop(&mut self) {
        let _ = self.stop();
        for dir in &self.channels {
            let _ = write(&dir.join("enable"), "0");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder laid out like `/sys/class/pwm/pwmchip0` with channels 0 to 2 exported
    /// except `missing`.
    fn sysfs(missing: Option<u32>) -> tempfile::TempDir {
        let root = tempfile::tempdir().unwrap();
        std::fs::write(root.path().join("export"), "").unwrap();
        std::fs::write(root.path().join("npwm"), "3\n").unwrap();
        for m in (0..3).filter(|m| Some(*m) != missing) {
            let dir = root.path().join(format!("pwm{m}"));
            std::fs::create_dir(&dir).unwrap();
            for f in ["period", "duty_cycle", "enable"] {
                std::fs::write(dir.join(f), "0\n").unwrap();
            }
        }
        root
    }

    fn channels(chip: &Path) -> [PwmChannel; 3] {
        std::array::from_fn(|m| PwmChannel {
            chip: chip.to_path_buf(),
            channel: m as u32,
            direction: if m == 1 { -1.0 } else { 1.0 },
        })
    }

    fn read(chip: &Path, m: u32, f: &str) -> String {
        std::fs::read_to_string(chip.join(format!("pwm{m}")).join(f)).unwrap()
    }

    #[test]
    fn opening_sets_the_period_and_neutral_and_commands_set_each_servo_s_pulse() {
        let chip = sysfs(None);
        let mut drive = PwmServoDrive::open(&channels(chip.path()), ServoPulse::default()).unwrap();
        for m in 0..3 {
            assert_eq!(read(chip.path(), m, "period"), "20000000");
            assert_eq!(read(chip.path(), m, "duty_cycle"), "1500000");
            assert_eq!(read(chip.path(), m, "enable"), "1");
        }
        let command = WheelCommand {
            stamp: 0.0,
            wheel_speeds: [2.75, 2.75, -4.8],
            servo_commands: [10.0, 10.0, -20.0],
        };
        drive.command(&command).unwrap();
        // Wheel 2's servo is mounted the other way round.
        let widths: Vec<String> = (0..3).map(|m| read(chip.path(), m, "duty_cycle")).collect();
        assert_eq!(widths, ["1750000", "1250000", "1000000"]);
        assert_eq!(drive.state(), None);
        drive.stop().unwrap();
        assert!((0..3).all(|m| read(chip.path(), m, "duty_cycle") == "1500000"));
        drop(drive);
        assert!(
            (0..3).all(|m| read(chip.path(), m, "enable") == "0"),
            "disabled at exit"
        );
    }

    #[test]
    fn a_channel_that_never_appears_is_named_with_the_fix() {
        let chip = sysfs(Some(2));
        let wait = Duration::from_millis(50);
        let err = PwmServoDrive::open_waiting(&channels(chip.path()), ServoPulse::default(), wait).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("wheel 3") && text.contains("pwm2") && text.contains("overlay"),
            "{text}"
        );
        // The export was asked for.
        assert_eq!(std::fs::read_to_string(chip.path().join("export")).unwrap(), "2");
    }

    #[test]
    fn a_direction_other_than_one_is_refused() {
        let chip = sysfs(None);
        let mut c = channels(chip.path());
        c[0].direction = 0.5;
        let err = PwmServoDrive::open(&c, ServoPulse::default()).unwrap_err();
        assert!(err.to_string().contains("wheel 1: direction 0.5"), "{err}");
    }
}
