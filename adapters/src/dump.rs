//! Parser of LAMMPS/LIGGGHTS `dump custom` and `dump local` files.
//!
//! A frame is `ITEM: TIMESTEP`, the step, `ITEM: NUMBER OF ATOMS`, N,
//! `ITEM: BOX BOUNDS ...` and three bound lines, `ITEM: ATOMS <columns>`, then
//! N rows of numbers; a `dump local` frame has `NUMBER OF ENTRIES` and
//! `ENTRIES` instead of `NUMBER OF ATOMS` and `ATOMS` (N may be 0). Every
//! error names the file and line; nothing of a damaged file is returned.

use crate::AdapterError;
use std::path::Path;

/// One frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Time step number.
    pub step: u64,
    /// Column names.
    pub columns: Vec<String>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

impl Frame {
    /// Index of a column.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

/// Parse dump text (bytes that are not UTF-8 are an error at their line).
pub fn parse(file: &Path, bytes: &[u8]) -> Result<Vec<Frame>, AdapterError> {
    let err = |line: usize, message: String| AdapterError::Parse {
        file: file.to_path_buf(),
        line,
        message,
    };
    let last_line = bytes.iter().filter(|&&b| b == b'\n').count();
    if !bytes.is_empty() && !bytes.ends_with(b"\n") {
        let line = bytes.iter().filter(|&&b| b == b'\n').count() + 1;
        return Err(err(
            line,
            "the file ends in the middle of a line (truncated)".into(),
        ));
    }
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let mut lines = body
        .split(|&b| b == b'\n')
        .enumerate()
        .map(|(k, l)| (k + 1, l))
        .filter(|_| !body.is_empty());
    let mut next = |what: &str| -> Result<(usize, String), AdapterError> {
        match lines.next() {
            Some((n, l)) => {
                let s = std::str::from_utf8(l).map_err(|_| {
                    err(
                        n,
                        format!("bytes that are not UTF-8 where {what} was expected"),
                    )
                })?;
                Ok((n, s.trim_end_matches('\r').to_string()))
            }
            None => Err(err(
                last_line + 1,
                format!("file ends where {what} was expected (truncated)"),
            )),
        }
    };
    let mut frames = Vec::new();
    loop {
        // The end of the file is allowed only between frames; any other
        // error (bytes that are not UTF-8) stops the parse.
        let (n, head) = match next("ITEM: TIMESTEP") {
            Ok(x) => x,
            Err(AdapterError::Parse { ref message, .. }) if message.starts_with("file ends") => {
                break
            }
            Err(e) => return Err(e),
        };
        if head != "ITEM: TIMESTEP" {
            return Err(err(n, format!("expected `ITEM: TIMESTEP`, found `{head}`")));
        }
        let (n, step) = next("the step number")?;
        let step: u64 = step
            .trim()
            .parse()
            .map_err(|_| err(n, format!("step `{step}` is not an integer")))?;
        let (n, h) = next("ITEM: NUMBER OF ATOMS")?;
        let kind = match h.as_str() {
            "ITEM: NUMBER OF ATOMS" => "ATOMS",
            "ITEM: NUMBER OF ENTRIES" => "ENTRIES",
            _ => {
                return Err(err(
                    n,
                    format!("expected `ITEM: NUMBER OF ATOMS` (or ENTRIES), found `{h}`"),
                ))
            }
        };
        let (n, count) = next("the row count")?;
        let count: usize = count
            .trim()
            .parse()
            .map_err(|_| err(n, format!("row count `{count}` is not an integer")))?;
        let (n, h) = next("ITEM: BOX BOUNDS")?;
        if !h.starts_with("ITEM: BOX BOUNDS") {
            return Err(err(n, format!("expected `ITEM: BOX BOUNDS`, found `{h}`")));
        }
        for _ in 0..3 {
            next("a box bound line")?;
        }
        let (n, h) = next(&format!("ITEM: {kind}"))?;
        let Some(cols) = h
            .strip_prefix("ITEM: ")
            .and_then(|r| r.strip_prefix(kind))
            .filter(|r| r.is_empty() || r.starts_with(' '))
        else {
            return Err(err(n, format!("expected `ITEM: {kind} ...`, found `{h}`")));
        };
        let columns: Vec<String> = cols.split_whitespace().map(str::to_string).collect();
        let mut rows = Vec::with_capacity(count);
        for _ in 0..count {
            let (n, l) = next("a data row")?;
            let v: Vec<f64> = l
                .split_whitespace()
                .map(|x| x.parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| err(n, format!("row `{l}` is not all numbers")))?;
            if v.len() != columns.len() {
                return Err(err(
                    n,
                    format!(
                        "row has {} values, the header names {} columns",
                        v.len(),
                        columns.len()
                    ),
                ));
            }
            rows.push(v);
        }
        frames.push(Frame {
            step,
            columns,
            rows,
        });
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\nITEM: ATOMS id x \n1 -0.5 \n2 0.5 \nITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\nITEM: ATOMS id x \n1 -0.25 \n2 0.25 \n";

    #[test]
    fn parses_frames() {
        let f = parse(Path::new("d"), GOOD.as_bytes()).unwrap();
        assert_eq!(f.len(), 2);
        assert_eq!(f[1].step, 10);
        assert_eq!(f[1].rows[1], vec![2.0, 0.25]);
        assert_eq!(f[0].col("x"), Some(1));
    }

    /// The corpus of broken dumps: each must fail with the file and the line
    /// of the damage.
    #[test]
    fn broken_dumps_name_file_and_line() {
        let cut = &GOOD[..GOOD.len() - 10];
        let cases: Vec<(String, &str, usize)> = vec![
            (cut.to_string(), "truncated", 21),
            (
                GOOD[..GOOD.find("ITEM: BOX").unwrap()].to_string(),
                "truncated",
                5,
            ),
            (GOOD.replace("2 0.25", "2 0.2x5"), "not all numbers", 22),
            (GOOD.replace("2 0.25", "2"), "1 values", 22),
            (
                GOOD.replacen("ITEM: NUMBER OF ATOMS", "ITEM: NUMBER OF ATOM", 1),
                "NUMBER OF ATOMS",
                3,
            ),
            (GOOD.replacen("10\n", "ten\n", 1), "not an integer", 13),
        ];
        for (text, expect, line) in cases {
            let e = parse(Path::new("dump.x"), text.as_bytes()).unwrap_err();
            let s = e.to_string();
            assert!(
                s.contains(expect) && s.starts_with(&format!("dump.x:{line}:")),
                "{s}"
            );
        }
        let mut bytes = GOOD.as_bytes().to_vec();
        bytes[GOOD.find("0.25").unwrap()] = 0xff;
        let s = parse(Path::new("dump.x"), &bytes).unwrap_err().to_string();
        assert!(
            s.contains("not UTF-8") && s.starts_with("dump.x:21:"),
            "{s}"
        );
    }
}
