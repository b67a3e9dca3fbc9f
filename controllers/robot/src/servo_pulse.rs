//! From a servo command to the pulse a continuous servo takes: a neutral width at which it
//! stands still and a span to full speed either way (the thesis' servos, section 2.5.1).

use serde::{Deserialize, Serialize};

/// The pulse widths of one servo (ns) against the servo curve's commands.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoPulse {
    /// PWM period (ns): 20 ms for hobby servos.
    pub period_ns: u64,
    /// The width at which the servo stands still (ns): about 1.5 ms.
    pub neutral_ns: u64,
    /// How much wider (forward) or narrower (backward) the pulse is at the curve's
    /// largest command (ns): about 0.5 ms.
    pub span_ns: u64,
    /// The servo curve's largest command (its table units): full span there.
    pub max_command: f64,
}

impl Default for ServoPulse {
    fn default() -> Self {
        Self {
            period_ns: 20_000_000,
            neutral_ns: 1_500_000,
            span_ns: 500_000,
            max_command: 20.0,
        }
    }
}

impl ServoPulse {
    /// Checks that every pulse fits in the period; names the field at fault.
    pub fn validate(&self) -> Result<(), String> {
        if self.period_ns == 0 {
            return Err("period_ns: must be greater than 0 (20000000 for hobby servos)".into());
        }
        if self.span_ns == 0 {
            return Err(
                "span_ns: must be greater than 0, or no command moves the servo (500000 for hobby servos)".into(),
            );
        }
        if self.span_ns > self.neutral_ns || self.neutral_ns + self.span_ns > self.period_ns {
            return Err(format!(
                "neutral_ns {} +- span_ns {} must lie within 0 and period_ns {}",
                self.neutral_ns, self.span_ns, self.period_ns
            ));
        }
        if !(self.max_command.is_finite() && self.max_command > 0.0) {
            return Err(format!(
                "max_command: {} must be a positive number (the servo curve's largest command)",
                self.max_command
            ));
        }
        Ok(())
    }

    /// The pulse width (ns) for servo command `command`, its sign the direction; beyond
    /// the largest command (or not a number) it saturates (stands still for NaN).
    pub fn width_ns(&self, command: f64) -> u64 {
        if command.is_nan() {
            return self.neutral_ns;
        }
        let f = (command / self.max_command).clamp(-1.0, 1.0);
        let offset = (f * self.span_ns as f64).round() as i64;
        (self.neutral_ns as i64 + offset) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_map_to_widths_around_neutral_and_saturate() {
        let p = ServoPulse::default();
        assert_eq!(p.width_ns(0.0), 1_500_000);
        assert_eq!(p.width_ns(10.0), 1_750_000);
        assert_eq!(p.width_ns(-20.0), 1_000_000);
        assert_eq!(p.width_ns(1e300), 2_000_000);
        assert_eq!(p.width_ns(f64::NEG_INFINITY), 1_000_000);
        assert_eq!(p.width_ns(f64::NAN), 1_500_000);
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn a_pulse_outside_the_period_is_refused_by_name() {
        let wide = ServoPulse {
            neutral_ns: 19_800_000,
            ..Default::default()
        };
        assert!(wide.validate().unwrap_err().contains("period_ns 20000000"));
        let zero = ServoPulse {
            max_command: 0.0,
            ..Default::default()
        };
        assert!(zero.validate().unwrap_err().starts_with("max_command"));
        let still = ServoPulse {
            span_ns: 0,
            ..Default::default()
        };
        assert!(
            still
                .validate()
                .unwrap_err()
                .starts_with("span_ns: must be greater than 0")
        );
    }
}
