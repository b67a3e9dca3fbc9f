//! One swept field and its values: `field=v1,v2,...` or `field=lo:hi:count`.

use omni_scene::scene_override::{OverrideError, parse_value};

/// A field of the scene file and the values it takes, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepAxis {
    /// Dotted path into the scene file (as `--set` takes it).
    pub field: String,
    /// The values, as TOML.
    pub values: Vec<toml::Value>,
}

/// Most values one axis may have; a typo such as `0:1:100000` is refused, not run.
pub const MAX_VALUES: usize = 10_000;

impl SweepAxis {
    /// Parses `field=v1,v2,...` (TOML values; commas inside brackets stay with their value)
    /// or `field=lo:hi:count` (`count` evenly spaced numbers from `lo` to `hi`, both ends
    /// included).
    pub fn parse(arg: &str) -> Result<Self, OverrideError> {
        let bad = |field: &str, message: String| OverrideError {
            field: field.into(),
            message,
        };
        let Some((field, rhs)) = arg.split_once('=') else {
            return Err(bad(arg, "expected `field=v1,v2,...` or `field=lo:hi:count`".into()));
        };
        let field = field.trim();
        // Reuse the `--set` checks of the path.
        omni_scene::SceneOverride::parse(&format!("{field}=0"))?;
        let rhs = rhs.trim();
        let parts: Vec<&str> = rhs.split(':').collect();
        let values = if parts.len() == 3 && !rhs.starts_with('"') && !rhs.contains('[') {
            let num = |s: &str, what: &str| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(field, format!("range `{rhs}`: {what} `{s}` is not a number")))
            };
            let (lo, hi) = (num(parts[0], "lo")?, num(parts[1], "hi")?);
            let count: usize = parts[2].trim().parse().map_err(|_| {
                bad(
                    field,
                    format!("range `{rhs}`: count `{}` is not a whole number", parts[2]),
                )
            })?;
            if count == 0 || count > MAX_VALUES {
                return Err(bad(field, format!("range `{rhs}`: count must be 1 to {MAX_VALUES}")));
            }
            (0..count)
                .map(|k| {
                    let v = if count == 1 {
                        lo
                    } else {
                        lo + (hi - lo) * k as f64 / (count - 1) as f64
                    };
                    toml::Value::Float(v)
                })
                .collect()
        } else {
            let items = split_top_level(rhs);
            if items.iter().any(|s| s.trim().is_empty()) {
                return Err(bad(field, format!("`{rhs}` has an empty value: write `v1,v2,...`")));
            }
            if items.len() > MAX_VALUES {
                return Err(bad(field, format!("more than {MAX_VALUES} values")));
            }
            items.iter().map(|s| parse_value(s)).collect()
        };
        Ok(Self {
            field: field.into(),
            values,
        })
    }
}

/// Splits at commas outside brackets and quotes.
fn split_top_level(s: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quoted) = (Vec::new(), String::new(), 0i32, false);
    for c in s.chars() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if depth == 0 && !quoted => {
                out.push(std::mem::take(&mut cur));
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    out.push(cur);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_ranges_and_arrays_parse() {
        let a = SweepAxis::parse("network.loss=0.0,0.1, 0.2").unwrap();
        assert_eq!(a.values.len(), 3);
        assert_eq!(a.values[2].as_float(), Some(0.2));
        let r = SweepAxis::parse("controller.collision.distance=0.3:0.5:5").unwrap();
        let v: Vec<f64> = r.values.iter().map(|v| v.as_float().unwrap()).collect();
        assert_eq!(v.len(), 5);
        assert!((v[1] - 0.35).abs() < 1e-12 && (v[4] - 0.5).abs() < 1e-12);
        let s = SweepAxis::parse("robots.2.start=[0.0, 1.0],[2.0, 3.0]").unwrap();
        assert_eq!(s.values.len(), 2);
        assert_eq!(s.values[1].as_array().unwrap()[1].as_float(), Some(3.0));
        let w = SweepAxis::parse("fidelity=kinematic,dynamic").unwrap();
        assert_eq!(w.values[1].as_str(), Some("dynamic"));
    }

    #[test]
    fn bad_axes_say_what_to_write() {
        for (arg, says) in [
            ("network.loss", "expected `field=v1,v2,...`"),
            ("network.loss=0:1:0", "count must be 1 to"),
            ("network.loss=0:x:3", "hi `x` is not a number"),
            ("network.loss=0:1:2.5", "is not a whole number"),
            ("network.loss=0.1,,0.2", "has an empty value"),
            ("network..loss=1", "dotted path"),
        ] {
            let e = SweepAxis::parse(arg).unwrap_err().to_string();
            assert!(e.contains(says), "{arg}: {e}");
        }
    }
}
