//! `analyze` on sweeps with variants, and the comparison with the baseline.

mod common;

use common::{assert_warns, read_csv};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silo_analysis::sensitivity::{
    self, compare_variants, Comparison, PointStats, Scale, SlopeFit, VariantResult, Verdict,
    MOVES_SE,
};
use silo_analysis::stats::SettledPile;
use silo_analysis::{analyze, AnalysisOptions, AnalysisReport};
use std::fs;
use std::path::Path;

const D: f64 = 3.0;
const GRAVITIES: [f64; 2] = [0.01, 4.0];
/// The "short pile" variant: <s> x 1.5 at Gamma -> 0, and a slope of
/// ln<s> vs Gamma^0.5 larger by 0.3.
const BIG: &str = "silo.grains=315";
const NULL: &str = "contact.damping=reduced_mass";
const SLOPE_CHANGE: f64 = 0.3;
const S0_FACTOR: f64 = 1.5;

fn big_factor(g: f64) -> f64 {
    S0_FACTOR * (SLOPE_CHANGE * g.sqrt()).exp()
}

fn rows<'a>(r: &'a AnalysisReport, variant: &str, quantity: &str) -> Vec<&'a Comparison> {
    r.sensitivity
        .as_ref()
        .unwrap()
        .rows
        .iter()
        .filter(|c| c.variant == variant && c.quantity == quantity)
        .collect()
}

fn write_three_variants(dir: &Path, n: usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for g in GRAVITIES {
        common::write_variant_series(dir, "baseline", &mut rng, (D, g), n, 1.0);
        common::write_variant_series(dir, BIG, &mut rng, (D, g), n, big_factor(g));
        common::write_variant_series(dir, NULL, &mut rng, (D, g), n, 1.0);
    }
}

