//! The avalanche record: one row of `avalanches.csv`. This struct is the
//! schema: the simulator writes it with serde, the CSV header is its field
//! list ([`columns`]), and the analysis reads the same names ([`read_csv`]).

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// One avalanche, as written to `avalanches.csv`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Avalanche {
    /// Replica (independent silo) it belongs to.
    pub replica: u32,
    /// Index within its replica, from 0.
    pub index: u32,
    /// Grains that passed the outlet since the flow was started.
    pub size: u64,
    /// The first avalanche after opening (left out of the statistics by default).
    pub transient: bool,
    /// Whether the blocking arch broken after it was found (false: the three
    /// grains nearest the outlet were removed instead).
    pub arch_found: bool,
    /// When the flow was started (outlet opened or arch broken), tau.
    pub start_tau: f64,
    pub first_passage_tau: Option<f64>,
    pub last_passage_tau: Option<f64>,
    /// `T`: from the first to the last passage.
    pub duration_tau: f64,
    pub duration_s: f64,
    /// When the clog was detected (end of the quiet window), tau.
    pub clog_tau: f64,
    /// `(s - 1) / T`; empty for `s <= 1`.
    pub flow_rate_per_tau: Option<f64>,
    pub flow_rate_per_s: Option<f64>,
    /// Mean translational kinetic energy of the grains inside the silo while
    /// it flowed (first to last passage), m g d; empty when `T = 0`.
    pub kinetic_energy: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    /// The same for the rotational energy.
    pub rotational_energy: Option<f64>,
    pub rotational_energy_mm2_s2: Option<f64>,
    /// The same for the pile alone (relocated grains still falling excluded).
    pub pile_energy: Option<f64>,
    pub pile_energy_mm2_s2: Option<f64>,
    /// Grains in the blocking arch found at the clog (0 if none).
    pub arch_grains: u32,
    /// Grains removed to restart the flow.
    pub removed_grains: u32,
}

/// The columns of `avalanches.csv`, in order: the field names of
/// [`Avalanche`], read off its serialisation so that they cannot drift.
pub fn columns() -> Vec<String> {
    let mut w = csv::Writer::from_writer(vec![]);
    w.serialize(Avalanche::default())
        .expect("a record serialises");
    let bytes = w.into_inner().expect("an in-memory writer");
    let text = String::from_utf8(bytes).expect("ASCII names");
    let header = text.lines().next().expect("a header line");
    header.split(',').map(str::to_string).collect()
}

/// The avalanche table as CSV text (header and one row per avalanche).
pub fn to_csv(records: &[Avalanche]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(vec![]);
    if records.is_empty() {
        w.write_record(columns())?;
    }
    for r in records {
        w.serialize(r)?;
    }
    Ok(w.into_inner()?)
}

/// One row of an `avalanches.csv` as the analysis reads it: the columns of
/// [`Avalanche`] it uses, each `None` where a file (an older version's, or
/// another program's) lacks the column or leaves the cell empty.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Row {
    pub replica: Option<i64>,
    pub index: Option<i64>,
    pub size: u64,
    pub transient: bool,
    pub arch_found: Option<bool>,
    pub duration_tau: Option<f64>,
    pub duration_s: Option<f64>,
    pub kinetic_energy: Option<f64>,
    pub kinetic_energy_mm2_s2: Option<f64>,
    pub rotational_energy_mm2_s2: Option<f64>,
    pub pile_energy_mm2_s2: Option<f64>,
    /// Grains of the arch that stopped the avalanche.
    pub arch_grains: Option<f64>,
    /// When the last grain passed the outlet, and when the clog was
    /// detected (tau): their difference is the pile's rest time.
    pub last_passage_tau: Option<f64>,
    pub clog_tau: Option<f64>,
}

impl Row {
    /// The pile's rest after the avalanche's last passage, up to the clog's
    /// detection (the quiet window included), tau; `None` without a
    /// passage or without either time.
    pub fn rest_tau(&self) -> Option<f64> {
        Some(self.clog_tau? - self.last_passage_tau?)
    }
}

