//! The floor's figures in one table, per commanded speed and all runs pooled: the twin's
//! final error over distance beside a curve fit of the user's own training runs, and how
//! often the lab's ends fall inside the twin's 50 % and 90 % regions. `compare` and
//! `calibrate --cross-validate` print it, so a user sees at once where the twin beats a fit
//! of their own runs.

use super::curve_fit_baseline::{ErrorShares, SAME_SPEED_MPS};
use super::end_spread::Coverage;
use super::speed_figures::SpeedFigures;
use serde::{Deserialize, Serialize};

/// One row of the table: a commanded speed, or every run pooled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloorRow {
    /// Commanded speed (m/s); `None` for all runs pooled.
    pub speed_mps: Option<f64>,
    /// Runs the twin's figures are over.
    pub runs: usize,
    /// The twin's median final error over distance.
    pub twin_median: f64,
    /// Its 90th percentile.
    pub twin_p90: f64,
    /// The curve fit's median and 90th percentile over the same runs, if one was trained.
    pub curve_fit: Option<[f64; 2]>,
    /// Shares of the lab's ends inside the twin's 50 % and 90 % regions ([0, 1]), if sampled.
    pub inside: Option<[f64; 2]>,
}

fn same_speed(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => (a - b).abs() < SAME_SPEED_MPS,
        _ => false,
    }
}

/// The rows, one per speed of `twin` (pooled first): the twin's figures beside the curve
/// fit's over the runs both predict where `fit` has that speed with runs, the twin's own
/// over all its runs where it has not, and the coverage of the same speed if there is one.
pub fn rows(twin: &[SpeedFigures], fit: &[ErrorShares], coverage: &[Coverage]) -> Vec<FloorRow> {
    let inside = |speed: Option<f64>| {
        coverage
            .iter()
            .find(|c| same_speed(c.speed_mps, speed) && c.runs > 0)
            .map(|c| [c.inside_50, c.inside_90])
    };
    let speeds: Vec<Option<f64>> = if twin.is_empty() {
        fit.iter().map(|f| f.speed_mps).collect()
    } else {
        twin.iter().map(|t| t.speed_mps).collect()
    };
    speeds
        .into_iter()
        .filter_map(|speed| {
            let with_fit = fit.iter().find(|f| same_speed(f.speed_mps, speed) && f.runs > 0);
            let row = match (with_fit, twin.iter().find(|t| same_speed(t.speed_mps, speed))) {
                (Some(f), _) => FloorRow {
                    speed_mps: speed,
                    runs: f.runs,
                    twin_median: f.twin_median,
                    twin_p90: f.twin_p90,
                    curve_fit: Some([f.curve_fit_median, f.curve_fit_p90]),
                    inside: inside(speed),
                },
                (None, Some(t)) => FloorRow {
                    speed_mps: speed,
                    runs: t.runs,
                    twin_median: t.twin_final_error_median,
                    twin_p90: t.twin_final_error_p90,
                    curve_fit: None,
                    inside: inside(speed),
                },
                (None, None) => return None,
            };
            Some(row)
        })
        .collect()
}

