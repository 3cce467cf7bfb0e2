//! [`Table`] → CSV: a header row of column names, then one row per record. Numbers are
//! written in Rust's shortest round-trip form (`0.1`, `1e-7`, `NaN`, `inf`), so reading a
//! file back gives the same bits.

use super::atomic;
use crate::record::Table;
use anyhow::Context;
use std::path::Path;

/// Formats a number for CSV (shortest form that reads back to the same `f64`).
pub fn fmt_f64(v: f64) -> String {
    format!("{v:?}")
}

/// Writes `table` to `path` atomically.
pub fn write_table(path: &Path, table: &Table) -> anyhow::Result<()> {
    for (i, row) in table.rows.iter().enumerate() {
        if row.len() != table.columns.len() {
            anyhow::bail!(
                "table {}: row {} has {} values for {} columns",
                table.name,
                i,
                row.len(),
                table.columns.len()
            );
        }
    }
    atomic::write_with(path, |w| {
        let mut wr = ::csv::Writer::from_writer(w);
        wr.write_record(&table.columns)?;
        let mut cells = Vec::with_capacity(table.columns.len());
        for row in &table.rows {
            cells.clear();
            cells.extend(row.iter().map(|&v| fmt_f64(v)));
            wr.write_record(&cells)?;
        }
        wr.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    })
}

/// Writes rows of strings (header first) to `path` atomically, quoting as CSV needs.
pub fn write_string_rows(
    path: &Path,
    header: &[String],
    rows: &[Vec<String>],
) -> anyhow::Result<()> {
    atomic::write_with(path, |w| {
        let mut wr = ::csv::Writer::from_writer(w);
        wr.write_record(header)?;
        for row in rows {
            wr.write_record(row)?;
        }
        wr.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    })
}