/// The columns [`read_csv`] looks for (each is a column of [`columns`]).
pub const READ_COLUMNS: [&str; 14] = [
    "replica",
    "index",
    "size",
    "transient",
    "arch_found",
    "duration_tau",
    "duration_s",
    "kinetic_energy",
    "kinetic_energy_mm2_s2",
    "rotational_energy_mm2_s2",
    "pile_energy_mm2_s2",
    "arch_grains",
    "last_passage_tau",
    "clog_tau",
];

/// Largest `size` read: 2^53, the last integer every size below which is
/// exact in the number it is parsed as.
pub const MAX_SIZE: f64 = 9_007_199_254_740_992.0;

fn parse_bool(s: &str) -> Option<bool> {
    match s.trim().to_ascii_lowercase().as_str() {
        "true" | "1" | "yes" => Some(true),
        "false" | "0" | "no" => Some(false),
        _ => None,
    }
}

/// Read `avalanches.csv` by header name, so extra or reordered columns are
/// fine. `size` and `transient` are required; the rest may be missing or
/// empty (and `NaN`/`inf` cells count as empty). A missing `duration_s` is
/// computed from `duration_tau` in lab units.
pub fn read_csv(path: &Path) -> Result<Vec<Row>> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    parse_csv(file, path)
}

/// Read a replica's log of avalanches (`replicas/replica-KKK.csv`) while
/// its series may still be running: as [`read_csv`], less a last line with
/// no newline yet (the row being written).
pub fn read_replica_log(path: &Path) -> Result<Vec<Row>> {
    let mut bytes =
        std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let whole = bytes.iter().rposition(|&c| c == b'\n').map_or(0, |i| i + 1);
    bytes.truncate(whole);
    parse_csv(bytes.as_slice(), path)
}

