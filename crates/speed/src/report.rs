//! What an experiment hands back for printing: captioned tables and the warnings of comparisons
//! it skipped, or rows that come one at a time as they are measured.

use crate::error::Result;
use crate::perf::{markdown_header, markdown_row, table};

/// A caption and a markdown table under it.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// What the table shows (one line, no trailing newline).
    pub caption: String,
    /// Column titles.
    pub header: Vec<String>,
    /// Cells in the header's column order, as many as the header has (a failed reference run
    /// fills its columns with its reason and `-`).
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// The table in markdown, each line (the last one too) ending in a newline.
    pub fn markdown(&self) -> String {
        let header: Vec<&str> = self.header.iter().map(String::as_str).collect();
        table(&header, &self.rows)
    }
}

/// An experiment's tables, and the reference comparisons it skipped (and why).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// In the order they are printed.
    pub tables: Vec<Table>,
    /// One line per skipped comparison, for standard error.
    pub warnings: Vec<String>,
}

/// A table whose rows are measured as it is read: the caption and the header are known at once,
/// each row takes its measurement (an error ends the table).
pub struct Streamed<'a> {
    /// What the table shows (one line, no trailing newline).
    pub caption: String,
    pub(crate) header: Vec<&'static str>,
    /// Columns from this one on are right-aligned (numbers).
    pub numbers_from: usize,
    /// Each item measures one row when pulled; the cells are as many as the header's.
    pub rows: Box<dyn Iterator<Item = Result<Vec<String>>> + 'a>,
}

impl Streamed<'_> {
    /// The header and its separator line in markdown, without a trailing newline.
    pub fn markdown_header(&self) -> String {
        markdown_header(&self.header, self.numbers_from)
    }

    /// One row in markdown, without a trailing newline.
    pub fn markdown_row(row: &[String]) -> String {
        markdown_row(row)
    }
}
