//! RFC 4180 CSV for the manifests and ledgers fogbench writes: quoting on write (fields with
//! `,`, `"` or newlines), and a record reader (the csv crate) that honours quoted newlines.

/// One field, quoted if needed.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A full line (with trailing newline) from fields.
pub fn line<S: AsRef<str>>(fields: &[S]) -> String {
    let mut out = fields
        .iter()
        .map(|f| field(f.as_ref()))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    out
}

/// The records of a CSV text, each with the line it starts on. Quoted fields may hold commas,
/// quotes and newlines. A malformed record yields `Err` with its line and the reason.
pub fn records(bytes: &[u8]) -> impl Iterator<Item = Result<(u64, Vec<String>), (u64, String)>> {
    ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes)
        .into_records()
        .map(|r| match r {
            Ok(rec) => {
                let line = rec.position().map(|p| p.line()).unwrap_or(0);
                Ok((line, rec.iter().map(str::to_string).collect()))
            }
            Err(e) => Err((e.position().map(|p| p.line()).unwrap_or(0), e.to_string())),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_quotes_and_commas() {
        let f = ["a", "b,c", "say \"hi\"", ""];
        let l = line(&f);
        assert_eq!(l, "a,\"b,c\",\"say \"\"hi\"\"\",\n");
        let back: Vec<_> = records(l.as_bytes()).collect();
        assert_eq!(
            back,
            vec![Ok((1, f.iter().map(|s| s.to_string()).collect()))]
        );
        let nl = ["a\nb", "c"];
        let two = format!("{}{}", line(&nl), line(&["d", "e"]));
        let back: Vec<_> = records(two.as_bytes()).map(|r| r.unwrap()).collect();
        assert_eq!(back[0].1, ["a\nb", "c"]);
        assert_eq!(back[1], (3, vec!["d".to_string(), "e".to_string()]));
    }
}