/// The outputs every variant analysis writes, consistent with each other.
fn check_variant_outputs(r: &AnalysisReport) {
    let out = &r.output_dir;
    for f in &r.files {
        assert!(out.join(f).is_file(), "{f} listed but missing");
    }
    let s = r.sensitivity.as_ref().expect("a sensitivity");
    let (h, csv_rows) = read_csv(&out.join("sensitivity.csv"));
    assert_eq!(csv_rows.len(), s.rows.len());
    assert!(h.iter().any(|c| c == "avalanches_to_resolve"));
    for row in &csv_rows {
        assert!(
            !row.iter().any(|c| c.eq_ignore_ascii_case("nan")),
            "no NaN cells: {row:?}"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("sensitivity.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), s.rows.len());
    assert_eq!(json["moves_threshold_se"], MOVES_SE);
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("id=\"sensitivity\""));
    assert!(html.contains("Sensitivity of variants"));
    if r.options.figures {
        let svg = fs::read_to_string(out.join("sensitivity.svg")).unwrap();
        let doc = roxmltree::Document::parse(&svg).expect("sensitivity.svg parses");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert!(html.contains("src=\"sensitivity.svg\""));
        assert!(html.contains("href=\"sensitivity.png\""));
        let dec = png::Decoder::new(fs::File::open(out.join("sensitivity.png")).unwrap());
        let info = dec.read_info().unwrap();
        assert!(info.info().width >= 900 && info.info().height >= 600);
    }
    for l in &r.variant_reports {
        let d = out.join(&l.dir);
        assert!(d.join("report.html").is_file(), "{}", l.dir);
        assert!(d.join("series.csv").is_file(), "{}", l.dir);
        let back: AnalysisReport =
            serde_json::from_str(&fs::read_to_string(d.join("analysis.json")).unwrap()).unwrap();
        assert_eq!(back.variant.as_deref(), Some(l.name.as_str()));
        assert_eq!(back.series.len(), l.series);
        assert!(
            back.series.iter().all(|s| s.path.contains(&l.name)),
            "a variant's analysis holds its own series only"
        );
        assert!(html.contains(&format!("{}/report.html", l.dir)));
    }
    let back: AnalysisReport =
        serde_json::from_str(&fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert!(back.sensitivity.is_some());
    let text = r.summary_table();
    assert!(text.contains("Sensitivity vs `baseline`"), "{text}");
}

#[test]
fn a_variant_with_larger_sizes_moves_ln_s_and_its_slope() {
    let t = tempfile::tempdir().unwrap();
    write_three_variants(t.path(), 400);
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    check_variant_outputs(&r);

    // The top level is the baseline's analysis alone: no pooled duplicates.
    assert_eq!(r.variant.as_deref(), Some("baseline"));
    assert_eq!(r.series.len(), 2);
    assert!(r
        .series
        .iter()
        .all(|s| s.path.starts_with("series/baseline/")));
    assert!(
        !r.warnings.iter().any(|w| w.contains("same parameters")),
        "{:#?}",
        r.warnings
    );
    assert_eq!(r.variant_reports.len(), 2);
    let s = r.sensitivity.as_ref().unwrap();
    assert!(s.baseline_found);
    assert_eq!(s.variants[0].name, "baseline");
    let big = s.variants.iter().find(|v| v.name == BIG).unwrap();
    assert_eq!(
        (big.factor.as_str(), big.level.as_str()),
        ("silo.grains", "315")
    );

    for c in rows(&r, BIG, "<s>") {
        let g = c.gravity.unwrap();
        let truth = big_factor(g).ln();
        let (d, e, z) = (
            c.difference.unwrap(),
            c.difference_err.unwrap(),
            c.z.unwrap(),
        );
        assert_eq!(c.scale, Scale::Log);
        assert!(
            (d - truth).abs() < 4.0 * e,
            "Γ={g}: Δln<s> = {d} ± {e}, truth {truth}"
        );
        // The error is the two relative sems in quadrature.
        let (v, ve) = (c.value.unwrap(), c.err.unwrap());
        let (b, be) = (c.baseline_value.unwrap(), c.baseline_err.unwrap());
        assert!((e - (ve / v).hypot(be / b)).abs() < 1e-12);
        assert!((d - (v / b).ln()).abs() < 1e-12);
        assert!((z - d / e).abs() < 1e-12);
        assert!((c.relative_change.unwrap() - (v / b - 1.0)).abs() < 1e-12);
        // Geometric sizes: sem/<s> = sqrt((m + 1)/(m n)); z close to its
        // expectation.
        let rel = |m: f64| ((m + 1.0) / (m * 400.0)).sqrt();
        let m = common::mean_of(D, g);
        let z_expected = truth / rel(m).hypot(rel(m * big_factor(g)));
        assert!(
            z > MOVES_SE && (z - z_expected).abs() < 4.0,
            "z = {z}, expected about {z_expected}"
        );
        assert_eq!(c.verdict, Verdict::Moves);
        assert_eq!(c.avalanches_to_resolve, None, "resolved already");
        assert_eq!((c.n, c.baseline_n), (Some(400.0), Some(400.0)));
    }
    let slope = rows(&r, BIG, "slope");
    assert_eq!(slope.len(), 1);
    let c = slope[0];
    let (d, e) = (c.difference.unwrap(), c.difference_err.unwrap());
    assert!((d - SLOPE_CHANGE).abs() < 4.0 * e, "Δslope = {d} ± {e}");
    assert!(c.z.unwrap() > MOVES_SE, "z = {:?}", c.z);
    assert_eq!(c.verdict, Verdict::Moves);
    let s0 = rows(&r, BIG, "<s0>");
    let (d, e) = (s0[0].difference.unwrap(), s0[0].difference_err.unwrap());
    assert!((d - S0_FACTOR.ln()).abs() < 4.0 * e, "Δln<s0> = {d} ± {e}");
    // The slope agrees with the variant's own analysis.
    let own: AnalysisReport = serde_json::from_str(
        &fs::read_to_string(r.output_dir.join(format!("variants/{BIG}/analysis.json"))).unwrap(),
    )
    .unwrap();
    assert_eq!(c.value, own.limits[0].fit_gamma.map(|f| f.b));

    // The variant that changes nothing (its series drawn from the
    // baseline's own distributions): every quantity within noise, with a
    // count of avalanches that would resolve what it shows.
    for q in ["<s>", "Q", "E_k", "slope", "<s0>"] {
        let compared = rows(&r, NULL, q);
        assert!(!compared.is_empty(), "{q}: not compared");
        for c in compared {
            let z = c.z.unwrap();
            assert!(
                z.abs() <= MOVES_SE,
                "{q}: z = {z} for a variant that changes nothing"
            );
            assert_eq!(c.verdict, Verdict::WithinNoise, "{q}");
            let need = c.avalanches_to_resolve.unwrap();
            assert!(need > c.n.unwrap(), "{q}: {need} > n");
            // Errors shrink as 1/sqrt(n): z grows as sqrt(n'/n).
            let z_then = z.abs() * (need / c.n.unwrap()).sqrt();
            assert!(
                (MOVES_SE - 1e-9..MOVES_SE * 1.01).contains(&z_then),
                "{q}: {z_then}"
            );
        }
    }
    // Q and E_k follow the same law in every variant.
    for q in ["Q", "E_k"] {
        assert!(rows(&r, BIG, q).iter().all(|c| c.z.unwrap().abs() < 4.0));
    }
    // Baseline rows hold the baseline's values and no difference.
    let base = rows(&r, "baseline", "<s>");
    assert_eq!(base.len(), 2);
    assert!(base
        .iter()
        .all(|c| c.verdict == Verdict::Baseline && c.difference.is_none()));

    let text = r.summary_table();
    assert!(text.contains(BIG) && text.contains("MOVES"), "{text}");
    assert!(text.contains("slope"), "{text}");
}

fn point(d: f64, g: f64, n: usize, m: f64, sem: f64) -> PointStats {
    PointStats {
        outlet: d,
        gravity: g,
        path: format!("series/x/D{d}_G{g}"),
        n,
        mean_size: Some(m),
        mean_size_error: Some(sem),
        flow_rate_per_s: Some(100.0),
        flow_rate_per_s_error: Some(2.0),
        kinetic_energy_mm2_s2: Some(1000.0),
        kinetic_energy_mm2_s2_error: Some(30.0),
        wall_seconds: None,
        pile: Default::default(),
        unfinished: false,
    }
}

#[test]
fn a_comparison_with_an_unfinished_series_on_either_side_is_marked_interim() {
    let running = PointStats {
        unfinished: true,
        ..point(3.0, 10.0, 95, 52.0, 6.0)
    };
    let s = compare_variants(
        "baseline",
        vec![
            variant(
                "baseline",
                vec![point(3.0, 0.1, 200, 26.0, 1.8), running],
                vec![],
            ),
            variant(
                "b=1",
                vec![
                    point(3.0, 0.1, 200, 27.0, 2.0),
                    point(3.0, 10.0, 200, 50.0, 5.0),
                ],
                vec![],
            ),
        ],
        20,
    );
    let rows: Vec<(f64, bool)> = s
        .rows
        .iter()
        .filter(|r| r.variant == "b=1" && r.quantity == "<s>")
        .map(|r| (r.gravity.unwrap(), r.unfinished))
        .collect();
    assert_eq!(
        rows,
        [(0.1, false), (10.0, true)],
        "the baseline's side at Gamma = 10 runs"
    );
    let text = sensitivity::summary(&s);
    assert!(text.contains("interim: a change marked so"), "{text}");
    let line = text.lines().find(|l| l.contains("Γ=10")).unwrap();
    assert!(line.contains("interim"), "{line}");
    let line = text.lines().find(|l| l.contains("Γ=0.1")).unwrap();
    assert!(!line.contains("interim"), "{line}");
}

fn variant(name: &str, series: Vec<PointStats>, slopes: Vec<SlopeFit>) -> VariantResult {
    let (factor, level) = sensitivity::factor_level(name);
    VariantResult {
        name: name.into(),
        factor,
        level,
        report_dir: format!("variants/{name}"),
        series,
        slopes,
        exponents: Vec::new(),
    }
}

#[test]
fn moves_only_beyond_three_standard_errors_and_the_resolving_count() {
    // ln-errors 0.1 on both sides: the combined error is 0.1 sqrt(2).
    let se = 0.1 * 2f64.sqrt();
    let base = variant("baseline", vec![point(3.0, 0.1, 100, 10.0, 1.0)], vec![]);
    let at = |z: f64| {
        let m = 10.0 * (z * se).exp();
        vec![point(3.0, 0.1, 100, m, 0.1 * m)]
    };
    let s = compare_variants(
        "baseline",
        vec![
            variant("a=below", at(2.9), vec![]),
            variant("a=above", at(3.1), vec![]),
            variant("a=minus", at(-3.1), vec![]),
            variant("a=same", at(0.0), vec![]),
            base,
        ],
        20,
    );
    let get = |v: &str, q: &str| {
        s.rows
            .iter()
            .find(|r| r.variant == v && r.quantity == q)
            .unwrap()
    };
    assert_eq!(s.variants[0].name, "baseline", "the baseline comes first");
    let below = get("a=below", "<s>");
    assert!((below.z.unwrap() - 2.9).abs() < 1e-9);
    assert_eq!(below.verdict, Verdict::WithinNoise);
    // 9 (0.1² 100 + 0.1² 100) / (2.9 se)² = 107.02: 108 avalanches per series.
    assert_eq!(below.avalanches_to_resolve, Some(108.0));
    assert!(below.note.is_empty(), "{}", below.note);
    assert_eq!(get("a=above", "<s>").verdict, Verdict::Moves);
    assert_eq!(get("a=above", "<s>").avalanches_to_resolve, None);
    assert_eq!(get("a=minus", "<s>").verdict, Verdict::Moves);
    assert!(get("a=minus", "<s>").difference.unwrap() < 0.0);
    let same = get("a=same", "<s>");
    assert_eq!(same.verdict, Verdict::WithinNoise);
    assert_eq!(same.avalanches_to_resolve, None);
    assert!(same.note.contains("no difference"), "{}", same.note);
    // Q and E_k are compared as values: equal here.
    assert_eq!(get("a=below", "Q").difference, Some(0.0));
    assert_eq!(get("a=below", "Q").scale, Scale::Linear);
    // Exactly 3 standard errors does not move.
    assert_eq!(
        sensitivity::avalanches_to_resolve(3.0, 1.0, 50.0, 0.0, 50.0),
        Some(50.0)
    );

    // A fit: the slope, with the mean avalanches of its series.
    let slope = |b: f64, e: f64| SlopeFit {
        outlet: 3.0,
        points: 2,
        n_mean: 200.0,
        slope: b,
        slope_err: Some(e),
        ln_s0: 1.0,
        ln_s0_err: Some(0.05),
        s0: 1f64.exp(),
        s0_err: Some(0.05 * 1f64.exp()),
        chi2_red: None,
        unfinished: false,
    };
    let s = compare_variants(
        "baseline",
        vec![
            variant("baseline", vec![], vec![slope(0.1, 0.03)]),
            variant("b=1", vec![], vec![slope(0.2, 0.04)]),
        ],
        20,
    );
    let r = s
        .rows
        .iter()
        .find(|r| r.variant == "b=1" && r.quantity == "slope")
        .unwrap();
    assert!((r.z.unwrap() - 2.0).abs() < 1e-9);
    // 9 (0.04² 200 + 0.03² 200) / 0.1² = 450.
    assert_eq!(r.avalanches_to_resolve, Some(450.0));
    assert!(!s.baseline_found, "a baseline without series is not found");
}

#[test]
fn few_avalanches_are_flagged() {
    let s = compare_variants(
        "baseline",
        vec![
            variant("baseline", vec![point(3.0, 0.1, 10, 10.0, 0.5)], vec![]),
            variant("a=1", vec![point(3.0, 0.1, 10, 20.0, 1.0)], vec![]),
        ],
        20,
    );
    let r = s
        .rows
        .iter()
        .find(|r| r.variant == "a=1" && r.quantity == "<s>")
        .unwrap();
    assert_eq!(r.verdict, Verdict::Moves);
    assert!(
        r.few_avalanches && r.note.contains("fewer than 20"),
        "{}",
        r.note
    );
    assert!(sensitivity::summary(&s).contains("MOVES (few avalanches)"));
}

#[test]
fn a_variant_missing_the_baseline_point_is_reported() {
    let t = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for g in [0.1, 1.0] {
        common::write_variant_series(t.path(), "baseline", &mut rng, (D, g), 100, 1.0);
    }
    // An extra point the baseline lacks, and a variant lacking one it has.
    for g in [0.1, 1.0, 3.0] {
        common::write_variant_series(
            t.path(),
            "protocol.removal=nearest",
            &mut rng,
            (D, g),
            100,
            1.0,
        );
    }
    common::write_variant_series(
        t.path(),
        "silo.grains=1050,silo.width=30.0",
        &mut rng,
        (D, 0.1),
        100,
        1.0,
    );
    // An unfinished series and a broken one.
    fs::create_dir_all(t.path().join("series/baseline/D3_G3.partial/checkpoint")).unwrap();
    let broken = t.path().join("series/protocol.removal=random/D3_G0.1");
    fs::create_dir_all(&broken).unwrap();
    fs::write(broken.join("summary.json"), "{ not json").unwrap();
    fs::write(broken.join("avalanches.csv"), common::HEADER).unwrap();

    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    check_variant_outputs(&r);
    assert_warns(
        &r.warnings,
        "protocol.removal=nearest: the baseline has no series at D=3 Γ=3",
    );
    assert_warns(
        &r.warnings,
        "silo.grains=1050,silo.width=30.0: no finished series at D=3 Γ=1",
    );
    assert_warns(&r.warnings, "1 unfinished series");
    // The broken file is named.
    assert_warns(
        &r.warnings,
        "series/protocol.removal=random/D3_G0.1 skipped",
    );
    let extra: Vec<_> = rows(&r, "protocol.removal=nearest", "<s>")
        .into_iter()
        .filter(|c| c.gravity == Some(3.0))
        .collect();
    assert_eq!(extra.len(), 1);
    assert_eq!(extra[0].verdict, Verdict::NoBaseline);
    assert!(extra[0].difference.is_none() && extra[0].value.is_some());
    // Its slope (3 gravities) is still compared with the baseline's (2).
    assert_eq!(rows(&r, "protocol.removal=nearest", "slope").len(), 1);
    // One gravity: no slope for the two-key variant.
    let wide = "silo.grains=1050,silo.width=30.0";
    assert!(rows(&r, wide, "slope").is_empty());
    let v = r
        .sensitivity
        .as_ref()
        .unwrap()
        .variants
        .iter()
        .find(|v| v.name == wide)
        .unwrap();
    assert_eq!(v.factor, "silo.grains + silo.width");
    assert_eq!(v.level, "1050, 30.0");
    let (h, csv_rows) = read_csv(&r.output_dir.join("sensitivity.csv"));
    let verdict = h.iter().position(|c| c == "verdict").unwrap();
    assert!(csv_rows.iter().any(|row| row[verdict] == "no baseline"));
}

#[test]
fn no_baseline_at_all_is_reported_not_crashed_on() {
    let t = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for g in [0.1, 1.0] {
        common::write_variant_series(
            t.path(),
            "contact.scaling=weight",
            &mut rng,
            (D, g),
            50,
            1.0,
        );
    }
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    check_variant_outputs(&r);
    assert!(r.series.is_empty());
    let s = r.sensitivity.as_ref().unwrap();
    assert!(!s.baseline_found);
    assert!(s.rows.iter().all(|c| c.verdict == Verdict::NoBaseline));
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("no finished series of the baseline")),
        "{:#?}",
        r.warnings
    );
    assert!(r.summary_table().contains("no baseline series"));
    // Another variant can be named the baseline.
    let opts = AnalysisOptions {
        baseline: "contact.scaling=weight".into(),
        figures: false,
        ..Default::default()
    };
    let r = analyze(t.path(), &opts).unwrap();
    assert_eq!(r.series.len(), 2);
    assert!(r.sensitivity.as_ref().unwrap().baseline_found);
}

#[test]
fn a_sweep_without_variants_is_analysed_as_before() {
    let t = tempfile::tempdir().unwrap();
    common::write_sweep(t.path(), &[2.5, 3.0], &[0.01, 0.1, 1.0], 100, 21);
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    let out = &r.output_dir;
    assert!(r.variant.is_none() && r.sensitivity.is_none() && r.variant_reports.is_empty());
    for f in [
        "sensitivity.csv",
        "sensitivity.json",
        "sensitivity.svg",
        "sensitivity.png",
    ] {
        assert!(!out.join(f).exists(), "{f}");
    }
    assert!(!out.join("variants").exists());
    assert!(!r.files.iter().any(|f| f.contains("sensitivity")));
    // analysis.json and the report carry none of the new keys.
    let json = fs::read_to_string(out.join("analysis.json")).unwrap();
    for key in [
        "\"sensitivity\"",
        "\"variant\"",
        "\"variant_reports\"",
        "\"baseline\"",
    ] {
        assert!(!json.contains(key), "{key} in analysis.json");
    }
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    assert!(!html.contains("Sensitivity") && !html.contains("variant"));
    let text = r.summary_table();
    assert!(!text.contains("Sensitivity") && !text.contains("Variant"));
    assert!(text.starts_with("    D        Γ      n"), "{text}");
    // The series' own numbers do not depend on the layout: the same
    // folders placed as the baseline of a sweep with variants give the
    // same series table.
    let v = tempfile::tempdir().unwrap();
    fs::create_dir_all(v.path().join("series/baseline")).unwrap();
    for e in fs::read_dir(t.path().join("series")).unwrap() {
        let e = e.unwrap().path();
        let dest = v
            .path()
            .join("series/baseline")
            .join(e.file_name().unwrap());
        fs::create_dir_all(&dest).unwrap();
        for f in ["summary.json", "avalanches.csv"] {
            fs::copy(e.join(f), dest.join(f)).unwrap();
        }
    }
    let rv = analyze(v.path(), &AnalysisOptions::default()).unwrap();
    assert_eq!(rv.series.len(), r.series.len());
    for (a, b) in r.series.iter().zip(&rv.series) {
        assert_eq!(
            (a.mean_size, a.flow_rate_per_s, a.p_b),
            (b.mean_size, b.flow_rate_per_s, b.p_b)
        );
    }
    for (a, b) in r.limits.iter().zip(&rv.limits) {
        assert_eq!(a.fit_gamma, b.fit_gamma);
    }
}

#[test]
fn variant_names_parse_into_factor_and_level() {
    assert_eq!(
        sensitivity::settings("silo.grains=1050,silo.width=30.0"),
        vec![
            ("silo.grains".to_string(), "1050".to_string()),
            ("silo.width".to_string(), "30.0".to_string())
        ]
    );
    assert_eq!(
        sensitivity::settings("a.b=[1, 2],c=x"),
        vec![
            ("a.b".to_string(), "[1, 2]".to_string()),
            ("c".to_string(), "x".to_string())
        ]
    );
    assert!(sensitivity::settings("baseline").is_empty());
    assert_eq!(
        sensitivity::factor_level("baseline"),
        ("baseline".to_string(), String::new())
    );
    assert_eq!(
        sensitivity::factor_level("contact.damping=reduced_mass"),
        ("contact.damping".to_string(), "reduced_mass".to_string())
    );
    // The variant folder level is recognised only below `series/`.
    let dir = Path::new("/x/sweep");
    assert_eq!(
        silo_analysis::variant_of(dir, Path::new("series/a=1/D3_G0.1")),
        Some("a=1".into())
    );
    assert_eq!(
        silo_analysis::variant_of(dir, Path::new("series/D3_G0.1")),
        None
    );
    assert_eq!(
        silo_analysis::variant_of(dir, Path::new("rerun/D3_G0.1")),
        None
    );
    assert_eq!(
        silo_analysis::variant_of(Path::new("/x/sweep/series"), Path::new("a=1/D3_G0.1")),
        Some("a=1".into())
    );
}

/// Not a check: writes a demo sweep with variants (baseline, a variant with
/// larger sizes and a steeper slope, one that changes nothing; D = 3 and
/// 3.5) and its analysis to `$SILO_SENSITIVITY_DEMO` (default
/// `silo_sensitivity_demo` in the temporary directory). Run with `--ignored`.
#[test]
#[ignore]
fn demo_variants() {
    let dir = std::env::var_os("SILO_SENSITIVITY_DEMO")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("silo_sensitivity_demo"));
    let dir = Path::new(&dir);
    let _ = fs::remove_dir_all(dir);
    write_three_variants(dir, 300);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for (v, f) in [("baseline", 1.0), (BIG, big_factor(4.0)), (NULL, 1.0)] {
        common::write_variant_series(dir, v, &mut rng, (3.5, 4.0), 300, f);
    }
    let r = analyze(dir, &AnalysisOptions::default()).unwrap();
    println!("{}", r.summary_table());
}

