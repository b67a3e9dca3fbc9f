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

/// Checks that the three channels are three: distinct (chip, channel) pairs on chips
/// named by absolute paths (an empty or relative chip would write `export` into the
/// current folder), each direction 1 or -1.
pub fn check_channels(channels: &[PwmChannel; 3]) -> Result<(), String> {
    for (k, c) in channels.iter().enumerate() {
        if !c.chip.is_absolute() {
            return Err(format!(
                "wheel {}: chip `{}` must be an absolute path such as /sys/class/pwm/pwmchip0",
                k + 1,
                c.chip.display()
            ));
        }
        if c.direction != 1.0 && c.direction != -1.0 {
            return Err(format!("wheel {}: direction {} must be 1 or -1", k + 1, c.direction));
        }
        if let Some(j) = (0..k).find(|&j| channels[j].chip == c.chip && channels[j].channel == c.channel) {
            return Err(format!(
                "wheels {} and {} are both on channel {} of {}: each wheel needs its own",
                j + 1,
                k + 1,
                c.channel,
                c.chip.display()
            ));
        }
    }
    Ok(())
}

/// Each channel's folder (`<chip>/pwm<channel>`).
fn channel_dirs(channels: &[PwmChannel; 3]) -> [PathBuf; 3] {
    std::array::from_fn(|k| channels[k].chip.join(format!("pwm{}", channels[k].channel)))
}

/// Every servo to its neutral pulse, then every channel disabled, each write tried
/// whatever became of the others; the first failure is returned.
fn park(dirs: &[PathBuf; 3], neutral_ns: u64) -> Result<(), DriveError> {
    let neutral = neutral_ns.to_string();
    let mut first = Ok(());
    for (file, value) in [("duty_cycle", neutral.as_str()), ("enable", "0")] {
        for dir in dirs {
            if let Err(e) = write(&dir.join(file), value)
                && first.is_ok()
            {
                first = Err(e);
            }
        }
    }
    first
}

/// The watchdog of a robot process's servos: blocks until `parent` (the pipe its parent
/// holds open) ends, which it does however the parent ends (SIGKILL too), then writes
/// every servo's neutral pulse and disables the channels. Run in a process of its own.
pub fn guard_until_closed(
    channels: &[PwmChannel; 3],
    pulse: ServoPulse,
    mut parent: impl std::io::Read,
) -> Result<(), DriveError> {
    check_channels(channels).map_err(DriveError::Setup)?;
    let mut buf = [0u8; 64];
    // Anything the parent writes is ignored; only the end of the pipe counts.
    while !matches!(parent.read(&mut buf), Ok(0) | Err(_)) {}
    let dirs = channel_dirs(channels);
    // A channel never exported has nothing to stop.
    if dirs.iter().any(|d| !d.is_dir()) {
        return Ok(());
    }
    park(&dirs, pulse.neutral_ns)
}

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
        check_channels(channels).map_err(DriveError::Setup)?;
        let mut dirs = Vec::with_capacity(3);
        for (k, (c, dir)) in channels.iter().zip(channel_dirs(channels)).enumerate() {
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

    /// Neutral pulses, then the channels disabled.
    fn release(&mut self) -> Result<(), DriveError> {
        park(&self.channels, self.pulse.neutral_ns)
    }
}

impl Drop for PwmServoDrive {
    /// The servos stand still and the channels are disabled when the program ends.
    fn drop(&mut self) {
        let _ = park(&self.channels, self.pulse.neutral_ns);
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

    /// Regression: three wheels on one channel were taken, and a chip `""` wrote a file
    /// named `export` into the current folder.
    #[test]
    fn one_channel_for_two_wheels_or_a_relative_chip_is_refused() {
        let chip = sysfs(None);
        let mut c = channels(chip.path());
        c[2].channel = 0;
        let err = PwmServoDrive::open(&c, ServoPulse::default()).unwrap_err().to_string();
        assert!(err.contains("wheels 1 and 3 are both on channel 0"), "{err}");
        let mut c = channels(chip.path());
        c[1].chip = PathBuf::new();
        let err = PwmServoDrive::open(&c, ServoPulse::default()).unwrap_err().to_string();
        assert!(err.contains("wheel 2: chip `` must be an absolute path"), "{err}");
        assert!(!Path::new("export").exists());
    }

    #[test]
    fn the_guard_parks_the_servos_when_its_pipe_ends() {
        let chip = sysfs(None);
        let c = channels(chip.path());
        let mut drive = PwmServoDrive::open(&c, ServoPulse::default()).unwrap();
        drive
            .command(&WheelCommand {
                stamp: 0.0,
                wheel_speeds: [1.0; 3],
                servo_commands: [10.0, 20.0, -20.0],
            })
            .unwrap();
        // The drive is forgotten, as a process killed with SIGKILL never drops it.
        std::mem::forget(drive);
        assert_eq!(read(chip.path(), 1, "duty_cycle"), "1000000");
        guard_until_closed(&c, ServoPulse::default(), &b"anything"[..]).unwrap();
        for m in 0..3 {
            assert_eq!(read(chip.path(), m, "duty_cycle"), "1500000");
            assert_eq!(read(chip.path(), m, "enable"), "0");
        }
    }
}
