//! `render --time-limit`: whole passes of one sample per pixel until the time is up, for
//! equal-time comparisons (the render loop is `checkpoint::render_checkpointed`). Pass `k`
//! always takes sample index `k` of every pixel, so the image depends only on the number of
//! passes reached. Here: parsing the durations of `--time-limit` and `--checkpoint-interval`.

use std::time::Duration;

/// Parses a duration: a number with an optional unit `ms`, `s` (default), `m` or `h`, e.g.
/// `10s`, `1.5m`, `500ms`, `30`. Must be positive and finite.
pub fn parse_duration(text: &str) -> Result<Duration, String> {
    let t = text.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    if number.is_empty() {
        return Err(format!("time '{text}': not a positive number with a unit such as 10s or 500ms"));
    }
    let scale = match unit.trim() {
        "ms" => 1e-3,
        "" | "s" => 1.0,
        "m" | "min" => 60.0,
        "h" => 3600.0,
        other => return Err(format!("time '{text}': unknown unit '{other}' (use ms, s, m or h, e.g. 10s)")),
    };
    let value: f64 = number.parse().map_err(|_| format!("time '{text}': not a number with a unit such as 10s or 500ms"))?;
    let seconds = value * scale;
    if !(seconds > 0.0 && seconds.is_finite() && seconds < 1e9) {
        return Err(format!("time '{text}' must be positive"));
    }
    Ok(Duration::from_secs_f64(seconds))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations() {
        assert_eq!(parse_duration("10s"), Ok(Duration::from_secs(10)));
        assert_eq!(parse_duration("30"), Ok(Duration::from_secs(30)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("1.5m"), Ok(Duration::from_secs(90)));
        for bad in ["", "0s", "-1s", "ten", "10 parsecs", "1e400"] {
            assert!(parse_duration(bad).is_err(), "{bad}");
        }
    }
}
