//! Quantiles and the median of a run's samples (latencies, errors), the one helper every
//! report uses.

/// The quantiles `q` (each in [0, 1]) of `samples`, sorted here (NaN sorts last), taking
/// the nearest sample; `empty` for each when there are none.
pub fn quantiles<const N: usize>(samples: &mut [f64], q: [f64; N], empty: f64) -> [f64; N] {
    samples.sort_by(f64::total_cmp);
    q.map(|q| {
        let at = ((samples.len() as f64 - 1.0) * q.clamp(0.0, 1.0)).round();
        samples.get(at as usize).copied().unwrap_or(empty)
    })
}

/// Median, 95th percentile and maximum of `v` (NaN when empty): the spread a tracker or
/// latency report gives.
pub fn percentiles(mut v: Vec<f64>) -> [f64; 3] {
    quantiles(&mut v, [0.5, 0.95, 1.0], f64::NAN)
}

/// The median of `samples` (sorted here, NaN last): the middle sample, or the mean of the
/// middle two for an even count; `None` when there are none.
pub fn median(samples: &mut [f64]) -> Option<f64> {
    samples.sort_by(f64::total_cmp);
    let n = samples.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(samples[n / 2]),
        _ => Some((samples[n / 2 - 1] + samples[n / 2]) / 2.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_sample_quantiles_of_a_known_list() {
        let mut v: Vec<f64> = (0..=100).rev().map(f64::from).collect();
        assert_eq!(
            quantiles(&mut v, [0.0, 0.5, 0.99, 1.0], f64::NAN),
            [0.0, 50.0, 99.0, 100.0]
        );
        let mut three = [3.0, 1.0, 2.0];
        assert_eq!(quantiles(&mut three, [0.5, 0.75], 0.0), [2.0, 3.0]);
        assert_eq!(quantiles(&mut [], [0.5, 1.0], -1.0), [-1.0, -1.0]);
    }

    #[test]
    fn the_median_of_an_even_count_is_the_mean_of_the_middle_two() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut [7.0]), Some(7.0));
        assert_eq!(median(&mut []), None);
    }
}
