//! Synthetic sweeps in the simulator's file format, from known laws.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fs;
use std::path::Path;

pub const HEADER: &str = "replica,index,size,transient,arch_found,start_tau,first_passage_tau,last_passage_tau,duration_tau,duration_s,clog_tau,flow_rate_per_tau,flow_rate_per_s,kinetic_energy,kinetic_energy_mm2_s2,rotational_energy,rotational_energy_mm2_s2,pile_energy,pile_energy_mm2_s2,arch_grains,removed_grains";
pub const TAU_S: f64 = 0.010096375546923;

/// The laws the synthetic data follow.
pub fn s0_of(d: f64) -> f64 {
    2.0 * (0.25 * d * d).exp()
}
/// ln<s> = ln s0 + C Q: linear in Gamma^0.5 at fixed D (Q ~ Gamma^0.5), and
/// <s>/<s0> collapses exactly as a function of Q.
pub const C: f64 = 0.003;
pub fn mean_of(d: f64, g: f64) -> f64 {
    s0_of(d) * (C * q_of(d, g)).exp()
}
pub fn q_of(d: f64, g: f64) -> f64 {
    40.0 * g.sqrt() * (d - 1.0).powf(1.5)
}
pub fn ek_of(d: f64, g: f64) -> f64 {
    5000.0 * g * (d - 1.0)
}

/// A geometric sample on {0, 1, ...} with mean `m`: P(s) = p^s (1-p), p = m/(m+1).
pub fn geometric(rng: &mut impl Rng, m: f64) -> u64 {
    let p = m / (m + 1.0);
    let u: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    (u.ln() / p.ln()).floor() as u64
}

/// avalanches.csv text: `n` non-transient rows plus one transient first row.
pub fn avalanche_csv(rng: &mut impl Rng, d: f64, g: f64, n: usize) -> String {
    avalanche_csv_with(rng, d, g, n, mean_of(d, g), q_of(d, g), ek_of(d, g))
}

/// [`avalanche_csv`] with a given mean size `m`, flow rate `q` and energy `ek_mean`.
pub fn avalanche_csv_with(
    rng: &mut impl Rng,
    d: f64,
    g: f64,
    n: usize,
    m: f64,
    q: f64,
    ek_mean: f64,
) -> String {
    let _ = (d, g);
    let mut out = String::from(HEADER);
    out.push('\n');
    let mut t = 0.0;
    for i in 0..=n {
        let s = if i == 0 {
            3 * m as u64
        } else {
            geometric(rng, m)
        };
        let dur_s = if s >= 2 {
            (s - 1) as f64 / q * rng.gen_range(0.8..1.2)
        } else {
            0.0
        };
        let dur_tau = dur_s / TAU_S;
        let ek = if dur_s > 0.0 {
            ek_mean * rng.gen_range(0.9..1.1)
        } else {
            0.0
        };
        let (fr_tau, fr_s) = if s >= 2 {
            (
                format!("{}", (s - 1) as f64 / dur_tau),
                format!("{}", (s - 1) as f64 / dur_s),
            )
        } else {
            (String::new(), String::new())
        };
        out.push_str(&format!(
            "0,{i},{s},{},true,{t},{t},{},{dur_tau},{dur_s},{},{fr_tau},{fr_s},{},{ek},{},{},{},{},5,3\n",
            i == 0,
            t + dur_tau,
            t + dur_tau + 2.0,
            ek / 9810.0,
            ek / 9810.0 * 0.1,
            ek * 0.1,
            ek / 9810.0 * 0.8,
            ek * 0.8,
        ));
        t += dur_tau + 3.0;
    }
    out
}

pub fn summary_json(d: f64, g: f64, n: usize) -> String {
    format!(
        "{{\"outlet\": {d}, \"gravity\": {g}, \"avalanches\": {n}, \"mean_size\": null, \"mean_size_sem\": 0.0, \
         \"flow_rate_per_s\": 0.0, \"kinetic_energy_mm2_s2\": 0.0, \"e_rest\": 0.00063, \"extra_field\": [1, 2]}}"
    )
}

/// Writes `dir/series/D{d}_G{g}/{summary.json, avalanches.csv}`.
pub fn write_series(dir: &Path, rng: &mut impl Rng, d: f64, g: f64, n: usize) {
    let f = dir.join("series").join(format!("D{d}_G{g}"));
    fs::create_dir_all(&f).unwrap();
    fs::write(f.join("summary.json"), summary_json(d, g, n)).unwrap();
    fs::write(f.join("avalanches.csv"), avalanche_csv(rng, d, g, n)).unwrap();
}

pub fn write_sweep(dir: &Path, outlets: &[f64], gravities: &[f64], n: usize, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for &d in outlets {
        for &g in gravities {
            write_series(dir, &mut rng, d, g, n);
        }
    }
}

/// Writes `dir/series/<variant>/D{d}_G{g}/` (the layout of a sweep with
/// variants) with mean size `mean_of(d, g) * size_factor`.
pub fn write_variant_series(
    dir: &Path,
    variant: &str,
    rng: &mut impl Rng,
    (d, g): (f64, f64),
    n: usize,
    size_factor: f64,
) {
    let f = dir.join("series").join(variant).join(format!("D{d}_G{g}"));
    fs::create_dir_all(&f).unwrap();
    fs::write(f.join("summary.json"), summary_json(d, g, n)).unwrap();
    let csv = avalanche_csv_with(
        rng,
        d,
        g,
        n,
        mean_of(d, g) * size_factor,
        q_of(d, g),
        ek_of(d, g),
    );
    fs::write(f.join("avalanches.csv"), csv).unwrap();
}

/// A CSV file's header and rows, as text.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let h = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (h, rows)
}

/// Panics, listing them all, unless one of `warnings` contains `part`.
pub fn assert_warns(warnings: &[String], part: &str) {
    assert!(
        warnings.iter().any(|w| w.contains(part)),
        "no warning contains {part:?}: {warnings:#?}"
    );
}

/// Copies a campaign's folder, less its unfinished series (`*.partial`),
/// its analysis and its locks.
pub fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().to_string();
        if name.ends_with(".partial") || name == "analysis" || name == "tasks" {
            continue;
        }
        let target = to.join(&name);
        if e.path().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            fs::copy(e.path(), &target).unwrap();
        }
    }
}
