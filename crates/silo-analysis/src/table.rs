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
