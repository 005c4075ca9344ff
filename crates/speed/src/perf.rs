//! Timing helpers: repeated runs, medians, and small markdown tables.

use std::time::Instant;

/// Median of a sample (NaN for an empty one: no repetitions were asked for).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Seconds taken by `f`, and its result.
pub fn time<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t = Instant::now();
    let r = f();
    (t.elapsed().as_secs_f64(), r)
}

/// Milliseconds with three significant decimals.
pub fn ms(s: f64) -> String {
    format!("{:.2}", s * 1000.0)
}

/// A markdown table.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut out = format!(
        "| {} |\n|{}|\n",
        header.join(" | "),
        header.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        out.push_str(&markdown_row(r));
        out.push('\n');
    }
    out
}

/// A markdown table's header and separator line (no trailing newline), the columns from
/// `numbers_from` on right-aligned.
pub fn markdown_header(header: &[&str], numbers_from: usize) -> String {
    let sep: Vec<&str> = (0..header.len())
        .map(|i| if i < numbers_from { "---" } else { "---:" })
        .collect();
    format!("| {} |\n|{}|", header.join(" | "), sep.join("|"))
}

/// One markdown table row (no trailing newline).
pub fn markdown_row(row: &[String]) -> String {
    format!("| {} |", row.join(" | "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        assert_eq!(
            table(&["a", "b"], &[vec!["1".into(), "2".into()]]),
            "| a | b |\n|---|---|\n| 1 | 2 |\n"
        );
        assert_eq!(
            markdown_header(&["mode", "s", "MB"], 1),
            "| mode | s | MB |\n|---|---:|---:|"
        );
    }
}
