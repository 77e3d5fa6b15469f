//! A table of results: named columns, rows of [`Cell`]s, written as CSV
//! and as JSON (an array of objects). A missing value is an empty CSV cell
//! and a JSON `null`.

use anyhow::{Context, Result};
use serde_json::{Map, Value};
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Num(Option<f64>),
    Int(usize),
    Bool(Option<bool>),
    Text(String),
}

impl Cell {
    pub fn csv(&self) -> String {
        match self {
            Cell::Num(Some(v)) if v.is_finite() => format!("{v}"),
            Cell::Num(_) | Cell::Bool(None) => String::new(),
            Cell::Int(i) => i.to_string(),
            Cell::Bool(Some(b)) => b.to_string(),
            Cell::Text(t) => t.clone(),
        }
    }

    fn json(&self) -> Value {
        match self {
            Cell::Num(Some(v)) if v.is_finite() => Value::from(*v),
            Cell::Num(_) | Cell::Bool(None) => Value::Null,
            Cell::Int(i) => Value::from(*i),
            Cell::Bool(Some(b)) => Value::from(*b),
            Cell::Text(t) => Value::from(t.clone()),
        }
    }
}

pub fn num(v: Option<f64>) -> Cell {
    Cell::Num(v)
}

/// A value with its error, the error to two significant digits and the
/// value to match: `30.6 ± 2.3`, and `(2.494 ± 0.050)e5` from 1e5 up. A
/// value without a usable error keeps four significant digits; none is `–`.
pub fn with_error(v: Option<f64>, e: Option<f64>) -> String {
    let Some(v) = v.filter(|v| v.is_finite()) else {
        return "–".into();
    };
    match e.filter(|e| e.is_finite() && *e > 0.0) {
        Some(e) if v.abs() >= 1e5 => {
            let p = v.abs().log10().floor() as i32;
            let scale = 10f64.powi(p);
            format!("({})e{p}", with_error(Some(v / scale), Some(e / scale)))
        }
        Some(e) => {
            let digits = (1 - e.log10().floor() as i32).max(0) as usize;
            format!("{v:.digits$} ± {e:.digits$}")
        }
        None => significant(v),
    }
}

/// Four significant digits, without trailing zeros after the point.
fn significant(v: f64) -> String {
    if v == 0.0 || v.fract() == 0.0 && v.abs() < 1e9 {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').into()
    } else {
        s
    }
}

/// A column of a markdown table: its header, the column of the value and,
/// for a number with an error, the column of the error.
pub struct Column<'a>(pub &'a str, pub &'a str, pub Option<&'a str>);

#[derive(Debug, Clone)]
pub struct Table {
    /// File stem, e.g. "series".
    pub name: String,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    pub fn new(name: &str, columns: &[&str]) -> Self {
        Table {
            name: name.into(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    pub fn push(&mut self, row: Vec<Cell>) {
        assert_eq!(
            row.len(),
            self.columns.len(),
            "table {}: row width",
            self.name
        );
        self.rows.push(row);
    }

    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut w = csv::Writer::from_path(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        w.write_record(&self.columns)?;
        for r in &self.rows {
            w.write_record(r.iter().map(Cell::csv))?;
        }
        w.flush()?;
        Ok(())
    }

    /// The columns `cols` as a markdown table, numbers with their errors.
    /// Panics on a column the table lacks: the callers name them in code.
    pub fn markdown(&self, cols: &[Column]) -> String {
        let index = |name: &str| {
            self.columns
                .iter()
                .position(|c| c == name)
                .unwrap_or_else(|| panic!("table {} has no column {name}", self.name))
        };
        let picked: Vec<(usize, Option<usize>)> =
            cols.iter().map(|c| (index(c.1), c.2.map(index))).collect();
        let mut s = String::from("|");
        for c in cols {
            s += &format!(" {} |", c.0);
        }
        s += "\n|";
        s += &"---|".repeat(cols.len());
        s += "\n";
        for row in &self.rows {
            s += "|";
            for &(v, e) in &picked {
                let cell = match (&row[v], e.map(|e| &row[e])) {
                    (Cell::Num(v), Some(Cell::Num(e))) => with_error(*v, *e),
                    (Cell::Num(v), _) => with_error(*v, None),
                    (Cell::Int(i), _) => i.to_string(),
                    (Cell::Bool(Some(b)), _) => (if *b { "yes" } else { "no" }).into(),
                    (Cell::Bool(None), _) => "–".into(),
                    (Cell::Text(t), _) if t.is_empty() => "–".into(),
                    (Cell::Text(t), _) => t.replace('|', "\\|"),
                };
                s += &format!(" {cell} |");
            }
            s += "\n";
        }
        s
    }

    pub fn to_json(&self) -> Value {
        Value::Array(
            self.rows
                .iter()
                .map(|r| {
                    let m: Map<String, Value> = self
                        .columns
                        .iter()
                        .cloned()
                        .zip(r.iter().map(Cell::json))
                        .collect();
                    Value::Object(m)
                })
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_value_keeps_the_digits_its_error_allows() {
        assert_eq!(with_error(Some(30.61), Some(2.258)), "30.6 ± 2.3");
        assert_eq!(with_error(Some(0.48), Some(0.0693)), "0.480 ± 0.069");
        assert_eq!(with_error(Some(767.6), Some(9.48)), "767.6 ± 9.5");
        assert_eq!(with_error(Some(506.2), Some(39.4)), "506 ± 39");
        assert_eq!(
            with_error(Some(249367.4), Some(5032.3)),
            "(2.494 ± 0.050)e5"
        );
        assert_eq!(with_error(Some(0.55389), None), "0.5539");
        assert_eq!(with_error(Some(1268.4), Some(0.0)), "1268");
        assert_eq!(with_error(Some(200.0), None), "200");
        assert_eq!(with_error(None, Some(1.0)), "–");
        assert_eq!(with_error(Some(f64::NAN), None), "–");
    }

    #[test]
    fn a_markdown_table_pairs_each_value_with_its_error_column() {
        let mut t = Table::new("t", &["d", "s", "s_err", "ok", "why"]);
        t.push(vec![
            Cell::Num(Some(3.0)),
            Cell::Num(Some(30.61)),
            Cell::Num(Some(2.258)),
            Cell::Bool(Some(true)),
            Cell::Text("a|b".into()),
        ]);
        let md = t.markdown(&[
            Column("D", "d", None),
            Column("<s>", "s", Some("s_err")),
            Column("ok", "ok", None),
            Column("why", "why", None),
        ]);
        assert_eq!(
            md,
            "| D | <s> | ok | why |\n|---|---|---|---|\n| 3 | 30.6 ± 2.3 | yes | a\\|b |\n"
        );
    }
}