/// The screening's pattern: every variant's Q a little above the baseline's
/// (each within noise), because the baseline's one draw is low. Each row
/// alone cannot show it; the sign test across the variants flags it, and a
/// balanced set of variants is not flagged.
#[test]
fn variants_all_on_one_side_flag_the_baselines_own_draw() {
    let with_q = |q: f64| {
        let mut p = point(3.0, 3.0, 100, 35.0, 3.0);
        p.flow_rate_per_s = Some(q);
        p
    };
    let lopsided: Vec<VariantResult> =
        std::iter::once(variant("baseline", vec![with_q(100.0)], vec![]))
            .chain((0..7).map(|k| {
                variant(
                    &format!("a={k}"),
                    vec![with_q(103.0 + k as f64 * 0.5)],
                    vec![],
                )
            }))
            .collect();
    let lopsided_variants = lopsided.clone();
    let s = compare_variants("baseline", lopsided, 20);
    assert!(s
        .rows
        .iter()
        .filter(|r| r.quantity == "Q")
        .all(|r| r.verdict != Verdict::Moves));
    let q = s
        .baseline_checks
        .iter()
        .find(|c| c.quantity == "Q")
        .expect("a check of Q at D = 3, Gamma = 3");
    assert_eq!((q.variants, q.above, q.below), (7, 7, 0));
    assert!((q.sign_test_p - 2.0 / 128.0).abs() < 1e-12);
    assert!(q.suspect);
    assert!((q.median_relative_change.unwrap() - 0.045).abs() < 1e-12);
    let text = sensitivity::summary(&s);
    assert!(
        text.contains("Q at D=3 Γ=3: 7 of 7 variants above the baseline"),
        "{text}"
    );
    // <s> is equal everywhere: no non-zero difference, no check.
    assert!(s.baseline_checks.iter().all(|c| c.quantity != "<s>"));
    // A variant compared with a reference of its own (a replicate against
    // the others) says nothing of the baseline's draw: not counted.
    let mut with_own = lopsided_variants.clone();
    with_own.push(variant("replicate=2", vec![with_q(90.0)], vec![]));
    let own = sensitivity::OwnReference {
        variant: "replicate=2".into(),
        label: "replicate=1".into(),
        result: variant("replicate=1", vec![with_q(100.0)], vec![]),
    };
    let s = sensitivity::compare_variants_with("baseline", with_own, vec![own], 20);
    let q = s
        .baseline_checks
        .iter()
        .find(|c| c.quantity == "Q")
        .unwrap();
    assert_eq!((q.variants, q.above, q.below), (7, 7, 0));
    assert!(s
        .rows
        .iter()
        .filter(|r| r.variant == "replicate=2")
        .all(|r| r.reference == "replicate=1"));
    assert!(s
        .rows
        .iter()
        .filter(|r| r.variant.starts_with("a="))
        .all(|r| r.reference == "baseline"));

    let balanced: Vec<VariantResult> =
        std::iter::once(variant("baseline", vec![with_q(100.0)], vec![]))
            .chain((0..7).map(|k| {
                let q = if k % 2 == 0 { 103.0 } else { 97.0 };
                variant(&format!("a={k}"), vec![with_q(q)], vec![])
            }))
            .collect();
    let s = compare_variants("baseline", balanced, 20);
    let q = s
        .baseline_checks
        .iter()
        .find(|c| c.quantity == "Q")
        .unwrap();
    assert_eq!((q.above, q.below), (4, 3));
    assert!(!q.suspect);
    assert!(!sensitivity::summary(&s).contains("baseline check"));

    // Four variants cannot reach p < 0.05 (4 of 4: p = 0.125): no check.
    let four: Vec<VariantResult> =
        std::iter::once(variant("baseline", vec![with_q(100.0)], vec![]))
            .chain((0..4).map(|k| variant(&format!("a={k}"), vec![with_q(110.0)], vec![])))
            .collect();
    assert!(compare_variants("baseline", four, 20)
        .baseline_checks
        .is_empty());
}

