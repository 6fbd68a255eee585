//! Drive traces from CSV text: a header with `time_s` and `speed_mps`, optional `grade` and
//! `lat_accel_mps2`; other columns are ignored. Errors name the source, the 1-based line
//! and the problem, so a user can fix the file. The parser reads from any reader and does
//! no file I/O itself (the caller opens the file).

use std::io::Read;

use thiserror::Error;

use crate::powertrain::DriveTrace;

/// Why a CSV trace was rejected. `line` is 1-based (the header is line 1) when the problem
/// sits on one line.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{source_name}{}: {problem}", line.map(|l| format!(": line {l}")).unwrap_or_default())]
pub struct TraceCsvError {
    pub source_name: String,
    pub line: Option<u64>,
    pub problem: String,
}

/// Parses a trace from CSV text; `source_name` (usually the file name) prefixes errors.
pub fn parse_trace_csv(text: &str, source_name: &str) -> Result<DriveTrace, TraceCsvError> {
    read_trace_csv(text.as_bytes(), source_name)
}

/// Parses a trace from a CSV reader. The trace it returns passes [`DriveTrace::validate`].
pub fn read_trace_csv<R: Read>(reader: R, source_name: &str) -> Result<DriveTrace, TraceCsvError> {
    let err = |line: Option<u64>, problem: String| TraceCsvError {
        source_name: source_name.to_owned(),
        line,
        problem,
    };
    let mut csv = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(reader);
    let header = csv
        .headers()
        .map_err(|e| err(csv_line(&e), format!("cannot read the header: {e}")))?
        .clone();
    if header.is_empty() || header.iter().all(str::is_empty) {
        return Err(err(
            None,
            "the file is empty (expected a header with time_s and speed_mps)".into(),
        ));
    }
    let column = |name: &str| header.iter().position(|h| h == name);
    let missing = |name: &str| {
        err(
            Some(1),
            format!(
                "missing column `{name}` (header has: {})",
                header.iter().collect::<Vec<_>>().join(", ")
            ),
        )
    };
    let time_col = column("time_s").ok_or_else(|| missing("time_s"))?;
    let speed_col = column("speed_mps").ok_or_else(|| missing("speed_mps"))?;
    let grade_col = column("grade");
    let lat_col = column("lat_accel_mps2");

    let mut trace = DriveTrace::default();
    let mut record = csv::StringRecord::new();
    loop {
        match csv.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(err(csv_line(&e), e.to_string())),
        }
        let line = record.position().map(|p| p.line());
        let value = |col: usize, name: &str| -> Result<f64, TraceCsvError> {
            let text = record.get(col).unwrap_or("");
            let v: f64 = text
                .parse()
                .map_err(|_| err(line, format!("{name} `{text}` is not a number")))?;
            if !v.is_finite() {
                return Err(err(line, format!("{name} `{text}` is not finite")));
            }
            Ok(v)
        };
        let time_s = value(time_col, "time_s")?;
        let speed_mps = value(speed_col, "speed_mps")?;
        if let Some(&prev) = trace.time_s.last()
            && time_s <= prev
        {
            return Err(err(
                line,
                format!("time_s {time_s} does not increase (previous sample: {prev})"),
            ));
        }
        if speed_mps < 0.0 {
            return Err(err(line, format!("speed_mps {speed_mps} is negative")));
        }
        trace.time_s.push(time_s);
        trace.speed_mps.push(speed_mps);
        if let Some(col) = grade_col {
            trace.grade.push(value(col, "grade")?);
        }
        if let Some(col) = lat_col {
            trace.lat_accel_mps2.push(value(col, "lat_accel_mps2")?);
        }
    }
    if trace.len() < 2 {
        return Err(err(
            None,
            format!(
                "the trace needs at least two samples, found {}",
                trace.len()
            ),
        ));
    }
    // Everything validate() checks was checked above with line numbers; this is the
    // contract the powertrain relies on, kept as a guard.
    trace
        .validate()
        .map_err(|e| err(None, format!("invalid trace: {e}")))?;
    Ok(trace)
}

fn csv_line(e: &csv::Error) -> Option<u64> {
    e.position().map(|p| p.line())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_optional_columns_and_ignores_extra_ones() {
        let text = "time_s, speed_mps ,note,grade\n0,0,a,0.01\n1,1.5,b,0.02\n";
        let t = parse_trace_csv(text, "t.csv").unwrap();
        assert_eq!(t.time_s, vec![0.0, 1.0]);
        assert_eq!(t.speed_mps, vec![0.0, 1.5]);
        assert_eq!(t.grade, vec![0.01, 0.02]);
        assert!(t.lat_accel_mps2.is_empty());
    }

    #[test]
    fn errors_name_file_line_and_problem() {
        let cases = [
            ("", None, "empty"),
            ("time_s\n0\n1\n", Some(1), "missing column `speed_mps`"),
            ("time_s,speed_mps\n0,0\n0,1\n", Some(3), "does not increase"),
            ("time_s,speed_mps\n0,0\n1,-1\n", Some(3), "negative"),
            ("time_s,speed_mps\n0,0\n1,NaN\n", Some(3), "not finite"),
            ("time_s,speed_mps\n0,0\n1,fast\n", Some(3), "not a number"),
            ("time_s,speed_mps\n0,0\n", None, "at least two samples"),
            ("time_s,speed_mps\n0,0\n1,2,3\n", Some(3), ""),
        ];
        for (text, line, needle) in cases {
            let e = parse_trace_csv(text, "x.csv").unwrap_err();
            assert_eq!(e.line, line, "{text:?}: {e}");
            let msg = e.to_string();
            assert!(msg.starts_with("x.csv"), "{msg}");
            assert!(msg.contains(needle), "{text:?}: {msg}");
            if let Some(l) = line {
                assert!(msg.contains(&format!("line {l}")), "{msg}");
            }
        }
    }
}
