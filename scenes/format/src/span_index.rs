//! Where each field of a TOML document is: path -> byte span, and non-finite numbers.

use std::collections::HashMap;
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// Field paths (`robots[2].start`, arrays counted from 1) mapped to their byte spans.
#[derive(Debug, Default)]
pub struct SpanIndex {
    spans: HashMap<String, Range<usize>>,
    /// The first float that is infinite or NaN: its path and span.
    pub non_finite: Option<(String, Range<usize>)>,
    /// The first number (other than `seed`) beyond [`MAX_MAGNITUDE`]: path, span, value.
    pub too_large: Option<(String, Range<usize>, f64)>,
}

/// The largest magnitude any number of a scene may have (positions are bounded tighter,
/// at [`super::field_check::MAX_COORDINATE`]): beyond it sums and squares of positions,
/// rates and gains lose their meaning long before a float overflows.
pub const MAX_MAGNITUDE: f64 = 1e6;

impl SpanIndex {
    /// Indexes a parsed document.
    pub fn build(root: &DeTable) -> Self {
        let mut index = Self::default();
        index.table("", root);
        index
    }

    fn table(&mut self, prefix: &str, table: &DeTable) {
        for (key, value) in table.iter() {
            let path = if prefix.is_empty() {
                key.get_ref().to_string()
            } else {
                format!("{prefix}.{}", key.get_ref())
            };
            // From the key to the end of its value, so errors reported at the key resolve too.
            let span = key.span().start.min(value.span().start)..value.span().end;
            self.value(path, value.get_ref(), span);
        }
    }

    fn value(&mut self, path: String, value: &DeValue, span: Range<usize>) {
        match value {
            DeValue::Table(t) => self.table(&path, t),
            DeValue::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    self.value(format!("{path}[{}]", i + 1), item.get_ref(), item.span());
                }
            }
            DeValue::Float(f) => {
                let finite = f.as_str().replace('_', "").parse::<f64>().is_ok_and(f64::is_finite);
                if !finite && self.non_finite.is_none() {
                    self.non_finite = Some((path.clone(), span.clone()));
                }
                let v = f.as_str().replace('_', "").parse::<f64>().unwrap_or(0.0);
                self.note_magnitude(&path, &span, v);
            }
            DeValue::Integer(i) => {
                let v = i128::from_str_radix(&i.as_str().replace('_', ""), i.radix()).map_or(f64::MAX, |v| v as f64);
                if path != "seed" {
                    self.note_magnitude(&path, &span, v);
                }
            }
            _ => {}
        }
        self.spans.insert(path, span);
    }

    fn note_magnitude(&mut self, path: &str, span: &Range<usize>, v: f64) {
        if v.is_finite() && v.abs() > MAX_MAGNITUDE && self.too_large.is_none() {
            self.too_large = Some((path.to_string(), span.clone(), v));
        }
    }

    /// The span of `path`, or of its closest indexed ancestor.
    pub fn span_of(&self, path: &str) -> Option<Range<usize>> {
        let mut p = path;
        loop {
            if let Some(s) = self.spans.get(p) {
                return Some(s.clone());
            }
            let cut = p.rfind(['.', '['])?;
            p = &p[..cut];
        }
    }

    /// The deepest field whose span contains `offset`.
    pub fn field_at(&self, offset: usize) -> Option<&str> {
        self.spans
            .iter()
            .filter(|(_, s)| s.start <= offset && offset < s.end.max(s.start + 1))
            .min_by_key(|(p, s)| (s.end - s.start, std::cmp::Reverse(p.len())))
            .map(|(p, _)| p.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_found_by_offset_and_path() {
        let text = "name = \"x\"\n[world]\nstep = 0.01\nspeed = 2.0\n[[robots]]\nstart = [0.0, inf]\n";
        let doc = DeTable::parse(text).unwrap();
        let index = SpanIndex::build(doc.get_ref());
        let at = text.find("speed").unwrap();
        assert_eq!(index.field_at(at), Some("world.speed"));
        assert_eq!(
            index.non_finite.as_ref().map(|n| n.0.as_str()),
            Some("robots[1].start[2]")
        );
        assert!(index.span_of("robots[1].start[2]").is_some());
        assert_eq!(index.span_of("world.nothing"), index.span_of("world"));
    }
}