/// The table as text, the pooled row last: percentages, `-` where there is no figure, and
/// whether the twin's median is at most the curve fit's.
pub fn table(rows: &[FloorRow]) -> String {
    let pct = |v: f64| {
        if v.is_finite() {
            format!("{:.1} %", 100.0 * v)
        } else {
            "-".into()
        }
    };
    let mut out = format!(
        "{:<9} {:>5} {:>12} {:>9} {:>17} {:>9} {:>9} {:>9}  {}\n",
        "speed", "runs", "twin median", "twin p90", "curve fit median", "fit p90", "in 50 %", "in 90 %", "twin vs fit"
    );
    let pooled_last = rows
        .iter()
        .filter(|r| r.speed_mps.is_some())
        .chain(rows.iter().filter(|r| r.speed_mps.is_none()));
    for r in pooled_last {
        let speed = r.speed_mps.map_or("all".into(), |s| format!("{s:.2} m/s"));
        let [fit_median, fit_p90] = r.curve_fit.map_or(["-".into(), "-".into()], |f| f.map(pct));
        let [in50, in90] = r
            .inside
            .map_or(["-".into(), "-".into()], |i| i.map(|v| format!("{:.0} %", 100.0 * v)));
        let verdict = match r.curve_fit {
            Some([m, _]) if r.twin_median <= m => "better",
            Some([m, _]) if m.is_finite() && r.twin_median.is_finite() => "worse",
            _ => "-",
        };
        out += &format!(
            "{speed:<9} {:>5} {:>12} {:>9} {fit_median:>17} {fit_p90:>9} {in50:>9} {in90:>9}  {verdict}\n",
            r.runs,
            pct(r.twin_median),
            pct(r.twin_p90)
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn share(speed: Option<f64>, twin: f64, fit: f64) -> ErrorShares {
        ErrorShares {
            speed_mps: speed,
            runs: 3,
            twin_median: twin,
            twin_p90: 2.0 * twin,
            curve_fit_median: fit,
            curve_fit_p90: 2.0 * fit,
        }
    }

    #[test]
    fn each_speed_says_whether_the_twin_beats_the_fit_and_the_pooled_row_comes_last() {
        let fit = [
            share(None, 0.05, 0.07),
            share(Some(0.1), 0.13, 0.09),
            share(Some(0.3), 0.04, 0.04),
        ];
        let coverage = [Coverage {
            speed_mps: Some(0.1),
            runs: 3,
            inside_50: 0.5,
            inside_90: 0.9,
        }];
        let rows = rows(&[], &fit, &coverage);
        assert_eq!(rows[1].inside, Some([0.5, 0.9]));
        assert_eq!(rows[0].inside, None);
        let text = table(&rows);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4, "{text}");
        assert!(
            lines[0].starts_with("speed") && lines[0].ends_with("twin vs fit"),
            "{text}"
        );
        assert!(
            lines[1].starts_with("0.10 m/s") && lines[1].contains("13.0 %"),
            "{text}"
        );
        assert!(lines[1].contains("9.0 %") && lines[1].contains("50 %") && lines[1].ends_with("worse"));
        // Equal is not worse: at most the fit's median.
        assert!(
            lines[2].starts_with("0.30 m/s") && lines[2].ends_with("better"),
            "{text}"
        );
        assert!(lines[3].starts_with("all") && lines[3].contains("7.0 %") && lines[3].ends_with("better"));
    }

    #[test]
    fn a_speed_the_fit_cannot_predict_keeps_the_twin_s_own_figures() {
        let twin = |speed, median| SpeedFigures {
            speed_mps: speed,
            runs: 4,
            twin_final_error_median: median,
            twin_final_error_p90: median,
            heading_drift_correlation: None,
            lab_speed_ratio: 0.5,
            twin_speed_ratio: 0.5,
        };
        let mut none = share(Some(0.2), f64::NAN, f64::NAN);
        none.runs = 0;
        let rows = rows(
            &[twin(None, 0.06), twin(Some(0.1), 0.05), twin(Some(0.2), 0.07)],
            &[share(None, 0.05, 0.08), share(Some(0.1), 0.05, 0.08), none],
            &[],
        );
        assert_eq!(rows.len(), 3);
        assert_eq!((rows[1].runs, rows[1].curve_fit), (3, Some([0.08, 0.16])));
        assert_eq!((rows[2].runs, rows[2].twin_median, rows[2].curve_fit), (4, 0.07, None));
    }

    #[test]
    fn without_a_fit_or_samples_the_columns_say_so() {
        let twin = [SpeedFigures {
            speed_mps: None,
            runs: 2,
            twin_final_error_median: 0.012,
            twin_final_error_p90: f64::NAN,
            heading_drift_correlation: None,
            lab_speed_ratio: 0.6,
            twin_speed_ratio: 0.6,
        }];
        let text = table(&rows(&twin, &[], &[]));
        let row = text.lines().nth(1).unwrap();
        assert!(row.starts_with("all") && row.contains("1.2 %"), "{text}");
        assert_eq!(row.split_whitespace().filter(|w| *w == "-").count(), 6, "{text}");
    }
}
