//! Quantities written with an explicit unit: bridge volumes ("14 nl",
//! "1.4e-11 m^3") and time steps ("1.3e-5 s", "0.02 t_c").

/// Split "14 nl" / "14nl" into the number and the unit.
fn split(text: &str) -> Result<(f64, String), String> {
    let t = text.trim();
    let end = t
        .char_indices()
        .find(|&(k, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '+'
                || c == '-'
                || ((c == 'e' || c == 'E')
                    && t[k + 1..]
                        .chars()
                        .next()
                        .is_some_and(|d| d.is_ascii_digit() || d == '-' || d == '+')))
        })
        .map(|(k, _)| k)
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(end);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("`{text}` does not start with a number"))?;
    Ok((value, unit.trim().to_string()))
}

/// A bridge volume in m^3 from a string with its unit: `nl` (nanolitre,
/// 1e-12 m^3), `pl`, `ul`/`µl`, `ml`, `l`, `m^3`/`m3`.
pub fn parse_volume(text: &str) -> Result<f64, String> {
    let (v, unit) = split(text)?;
    let scale = match unit.as_str() {
        "nl" | "nL" => 1e-12,
        "pl" | "pL" => 1e-15,
        "ul" | "uL" | "µl" | "µL" => 1e-9,
        "ml" | "mL" => 1e-6,
        "l" | "L" => 1e-3,
        "m^3" | "m3" => 1.0,
        "" => {
            return Err(format!(
                "`{text}` has no unit: write e.g. \"14 nl\" or \"1.4e-11 m^3\""
            ))
        }
        u => {
            return Err(format!(
                "unknown volume unit `{u}` in `{text}`: expected nl, pl, ul, ml, l or m^3"
            ))
        }
    };
    Ok(v * scale)
}

/// A time step: seconds (`s`, `ms`, `us`) or a fraction of the contact time
/// (`t_c`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// Absolute, s.
    Seconds(f64),
    /// Fraction of the contact time t_c.
    OfContactTime(f64),
}

/// Parse a time step.
pub fn parse_step(text: &str) -> Result<Step, String> {
    let (v, unit) = split(text)?;
    Ok(match unit.as_str() {
        "s" => Step::Seconds(v),
        "ms" => Step::Seconds(v * 1e-3),
        "us" | "µs" => Step::Seconds(v * 1e-6),
        "t_c" | "tc" => Step::OfContactTime(v),
        "" => {
            return Err(format!(
                "`{text}` has no unit: write e.g. \"1.3e-5 s\" or \"0.02 t_c\""
            ))
        }
        u => {
            return Err(format!(
                "unknown time-step unit `{u}` in `{text}`: expected s, ms, us or t_c"
            ))
        }
    })
}

/// Format a volume in nl for output.
pub fn format_volume_nl(v_m3: f64) -> String {
    format!("{} nl", fmt_num(v_m3 * 1e12))
}

/// `x` to 4 significant digits, in exponent form from 1e4 on or below 1e-3.
pub fn sig4(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{x:.3e}")
    } else {
        let d = if a == 0.0 {
            3
        } else {
            (3 - a.log10().floor() as i32).max(0) as usize
        };
        format!("{x:.d$}")
    }
}

/// Shortest round-tripping decimal form of a float.
pub fn fmt_num(x: f64) -> String {
    let s = format!("{x:?}");
    s
}

/// A fraction as a percentage for people: 100 x rounded to 9 decimals, so
/// that 0.035 prints as `3.5`, not `3.5000000000000004`.
pub fn percent(fraction: f64) -> String {
    let p = (100.0 * fraction * 1e9).round() / 1e9;
    format!("{p}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_prints_what_was_asked() {
        assert_eq!(percent(0.035), "3.5");
        assert_eq!(percent(0.02), "2");
        assert_eq!(percent(0.045), "4.5");
        assert_eq!(percent(0.123456), "12.3456");
    }

    #[test]
    fn volumes() {
        assert_eq!(parse_volume("14 nl").unwrap(), 14.0 * 1e-12);
        assert_eq!(parse_volume("4.2nl").unwrap(), 4.2 * 1e-12);
        assert_eq!(parse_volume("1.4e-11 m^3").unwrap(), 1.4e-11);
        assert!(parse_volume("14").unwrap_err().contains("no unit"));
        assert!(parse_volume("14 gallons")
            .unwrap_err()
            .contains("unknown volume unit"));
        assert!(parse_volume("nl").unwrap_err().contains("number"));
    }

    #[test]
    fn steps() {
        assert_eq!(parse_step("0.02 t_c").unwrap(), Step::OfContactTime(0.02));
        assert_eq!(parse_step("1.3e-5 s").unwrap(), Step::Seconds(1.3e-5));
        assert_eq!(parse_step("13 us").unwrap(), Step::Seconds(13.0 * 1e-6));
        assert!(parse_step("1").is_err());
    }

    #[test]
    fn legend_numbers_keep_four_significant_digits() {
        for (x, want) in [
            (39.0918, "39.09"),
            (15764.079, "1.576e4"),
            (0.12001, "0.1200"),
            (1.8804, "1.880"),
            (-0.86219, "-0.8622"),
            (0.0, "0.000"),
            (4.1e-4, "4.100e-4"),
        ] {
            assert_eq!(sig4(x), want, "{x}");
        }
    }
}
