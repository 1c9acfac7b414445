//! Text that reaches another language: one function per target, so that no
//! text of a case, a path or a name can become code there.
//!
//! - [`shell`]: a POSIX shell word (bash scripts, Slurm batch scripts);
//! - [`slurm_path`]: a path on a `#SBATCH` line (read by `sbatch`, not by the
//!   shell: no quoting exists there, so control characters are refused);
//! - [`comment`]: the text of a one-line comment of a LIGGGHTS deck or a
//!   YADE (Python) script;
//! - [`is_safe_name`]: the characters a case name may have (checked when a
//!   case is read, so that names are safe in file names, decks, scripts and
//!   HTML alike).
//!
//! HTML escaping lives with the report (`harness::report`).

/// `s` as one POSIX shell word in single quotes (`'` becomes `'\''`).
/// Refuses a NUL, which no shell word can hold.
pub fn shell(s: &str) -> Result<String, String> {
    if s.contains('\0') {
        return Err(format!("{s:?} holds a NUL character"));
    }
    Ok(format!("'{}'", s.replace('\'', r"'\''")))
}

/// A path for a `#SBATCH` line: refused when it holds a control character
/// (a newline would start a directive of its own) or a `%` (sbatch's
/// file-name pattern character).
pub fn slurm_path(p: &std::path::Path) -> Result<String, String> {
    let s = p
        .to_str()
        .ok_or_else(|| format!("{} is not UTF-8", p.display()))?;
    if let Some(c) = s.chars().find(|c| c.is_control() || *c == '%') {
        return Err(format!(
            "{s:?} holds {c:?}, which a #SBATCH line cannot hold: use a path without control characters or '%'"
        ));
    }
    Ok(s.to_string())
}

/// `s` as the text of a one-line comment in a LIGGGHTS deck or a Python
/// script: control characters (a newline would end the comment), `&` (a
/// LIGGGHTS line continuation), `$` (a LIGGGHTS variable) and `\` become `?`.
pub fn comment(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() || matches!(c, '&' | '$' | '\\') {
                '?'
            } else {
                c
            }
        })
        .collect()
}

/// The characters of a case name: ASCII letters, digits, `_ - . +` and
/// spaces inside, 1 to 64 of them, not starting with `.` or `-`.
pub fn is_safe_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && !s.starts_with(['.', '-', ' '])
        && !s.ends_with(' ')
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '+' | ' '))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Strings a careless or hostile file might hold.
    const HOSTILE: &[&str] = &[
        "a\nshell touch FILE",
        "x'; rm -rf / #",
        "`id`",
        "$(touch /tmp/pwned)",
        "a;b",
        "../../etc/passwd",
        "<script>alert(1)</script>",
        "nul\0byte",
        "line&",
        "${HOME}",
        "back\\slash",
        "cr\rlf",
    ];

    #[test]
    fn shell_words_round_trip_through_a_real_shell() {
        for s in HOSTILE {
            match shell(s) {
                Ok(q) => {
                    let out = std::process::Command::new("sh")
                        .arg("-c")
                        .arg(format!("printf '%s' {q}"))
                        .output()
                        .unwrap();
                    assert_eq!(String::from_utf8_lossy(&out.stdout), *s, "{q}");
                }
                Err(e) => assert!(s.contains('\0'), "{s:?}: {e}"),
            }
        }
    }

    #[test]
    fn comments_stay_on_their_line_and_expand_nothing() {
        for s in HOSTILE {
            let c = comment(s);
            assert!(!c.contains(['\n', '\r', '\0', '&', '$', '\\']), "{c:?}");
        }
        assert_eq!(comment("paper (yade laws)"), "paper (yade laws)");
    }

    #[test]
    fn slurm_paths_refuse_what_a_directive_cannot_hold() {
        assert!(slurm_path(std::path::Path::new("/data/store x/'q'")).is_ok());
        for s in ["/a\n#SBATCH --uid=0", "/a%j", "/a\rb"] {
            assert!(slurm_path(std::path::Path::new(s)).is_err(), "{s:?}");
        }
    }

    #[test]
    fn names_are_letters_digits_and_a_few_signs() {
        for ok in ["paper", "crosscode-smoke", "tiny cell 2", "v1.2+dry"] {
            assert!(is_safe_name(ok), "{ok}");
        }
        for s in HOSTILE {
            assert!(!is_safe_name(s), "{s:?}");
        }
        for bad in ["", ".hidden", "-x", " lead", "trail ", &"x".repeat(65)] {
            assert!(!is_safe_name(bad), "{bad:?}");
        }
    }
}
