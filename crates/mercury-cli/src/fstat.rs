//! A summary reader for `.fstat` files (mercury-io has no `.fstat` reader yet).
//!
//! Layout (README "Output files"): per record three header lines `# t 1`,
//! `# xmin ymin zmin xmax ymax zmax`, `# rmin rmax 0 0 0 0`, then one line per contact side
//! `t i j cx cy cz delta deltat fn ft nx ny nz tx ty tz` (a particle pair gives the lines
//! `(i, j)` and `(j, i)`; a wall contact gives one line with `j < 0`).

use std::collections::BTreeSet;
use std::path::Path;

use anyhow::bail;

/// What an `.fstat` file holds.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FstatSummary {
    /// Number of records.
    pub records: usize,
    /// Time of the first and the last record.
    pub time_range: Option<(f64, f64)>,
    /// Most contacts in one record (a particle pair counts once, a wall contact once).
    pub max_contacts: usize,
    /// Time of the record with the most contacts.
    pub max_contacts_time: Option<f64>,
    /// Contact lines in all records.
    pub lines: usize,
}

/// Columns of a contact line.
const COLUMNS: usize = 16;

/// Summarises `.fstat` text; errors name the file, the line and the field.
pub(crate) fn summarize_fstat(path: &Path, text: &str) -> anyhow::Result<FstatSummary> {
    let p = path.display();
    let mut s = FstatSummary { records: 0, time_range: None, max_contacts: 0, max_contacts_time: None, lines: 0 };
    let mut current: Option<(f64, BTreeSet<(i64, i64)>)> = None;
    let mut header_left = 0;
    fn finish(rec: Option<(f64, BTreeSet<(i64, i64)>)>, s: &mut FstatSummary) {
        if let Some((t, contacts)) = rec
            && (contacts.len() > s.max_contacts || s.max_contacts_time.is_none())
        {
            s.max_contacts = contacts.len();
            s.max_contacts_time = Some(t);
        }
    }
    for (k, line) in text.lines().enumerate() {
        let n = k + 1;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix('#') {
            let toks: Vec<&str> = rest.split_whitespace().collect();
            if header_left > 0 {
                header_left -= 1;
                if toks.len() != 6 {
                    bail!("{p}:{n}: record header: expected 6 values after '#', found {}", toks.len());
                }
                continue;
            }
            if toks.len() != 2 {
                bail!("{p}:{n}: record header: expected '# t 1', found {} values after '#'", toks.len());
            }
            let t: f64 = match toks[0].parse() {
                Ok(t) => t,
                Err(_) => bail!("{p}:{n}: time: expected a number, found '{}'", toks[0]),
            };
            finish(current.take(), &mut s);
            current = Some((t, BTreeSet::new()));
            s.records += 1;
            s.time_range = Some(match s.time_range {
                Some((a, _)) => (a, t),
                None => (t, t),
            });
            header_left = 2;
            continue;
        }
        if header_left > 0 {
            bail!("{p}:{n}: record header: expected a line starting with '#'");
        }
        let Some((_, contacts)) = current.as_mut() else {
            bail!("{p}:{n}: contact line: found before the first record header '# t 1'");
        };
        let toks: Vec<&str> = line.split_whitespace().collect();
        if toks.len() != COLUMNS {
            bail!("{p}:{n}: contact line: expected {COLUMNS} columns, found {}", toks.len());
        }
        for (c, tok) in toks.iter().enumerate() {
            if tok.parse::<f64>().is_err() {
                bail!("{p}:{n}: column {}: expected a number, found '{tok}'", c + 1);
            }
        }
        let index = |c: usize, field: &str| -> anyhow::Result<i64> {
            match toks[c].parse::<i64>() {
                Ok(i) => Ok(i),
                Err(_) => bail!("{p}:{n}: {field}: expected an integer, found '{}'", toks[c]),
            }
        };
        let (i, j) = (index(1, "i")?, index(2, "j")?);
        contacts.insert(if j < 0 { (i, j) } else { (i.min(j), i.max(j)) });
        s.lines += 1;
    }
    if header_left > 0 {
        bail!("{p}: the last record's header is incomplete (the file ends inside it)");
    }
    finish(current.take(), &mut s);
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "\
# 0 1
# 0 0 0 1 1 1
# 0.5 0.5 0 0 0 0
# 0.1 1
# 0 0 0 1 1 1
# 0.5 0.5 0 0 0 0
0.1 0 1 0.5 0 0 0.01 0 1 0 1 0 0 0 0 0
0.1 1 0 0.5 0 0 0.01 0 1 0 -1 0 0 0 0 0
0.1 2 -1 0.5 0 0 0.01 0 1 0 0 -1 0 0 0 0
";

    #[test]
    fn counts_records_and_contacts() {
        let s = summarize_fstat(Path::new("a.fstat"), TEXT).unwrap();
        assert_eq!(s.records, 2);
        assert_eq!(s.time_range, Some((0.0, 0.1)));
        assert_eq!((s.max_contacts, s.max_contacts_time), (2, Some(0.1)), "one pair (two lines) and one wall");
        assert_eq!(s.lines, 3);
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let bad = TEXT.replace("0.1 2 -1 0.5", "0.1 2 x 0.5");
        let e = summarize_fstat(Path::new("a.fstat"), &bad).unwrap_err().to_string();
        assert_eq!(e, "a.fstat:9: column 3: expected a number, found 'x'");
        let e = summarize_fstat(Path::new("a.fstat"), "# 0 1\n# 0 0 0 1 1 1\n").unwrap_err().to_string();
        assert!(e.contains("incomplete"), "{e}");
        let e = summarize_fstat(Path::new("a.fstat"), "1 2 3\n").unwrap_err().to_string();
        assert!(e.starts_with("a.fstat:1: contact line:"), "{e}");
    }
}
