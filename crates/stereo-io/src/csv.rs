//! RFC 4180 CSV for the manifests, ledgers and tables fogbench writes, all through the csv
//! crate so that one quoting rule writes and reads every file: serde rows (a struct's fields in
//! order, a trailing `Vec` flattened into the remaining columns) and plain string records.

use serde::Serialize;
use serde::de::DeserializeOwned;

/// A CSV writer into memory with fogbench's conventions (`\n` line ends, quotes only where
/// needed, records of any width).
fn writer() -> ::csv::Writer<Vec<u8>> {
    ::csv::WriterBuilder::new()
        .has_headers(false)
        .flexible(true)
        .terminator(::csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new())
}

fn finish(w: ::csv::Writer<Vec<u8>>) -> String {
    let bytes = w.into_inner().expect("writing into memory cannot fail");
    String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8")
}

/// A header line, then one record per row. Rows are serde structs of strings and numbers
/// (fogbench's own types: serialising them cannot fail).
pub fn write_rows<S: AsRef<str>, T: Serialize>(
    header: &[S],
    rows: impl IntoIterator<Item = T>,
) -> String {
    let mut w = writer();
    if !header.is_empty() {
        w.write_record(header.iter().map(AsRef::as_ref))
            .expect("writing into memory cannot fail");
    }
    for r in rows {
        w.serialize(r).expect("fogbench's rows are flat records");
    }
    finish(w)
}

/// A full line (with trailing newline) from fields.
pub fn line<S: AsRef<str>>(fields: &[S]) -> String {
    let mut w = writer();
    w.write_record(fields.iter().map(AsRef::as_ref))
        .expect("writing into memory cannot fail");
    finish(w)
}

/// The records of a CSV text, each with the line it starts on. Quoted fields may hold commas,
/// quotes and newlines. A malformed record yields `Err` with its line and the reason.
pub fn records(bytes: &[u8]) -> impl Iterator<Item = Result<(u64, Vec<String>), (u64, String)>> {
    string_records(bytes)
        .map(|r| r.map(|(line, rec)| (line, rec.iter().map(str::to_string).collect())))
}

fn string_records(
    bytes: &[u8],
) -> impl Iterator<Item = Result<(u64, ::csv::StringRecord), (u64, String)>> {
    ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes)
        .into_records()
        .map(|r| match r {
            Ok(rec) => Ok((rec.position().map_or(0, csv::Position::line), rec)),
            Err(e) => Err((e.position().map_or(0, csv::Position::line), e.to_string())),
        })
}

/// The rows of a CSV text as serde structs, matched to the struct's fields by position, each
/// with the line it starts on. A first record equal to `header` is skipped. A record that is
/// malformed, wider than `header` or does not fit `T` yields `Err` with its line and the reason.
pub fn read_rows<'a, T: DeserializeOwned>(
    bytes: &'a [u8],
    header: &'a [&'a str],
) -> impl Iterator<Item = Result<(u64, T), (u64, String)>> + 'a {
    string_records(bytes)
        .enumerate()
        .filter(move |(i, r)| !(*i == 0 && r.as_ref().is_ok_and(|(_, rec)| rec == header)))
        .map(|(_, r)| {
            let (line, rec) = r?;
            if rec.len() > header.len() {
                return Err((
                    line,
                    format!("{} fields, expected at most {}", rec.len(), header.len()),
                ));
            }
            rec.deserialize::<T>(None)
                .map(|t| (line, t))
                .map_err(|e| (line, e.to_string()))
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
            vec![Ok((
                1,
                f.iter().map(std::string::ToString::to_string).collect()
            ))]
        );
        let nl = ["a\nb", "c"];
        let two = format!("{}{}", line(&nl), line(&["d", "e"]));
        let back: Vec<_> = records(two.as_bytes()).map(|r| r.unwrap()).collect();
        assert_eq!(back[0].1, ["a\nb", "c"]);
        assert_eq!(back[1], (3, vec!["d".to_string(), "e".to_string()]));
    }

    #[derive(Serialize, serde::Deserialize, Debug, PartialEq, Clone)]
    struct Named {
        id: String,
        value: f64,
        #[serde(default)]
        extra: String,
    }

    #[derive(Serialize)]
    struct Wide {
        id: String,
        rest: Vec<String>,
    }

    #[test]
    fn serde_rows_by_field_with_quoted_newlines() {
        let rows = [
            Named {
                id: "two\nlines, quoted".into(),
                value: 0.5,
                extra: "x".into(),
            },
            Named {
                id: "plain".into(),
                value: 2.0,
                extra: String::new(),
            },
        ];
        let text = write_rows(&["id", "value", "extra"], &rows);
        assert_eq!(
            text,
            "id,value,extra\n\"two\nlines, quoted\",0.5,x\nplain,2.0,\n"
        );
        let back: Vec<(u64, Named)> = read_rows(text.as_bytes(), &["id", "value", "extra"])
            .map(|r| r.unwrap())
            .collect();
        assert_eq!(back[0], (2, rows[0].clone()));
        assert_eq!(
            back[1].0, 4,
            "the second row starts after the quoted newline"
        );
        assert_eq!(back[1].1, rows[1].clone());
        // A row written before `extra` existed still reads, with the default.
        let old: Vec<_> = read_rows::<Named>(b"old,1\n", &["id", "value", "extra"]).collect();
        assert_eq!(old[0].as_ref().unwrap().1.extra, "");
        // A value that does not fit the field names the line.
        let bad: Vec<_> = read_rows::<Named>(b"id,value\na,1\nb,zz\n", &["id", "value"]).collect();
        assert!(bad[0].is_ok());
        assert_eq!(bad[1].as_ref().unwrap_err().0, 3);
        let wide: Vec<_> = read_rows::<Named>(b"a,1,x,y\n", &["id", "value", "extra"]).collect();
        assert_eq!(
            wide[0].as_ref().unwrap_err().1,
            "4 fields, expected at most 3"
        );
        // A trailing Vec fills the remaining columns.
        let wide = write_rows::<&str, _>(
            &[],
            [Wide {
                id: "s".into(),
                rest: vec!["1".into(), "".into(), "3,4".into()],
            }],
        );
        assert_eq!(wide, "s,1,,\"3,4\"\n");
    }
}