/// Parse avalanche rows from `input`; `path` names it in errors.
fn parse_csv(input: impl std::io::Read, path: &Path) -> Result<Vec<Row>> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(input);
    let headers = rdr.headers()?.clone();
    let col: HashMap<&str, usize> = headers.iter().enumerate().map(|(i, h)| (h, i)).collect();
    let need = |name: &str| -> Result<usize> {
        col.get(name)
            .copied()
            .ok_or_else(|| anyhow!("{}: missing column `{name}`", path.display()))
    };
    let [c_rep, c_idx, _, _, c_arch, c_dt, c_ds, c_ek, c_ekmm, c_rot, c_pile, c_grains, c_last, c_clog] =
        READ_COLUMNS.map(|name| col.get(name).copied());
    let c_size = need("size")?;
    let c_transient = need("transient")?;

    let mut rows = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2; // header is line 1
        let rec = rec.with_context(|| format!("{}: line {line}", path.display()))?;
        let field = |c: Option<usize>| {
            c.and_then(|c| rec.get(c))
                .map(str::trim)
                .filter(|s| !s.is_empty())
        };
        let num = |c: Option<usize>, name: &str| -> Result<Option<f64>> {
            match field(c) {
                None => Ok(None),
                Some(s) => {
                    let v: f64 = s.parse().map_err(|_| {
                        anyhow!(
                            "{}: line {line}: `{name}` = {s:?} is not a number",
                            path.display()
                        )
                    })?;
                    Ok(v.is_finite().then_some(v))
                }
            }
        };
        let size_txt = field(Some(c_size))
            .ok_or_else(|| anyhow!("{}: line {line}: empty `size`", path.display()))?;
        // Accept "12" and "12.0": some writers print integers as floats.
        let size_f: f64 = size_txt.parse().map_err(|_| {
            anyhow!(
                "{}: line {line}: `size` = {size_txt:?} is not a number",
                path.display()
            )
        })?;
        if size_f > MAX_SIZE {
            bail!(
                "{}: line {line}: `size` = {size_txt:?} is beyond any avalanche (above 2^53 grains, where sizes are no longer exact)",
                path.display()
            );
        }
        if !(size_f >= 0.0 && size_f.fract() == 0.0) {
            bail!(
                "{}: line {line}: `size` = {size_txt:?} is not a non-negative integer",
                path.display()
            );
        }
        let transient_txt = field(Some(c_transient)).unwrap_or("");
        let transient = parse_bool(transient_txt).ok_or_else(|| {
            anyhow!(
                "{}: line {line}: `transient` = {transient_txt:?} is not true/false",
                path.display()
            )
        })?;
        let mut a = Row {
            replica: num(c_rep, "replica")?.map(|v| v as i64),
            index: num(c_idx, "index")?.map(|v| v as i64),
            size: size_f as u64,
            transient,
            arch_found: field(c_arch).and_then(parse_bool),
            duration_tau: num(c_dt, "duration_tau")?,
            duration_s: num(c_ds, "duration_s")?,
            kinetic_energy: num(c_ek, "kinetic_energy")?,
            kinetic_energy_mm2_s2: num(c_ekmm, "kinetic_energy_mm2_s2")?,
            rotational_energy_mm2_s2: num(c_rot, "rotational_energy_mm2_s2")?,
            pile_energy_mm2_s2: num(c_pile, "pile_energy_mm2_s2")?,
            arch_grains: num(c_grains, "arch_grains")?,
            last_passage_tau: num(c_last, "last_passage_tau")?,
            clog_tau: num(c_clog, "clog_tau")?,
        };
        if a.duration_s.is_none() {
            a.duration_s = a.duration_tau.map(|t| t * crate::units::TAU_S);
        }
        rows.push(a);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_the_field_list_in_order() {
        let c = columns();
        assert_eq!(c.len(), 21);
        assert_eq!(c[0], "replica");
        assert_eq!(c[2], "size");
        assert_eq!(c[20], "removed_grains");
        let empty = String::from_utf8(to_csv(&[]).unwrap()).unwrap();
        assert_eq!(empty.trim_end(), c.join(","));
    }

    #[test]
    fn every_column_the_reader_looks_for_is_written() {
        let c = columns();
        for name in READ_COLUMNS {
            assert!(c.iter().any(|x| x == name), "{name} is not a column");
        }
    }

    #[test]
    fn a_written_table_reads_back() {
        let a = Avalanche {
            replica: 1,
            index: 2,
            size: 17,
            transient: false,
            arch_found: true,
            duration_tau: 3.5,
            duration_s: 3.5 * crate::units::TAU_S,
            kinetic_energy: Some(0.25),
            ..Avalanche::default()
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.csv");
        std::fs::write(&path, to_csv(std::slice::from_ref(&a)).unwrap()).unwrap();
        let rows = read_csv(&path).unwrap();
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!((r.replica, r.index, r.size), (Some(1), Some(2), 17));
        assert_eq!(r.arch_found, Some(true));
        assert_eq!(r.duration_tau, Some(3.5));
        assert_eq!(r.kinetic_energy, Some(0.25));
        assert_eq!(r.kinetic_energy_mm2_s2, None);
    }

    #[test]
    fn the_rest_time_is_the_clog_less_the_last_passage() {
        let passed = Avalanche {
            size: 5,
            last_passage_tau: Some(100.25),
            clog_tau: 107.5,
            ..Avalanche::default()
        };
        let none = Avalanche {
            index: 1,
            clog_tau: 110.0,
            ..Avalanche::default()
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.csv");
        std::fs::write(&path, to_csv(&[passed, none]).unwrap()).unwrap();
        let rows = read_csv(&path).unwrap();
        assert_eq!(rows[0].last_passage_tau, Some(100.25));
        assert_eq!(rows[0].clog_tau, Some(107.5));
        assert_eq!(rows[0].rest_tau(), Some(7.25));
        // No grain passed: no last passage, no rest time.
        assert_eq!(rows[1].last_passage_tau, None);
        assert_eq!(rows[1].rest_tau(), None);
    }
}
