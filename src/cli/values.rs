//! Value parsers for command-line numbers that clap's own parsers accept too
//! widely (`nan`, `inf`, negative durations): each refuses at parse time with a
//! one-line message saying what is allowed, so no such value reaches the library.
//! To add one: a `fn(&str) -> Result<T, String>` here, named in `value_parser`.

/// Longest wall-time limit accepted, s (about 31 years): beyond it a deadline
/// could not be represented (`Instant + Duration` would overflow).
pub const MAX_WALL_TIME_S: f64 = 1e9;

/// A wall-time limit in seconds: a finite number in [0, [`MAX_WALL_TIME_S`]].
pub fn wall_time_s(text: &str) -> Result<f64, String> {
    let value: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("expected a number of seconds, got {text:?}"))?;
    if !(value.is_finite() && (0.0..=MAX_WALL_TIME_S).contains(&value)) {
        return Err(format!(
            "expected a finite number of seconds in [0, {MAX_WALL_TIME_S:e}], got {text}"
        ));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_time_refuses_nan_infinity_and_negative_values() {
        for bad in ["nan", "NaN", "inf", "-inf", "-5", "1e30", "", "five"] {
            assert!(wall_time_s(bad).is_err(), "{bad:?} accepted");
        }
        assert_eq!(wall_time_s("0"), Ok(0.0));
        assert_eq!(wall_time_s("80000"), Ok(80000.0));
    }
}