/// Non-transient sizes of one series folder's `avalanches.csv`.
fn sizes_of(folder: &Path) -> Vec<f64> {
    let (h, rows) = read_csv(&folder.join("avalanches.csv"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (size, transient) = (col("size"), col("transient"));
    rows.iter()
        .filter(|r| r[transient] == "false")
        .map(|r| r[size].parse().unwrap())
        .collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// `silo sweep --replicates 3`: the baseline and `replicate=2`, `=3` (the
/// same sizes drawn with other seeds) beside one variant. The reference is
/// the pool of all three, avalanche by avalanche; each replicate is
/// compared with the pool of the other two; the baseline check leaves the
/// replicates out. `--no-pool-replicates` gives back the baseline alone.
#[test]
fn replicates_are_pooled_into_the_baseline_and_each_is_compared_with_the_others() {
    let t = tempfile::tempdir().unwrap();
    let n = 150;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let members = ["baseline", "replicate=2", "replicate=3"];
    for g in GRAVITIES {
        for m in members {
            common::write_variant_series(t.path(), m, &mut rng, (D, g), n, 1.0);
        }
        common::write_variant_series(t.path(), BIG, &mut rng, (D, g), n, big_factor(g));
        // What each run cost, as its summary.json records it: 10, 20, 30 s.
        for (k, m) in members.iter().enumerate() {
            let f = t
                .path()
                .join("series")
                .join(m)
                .join(format!("D{D}_G{g}/summary.json"));
            let mut j: serde_json::Value =
                serde_json::from_str(&fs::read_to_string(&f).unwrap()).unwrap();
            j["wall_seconds"] = serde_json::json!(10.0 * (k + 1) as f64);
            j["grain_steps"] = serde_json::json!(1000);
            // And its settled pile: one replica each, outlet pressures 1, 2, 6.
            let outlet = [1.0, 2.0, 6.0][k];
            j["outlet_pressure"] = serde_json::json!([outlet]);
            j["bottom_pressure"] = serde_json::json!([4.0]);
            j["weight_per_width"] = serde_json::json!(5.0);
            fs::write(&f, j.to_string()).unwrap();
        }
    }
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    let s = r.sensitivity.as_ref().unwrap();
    assert_eq!(s.pooled, ["replicate=1", "replicate=2", "replicate=3"]);
    // The pool's cost is its runs' together; each run's is its own.
    for g in GRAVITIES {
        let top = r.series_at(D, g).unwrap();
        assert_eq!(
            (top.wall_seconds, top.grain_steps),
            (Some(60.0), Some(3000))
        );
    }
    let run2 = s.variants.iter().find(|v| v.name == "replicate=2").unwrap();
    assert!(run2.series.iter().all(|p| p.wall_seconds == Some(20.0)));
    // The settled pile: the pool's outlet pressure is the mean over all its
    // runs' replicas; each run keeps its own; the weight is the same.
    for g in GRAVITIES {
        let top = r.series_at(D, g).unwrap();
        assert_eq!(
            top.pile,
            SettledPile {
                outlet_pressure: Some(3.0),
                bottom_pressure: Some(4.0),
                weight_per_width: Some(5.0)
            }
        );
    }
    assert!(run2
        .series
        .iter()
        .all(|p| p.pile.outlet_pressure == Some(2.0)));
    let (h, series_rows) = read_csv(&r.output_dir.join("series.csv"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    assert!(series_rows
        .iter()
        .all(|row| row[col("outlet_pressure")] == "3"
            && row[col("bottom_pressure")] == "4"
            && row[col("weight_per_width")] == "5"));
    // The tables hold only what the physics fixes: grain-steps, not wall time.
    assert!(h.iter().any(|c| c == "grain_steps") && !h.iter().any(|c| c == "wall_seconds"));
    let folder = |m: &str, g: f64| t.path().join("series").join(m).join(format!("D{D}_G{g}"));
    let pooled_sizes = |ms: &[&str], g: f64| -> Vec<f64> {
        ms.iter().flat_map(|m| sizes_of(&folder(m, g))).collect()
    };
    for g in GRAVITIES {
        // The top level is the pool: every member's avalanches at this point.
        let top = r.series_at(D, g).unwrap();
        let all = pooled_sizes(&members, g);
        assert_eq!(top.n, all.len());
        assert!((top.mean_size.unwrap() - mean(&all)).abs() < 1e-9 * mean(&all));
        assert!(top.path.contains("series/baseline/") && top.path.contains(" + "));
        // The variant is compared with the pool.
        let big = rows(&r, BIG, "<s>")
            .into_iter()
            .find(|c| c.gravity == Some(g))
            .unwrap();
        assert_eq!(big.reference, "baseline");
        assert_eq!(big.baseline_n, Some(all.len() as f64));
        assert!((big.baseline_value.unwrap() - mean(&all)).abs() < 1e-9 * mean(&all));
        // Each replicate against the other two.
        for (k, me) in ["replicate=1", "replicate=2", "replicate=3"]
            .iter()
            .enumerate()
        {
            let others: Vec<&str> = (0..3).filter(|&j| j != k).map(|j| members[j]).collect();
            let row = rows(&r, me, "<s>")
                .into_iter()
                .find(|c| c.gravity == Some(g))
                .unwrap_or_else(|| panic!("{me} at Γ={g}"));
            let theirs = pooled_sizes(&others, g);
            assert_eq!(row.baseline_n, Some(theirs.len() as f64), "{me}");
            assert!((row.baseline_value.unwrap() - mean(&theirs)).abs() < 1e-9 * mean(&theirs));
            assert!((row.value.unwrap() - mean(&sizes_of(&folder(members[k], g)))).abs() < 1e-9);
            let label: Vec<String> = (0..3)
                .filter(|&j| j != k)
                .map(|j| format!("replicate={}", j + 1))
                .collect();
            assert_eq!(row.reference, label.join(" + "));
            // Draws of one configuration: within noise of each other.
            assert_eq!(row.verdict, Verdict::WithinNoise, "{me}: z = {:?}", row.z);
        }
    }
    // The big variant still moves <s> against the pool.
    assert!(rows(&r, BIG, "<s>")
        .iter()
        .any(|c| c.verdict == Verdict::Moves));
    // replicate=1 (the baseline's folder alone) has its own analysis.
    let link = r
        .variant_reports
        .iter()
        .find(|l| l.name == "replicate=1")
        .expect("replicate=1's own analysis");
    assert!(r.output_dir.join(&link.dir).join("report.html").is_file());
    let (h, csv_rows) = read_csv(&r.output_dir.join("sensitivity.csv"));
    let reference = h.iter().position(|c| c == "reference").unwrap();
    assert!(csv_rows
        .iter()
        .any(|row| row[reference] == "replicate=2 + replicate=3"));
    assert!(r.summary_table().contains("is the pool of 3 runs"));
    let html = fs::read_to_string(r.output_dir.join("report.html")).unwrap();
    assert!(html.contains("pooled with its replicates"));

    // Not pooled: the baseline's folder alone, replicates compared with it.
    let opts = AnalysisOptions {
        pool_replicates: false,
        ..AnalysisOptions::default()
    };
    let r = analyze(t.path(), &opts).unwrap();
    let s = r.sensitivity.as_ref().unwrap();
    assert!(s.pooled.is_empty());
    assert_eq!(r.series_at(D, GRAVITIES[0]).unwrap().n, n);
    assert!(rows(&r, "replicate=1", "<s>").is_empty());
    assert!(rows(&r, "replicate=2", "<s>")
        .iter()
        .all(|c| c.reference == "baseline" && c.baseline_n == Some(n as f64)));

    // Replicates are of the sweep's baseline: compared with another
    // variant (--baseline), nothing is pooled.
    let opts = AnalysisOptions {
        baseline: BIG.into(),
        ..AnalysisOptions::default()
    };
    let r = analyze(t.path(), &opts).unwrap();
    assert!(r.sensitivity.as_ref().unwrap().pooled.is_empty());
    assert!(rows(&r, "replicate=2", "<s>")
        .iter()
        .all(|c| c.reference == BIG && c.baseline_n == Some(n as f64)));
}

/// The pile's height at three values, with and without frictional walls:
/// the variants that differ only in `silo.grains` are set side by side,
/// the baseline placed at the base's value read from its `config.toml`.
#[test]
fn variants_that_differ_only_in_one_numeric_key_form_curves_along_its_value() {
    const WALLS: &str = "silo.wall_friction=0.5";
    let variants = [
        ("baseline", 630.0),
        ("silo.grains=315", 315.0),
        ("silo.grains=1260", 1260.0),
        (WALLS, 630.0),
        ("silo.grains=315,silo.wall_friction=0.5", 315.0),
        ("silo.grains=1260,silo.wall_friction=0.5", 1260.0),
        (NULL, 630.0),
    ];
    let write = |dir: &Path, with_config: bool| {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for g in GRAVITIES {
            for (name, grains) in variants {
                // <s> falls with the height; the settled pile's pressure on
                // the outlet grows with it, less where the walls hold it.
                let factor = (630.0f64 / grains).sqrt();
                common::write_variant_series(dir, name, &mut rng, (D, g), 200, factor);
                let f = dir.join("series").join(name).join(format!("D{D}_G{g}"));
                let walls = name.contains("wall_friction");
                let weight = grains / 18.0 * g;
                let share = if walls { 0.25 } else { 0.0 };
                let mut j: serde_json::Value =
                    serde_json::from_str(&fs::read_to_string(f.join("summary.json")).unwrap())
                        .unwrap();
                j["outlet_pressure"] = serde_json::json!([1.5 * weight * (1.0 - share)]);
                j["bottom_pressure"] = serde_json::json!([weight * (1.0 - share)]);
                j["weight_per_width"] = serde_json::json!(weight);
                fs::write(f.join("summary.json"), j.to_string()).unwrap();
                if with_config && name == "baseline" {
                    fs::write(
                        f.join("config.toml"),
                        "seed = 1\n[silo]\ngrains = 630\nwall_friction = 0.0\n",
                    )
                    .unwrap();
                }
            }
        }
    };
    let t = tempfile::tempdir().unwrap();
    write(t.path(), true);
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    let s = r.sensitivity.as_ref().unwrap();
    let curves: Vec<(&str, &str, Vec<f64>, Vec<&str>)> = s
        .levels
        .iter()
        .map(|c| {
            (
                c.key.as_str(),
                c.with.as_str(),
                c.points.iter().map(|p| p.value).collect(),
                c.points.iter().map(|p| p.variant.as_str()).collect(),
            )
        })
        .collect();
    // Two values of the wall friction are no curve, nor is a word.
    assert_eq!(
        curves,
        [
            (
                "silo.grains",
                "",
                vec![315.0, 630.0, 1260.0],
                vec!["silo.grains=315", "baseline", "silo.grains=1260"]
            ),
            (
                "silo.grains",
                WALLS,
                vec![315.0, 630.0, 1260.0],
                vec![
                    "silo.grains=315,silo.wall_friction=0.5",
                    WALLS,
                    "silo.grains=1260,silo.wall_friction=0.5"
                ]
            ),
        ]
    );
    // Each point carries its variant's own series and fits.
    for c in &s.levels {
        for p in &c.points {
            let v = s.variants.iter().find(|v| v.name == p.variant).unwrap();
            assert_eq!(p.series.len(), 2);
            for (a, b) in p.series.iter().zip(&v.series) {
                assert_eq!((a.mean_size, a.pile), (b.mean_size, b.pile));
            }
            assert_eq!(p.slopes.len(), 1);
        }
    }
    // The table: one row per curve, variant and series, with the walls'
    // share of the weight computed from the pressures.
    let (h, table) = read_csv(&r.output_dir.join("sensitivity_levels.csv"));
    assert_eq!(table.len(), 2 * 3 * GRAVITIES.len());
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    for row in &table {
        let share: f64 = row[col("wall_share")].parse().unwrap();
        let expected = if row[col("with")].is_empty() {
            0.0
        } else {
            0.25
        };
        assert!((share - expected).abs() < 1e-12, "{row:?}");
        let value: f64 = row[col("value")].parse().unwrap();
        let g: f64 = row[col("gravity")].parse().unwrap();
        let p: f64 = row[col("outlet_pressure")].parse().unwrap();
        assert!(
            (p - 1.5 * value / 18.0 * g * (1.0 - expected)).abs() < 1e-9 * p,
            "{row:?}"
        );
    }
    let svg = r.output_dir.join("sensitivity_levels_silo.grains.svg");
    roxmltree::Document::parse(&fs::read_to_string(&svg).unwrap()).expect("the figure parses");
    // Four panels, two by two.
    let png = fs::File::open(r.output_dir.join("sensitivity_levels_silo.grains.png")).unwrap();
    let info = png::Decoder::new(png).read_info().unwrap();
    assert_eq!((info.info().width, info.info().height), (1400, 1200));
    let html = fs::read_to_string(r.output_dir.join("report.html")).unwrap();
    assert!(html.contains("src=\"sensitivity_levels_silo.grains.svg\""));
    assert!(
        html.contains("side by side against that value (the figures above; table:"),
        "the report says what the curves are"
    );
    assert!(r.files.iter().any(|f| f == "sensitivity_levels.csv"));

    // Without the baseline's config.toml the base's value is unknown: the
    // variants that leave the key alone cannot be placed, two values remain,
    // and there is no curve (nor a table).
    let t = tempfile::tempdir().unwrap();
    write(t.path(), false);
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    assert!(r.sensitivity.as_ref().unwrap().levels.is_empty());
    assert!(!r.output_dir.join("sensitivity_levels.csv").exists());
}

#[test]
fn a_baseline_named_but_not_in_the_sweep_is_refused_naming_the_variants() {
    let t = tempfile::tempdir().unwrap();
    write_three_variants(t.path(), 30);
    let opts = |name: &str| AnalysisOptions {
        baseline: name.into(),
        figures: false,
        ..Default::default()
    };
    let e = analyze(t.path(), &opts("contact.scaling=wieght"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--baseline contact.scaling=wieght: no variant of that name")
            && e.contains("(its variants: baseline; "),
        "{e}"
    );
    assert!(!t.path().join("analysis").exists(), "nothing written");
    // A variant whose series are all still running is a variant of the
    // sweep: its name is accepted, with the warning that it has none.
    fs::create_dir_all(t.path().join("series/silo.width=30.0/D3_G0.1.partial")).unwrap();
    let r = analyze(t.path(), &opts("silo.width=30.0")).unwrap();
    assert!(!r.sensitivity.unwrap().baseline_found);
    // A sweep without variants has nothing to compare.
    let flat = tempfile::tempdir().unwrap();
    common::write_sweep(flat.path(), &[3.0], &[0.1, 1.0], 30, 5);
    let e = analyze(flat.path(), &opts("silo.width=30.0"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("a sweep without variants"), "{e}");
}

#[test]
fn the_analysis_of_a_variant_no_longer_analysed_is_removed_not_left_stale() {
    let t = tempfile::tempdir().unwrap();
    write_three_variants(t.path(), 30);
    let opts = AnalysisOptions {
        figures: false,
        ..Default::default()
    };
    analyze(t.path(), &opts).unwrap();
    let variants = t.path().join("analysis/variants");
    assert!(variants.join(NULL).join("series.csv").is_file());
    // A folder of the user's own beside them is not this analysis' output.
    fs::create_dir_all(variants.join("notes")).unwrap();
    fs::write(variants.join("notes/readme.txt"), "mine").unwrap();
    // The variant's series go (as when they are read only with --partial).
    fs::remove_dir_all(t.path().join("series").join(NULL)).unwrap();
    let r = analyze(t.path(), &opts).unwrap();
    assert!(
        !variants.join(NULL).exists(),
        "a stale analysis stays beside the current ones"
    );
    assert!(variants.join(BIG).join("series.csv").is_file());
    assert!(variants.join("notes/readme.txt").is_file());
    assert!(r.variant_reports.iter().all(|v| v.name != NULL));
}
