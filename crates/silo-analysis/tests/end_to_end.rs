//! `analyze` on synthetic sweeps written in the simulator's format.

mod common;

use common::{assert_warns, read_csv};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silo_analysis::{analyze, AnalysisOptions, AnalysisReport};
use std::fs;
use std::path::Path;

const FIGURES: [&str; 14] = [
    "fig02_s_vs_sqrt_gamma",
    "fig03_s_vs_q",
    "fig04a_norm_s_vs_q",
    "fig04b_norm_s_vs_sqrt_ek",
    "fig04c_ek_vs_q",
    "fig05_collapse_scan",
    "fig06_s_vs_d",
    "fig07_k_vs_gamma",
    "fig08_pb_vs_d",
    "fig09_pb_vs_ek",
    "fig10_q_vs_gamma",
    "fig11_q_vs_d_minus_1",
    "fig12_ek_vs_gamma",
    "fig13_ek_vs_d_minus_1",
];
const TABLES: [&str; 5] = ["series", "limit_sizes", "k_fits", "scalings", "collapse"];

fn col<'a>(h: &[String], row: &'a [String], name: &str) -> &'a str {
    &row[h
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"))]
}

/// Decodes a PNG and returns (width, height, share of non-white pixels).
fn decode_png(path: &Path) -> (u32, u32, f64) {
    let dec = png::Decoder::new(fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let bytes = &buf[..info.buffer_size()];
    let channels = info.color_type.samples();
    let ink = bytes
        .chunks(channels)
        .filter(|p| p.iter().take(3).any(|&c| c < 200))
        .count();
    (
        info.width,
        info.height,
        ink as f64 / (info.width * info.height) as f64,
    )
}

fn check_outputs(r: &AnalysisReport) {
    let out = &r.output_dir;
    for f in &r.files {
        assert!(out.join(f).is_file(), "{f} listed but missing");
    }
    for t in TABLES {
        let (h, rows) = read_csv(&out.join(format!("{t}.csv")));
        assert!(!h.is_empty());
        let json: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join(format!("{t}.json"))).unwrap())
                .unwrap();
        assert_eq!(
            json.as_array().unwrap().len(),
            rows.len(),
            "{t}: CSV and JSON rows"
        );
    }
    for s in r.scans() {
        let (h, rows) = read_csv(&out.join(format!("collapse_scan_{}.csv", s.name)));
        assert_eq!(h[0], s.parameter);
        assert_eq!(rows.len(), s.grid.len());
    }
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    for f in FIGURES {
        let svg = out.join(format!("{f}.svg"));
        let text = fs::read_to_string(&svg).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{f}.svg: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert!(
            doc.descendants().filter(|n| n.has_tag_name("text")).count() > 5,
            "{f}.svg has text"
        );
        let (w, h, ink) = decode_png(&out.join(format!("{f}.png")));
        assert!(w >= 900 && h >= 600, "{f}.png is {w}x{h}");
        assert!(
            ink > 0.005 && ink < 0.5,
            "{f}.png: {ink} of the pixels are drawn"
        );
        assert!(
            html.contains(&format!("src=\"{f}.svg\"")),
            "report shows {f}"
        );
        assert!(
            html.contains(&format!("href=\"{f}.png\"")),
            "report links {f}.png"
        );
    }
    for f in &r.files {
        if f != "report.html" {
            assert!(
                html.contains(&format!("\"{f}\"")),
                "report.html references {f}"
            );
        }
    }
    let json = fs::read_to_string(out.join("analysis.json")).unwrap();
    let back: AnalysisReport = serde_json::from_str(&json).expect("analysis.json parses back");
    assert_eq!(back.series.len(), r.series.len());
    assert!(!r.summary_table().is_empty());
}

#[test]
fn full_sweep_writes_everything_and_recovers_the_laws() {
    let t = tempfile::tempdir().unwrap();
    let outlets = [2.5, 3.0, 4.0];
    let gravities = [0.001, 0.01, 0.1, 1.0];
    common::write_sweep(t.path(), &outlets, &gravities, 600, 21);
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    assert_eq!(r.series.len(), 12);
    check_outputs(&r);

    let (h, rows) = read_csv(&r.output_dir.join("series.csv"));
    assert_eq!(rows.len(), 12);
    for row in &rows {
        assert_eq!(col(&h, row, "n"), "600", "the transient row is left out");
        assert!(!col(&h, row, "p_b").is_empty());
    }
    // Recomputed <s> agrees with the generating law within 4 sem.
    for s in &r.series {
        let m = common::mean_of(s.outlet, s.gravity);
        let (v, e) = (s.mean_size.unwrap(), s.mean_size_sem.unwrap());
        assert!(
            (v - m).abs() < 4.0 * e,
            "{}: <s> = {v} ± {e}, expected {m}",
            s.label()
        );
        let q = common::q_of(s.outlet, s.gravity);
        assert!(
            (s.flow_rate_per_s.unwrap() - q).abs() < 0.05 * q,
            "{}: Q",
            s.label()
        );
        assert!(
            s.geometric.as_ref().unwrap().p_value.unwrap() > 1e-4,
            "{}: geometric sample rejected",
            s.label()
        );
    }
    for l in &r.limits {
        let (v, e) = (l.s0.unwrap(), l.s0_err.unwrap());
        let truth = common::s0_of(l.outlet);
        assert!(
            (v - truth).abs() < 4.0 * e,
            "D={}: <s0> = {v} ± {e}, expected {truth}",
            l.outlet
        );
    }
    let exp = |rel: &str, group: &str| {
        r.scalings
            .iter()
            .find(|s| s.relation == rel && s.group == group)
            .unwrap()
            .law
            .unwrap()
            .exponent
    };
    assert!((exp("Q vs Gamma", "D=3") - 0.5).abs() < 0.02);
    assert!((exp("Q vs D-1", "Γ=0.1") - 1.5).abs() < 0.1);
    assert!((exp("E_k vs Gamma", "D=4") - 1.0).abs() < 0.02);
    let p = r.k_fits.s0.law.unwrap();
    assert!(
        (p.rate - 0.25).abs() < 4.0 * p.rate_err.unwrap(),
        "p2 = {} ± {:?}",
        p.rate,
        p.rate_err
    );

    // A second run must not read its own output as a series.
    let again = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    assert_eq!(again.series.len(), 12);
    assert_eq!(again.limits.len(), r.limits.len());
}

#[test]
fn sparse_sweep_warns_and_does_not_panic() {
    let t = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for g in [0.01, 0.1, 1.0] {
        common::write_series(t.path(), &mut rng, 3.0, g, 200);
    }
    // A series of only 3 avalanches, and an outlet with a single gravity.
    common::write_series(t.path(), &mut rng, 2.5, 0.1, 3);
    common::write_series(t.path(), &mut rng, 4.0, 1.0, 100);
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    check_outputs(&r);
    assert_warns(&r.warnings, "only 3 avalanches");
    assert_warns(
        &r.warnings,
        "D=4: fit of ln<s> vs Γ^0.5: 1 usable point(s), no fit",
    );
    assert_warns(&r.warnings, "D=4: no <s0>");
    let l4 = r.limit(4.0).unwrap();
    assert!(l4.s0.is_none() && l4.fit_gamma.is_none());

    let (h, rows) = read_csv(&r.output_dir.join("series.csv"));
    for row in &rows {
        let d = col(&h, row, "outlet");
        if d == "4" || d == "2.5" {
            assert_eq!(col(&h, row, "p_b"), "", "no <s0>: empty cell, not NaN");
            assert!(!col(&h, row, "warning").is_empty());
        }
        assert!(
            !row.iter().any(|c| c.eq_ignore_ascii_case("nan")),
            "no NaN cells: {row:?}"
        );
    }
    let (h, rows) = read_csv(&r.output_dir.join("limit_sizes.csv"));
    let row4 = rows.iter().find(|r| col(&h, r, "outlet") == "4").unwrap();
    assert_eq!(col(&h, row4, "s0_used"), "");
    assert!(col(&h, row4, "warning").contains("no fit"));
    let json = fs::read_to_string(r.output_dir.join("analysis.json")).unwrap();
    assert!(!json.contains("NaN"));
}

#[test]
fn degenerate_series_do_not_panic() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("zeros");
    fs::create_dir_all(&dir).unwrap();
    fs::write(
        dir.join("summary.json"),
        common::summary_json(2.5, 0.001, 5),
    )
    .unwrap();
    let mut csv = format!("{}\n", common::HEADER);
    for i in 0..5 {
        csv.push_str(&format!(
            "0,{i},0,{},true,0,0,0,0,0,0,,,,,,,,,0,3\n",
            i == 0
        ));
    }
    fs::write(dir.join("avalanches.csv"), csv).unwrap();
    let only_transient = t.path().join("transient_only");
    fs::create_dir_all(&only_transient).unwrap();
    fs::write(
        only_transient.join("summary.json"),
        common::summary_json(3.0, 0.1, 0),
    )
    .unwrap();
    fs::write(
        only_transient.join("avalanches.csv"),
        format!(
            "{}\n0,0,40,true,true,0,0,1,1,0.01,3,39,3900,1,1,0,0,0,0,3,3\n",
            common::HEADER
        ),
    )
    .unwrap();
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    check_outputs(&r);
    let z = r.series_at(2.5, 0.001).unwrap();
    assert_eq!(z.mean_size, Some(0.0));
    assert!(z.warnings.iter().any(|w| w.contains("size 0")));
    let e = r.series_at(3.0, 0.1).unwrap();
    assert_eq!(e.n, 0);
    assert!(e.mean_size.is_none());
}

#[test]
fn empty_directory_is_an_error() {
    let t = tempfile::tempdir().unwrap();
    let e = analyze(t.path(), &AnalysisOptions::default()).unwrap_err();
    assert!(format!("{e:#}").contains("no usable series"));
}

#[test]
fn options_change_the_analysis() {
    let t = tempfile::tempdir().unwrap();
    common::write_sweep(t.path(), &[3.0], &[0.01, 0.1, 1.0], 50, 9);
    let opts = AnalysisOptions {
        include_transients: true,
        figures: false,
        ..Default::default()
    };
    let r = analyze(t.path(), &opts).unwrap();
    assert!(r.series.iter().all(|s| s.n == 51));
    assert!(!r.output_dir.join("fig02_s_vs_sqrt_gamma.png").exists());
    assert!(r.output_dir.join("report.html").exists());
    // Options round-trip through JSON, and missing fields take defaults.
    let o: AnalysisOptions = serde_json::from_str(r#"{"min_avalanches": 5}"#).unwrap();
    assert_eq!(
        o,
        AnalysisOptions {
            min_avalanches: 5,
            ..Default::default()
        }
    );
}

/// Not a check: writes a demo sweep (4 outlets x 6 gravities) and its
/// analysis to `$SILO_ANALYSIS_DEMO` (default `silo_analysis_demo` in the temporary directory), to
/// look at the figures and the report. Run with `--ignored`.
#[test]
#[ignore]
fn demo_sweep() {
    let dir = std::env::var_os("SILO_ANALYSIS_DEMO")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("silo_analysis_demo"));
    let dir = Path::new(&dir);
    let _ = fs::remove_dir_all(dir);
    common::write_sweep(
        dir,
        &[2.5, 3.0, 3.5, 4.0],
        &[0.001, 0.01, 0.1, 1.0, 3.0, 10.0],
        400,
        7,
    );
    let r = analyze(dir, &AnalysisOptions::default()).unwrap();
    println!("{}", r.summary_table());
}

#[test]
fn duplicate_series_and_summary_mismatch_are_flagged() {
    let t = tempfile::tempdir().unwrap();
    common::write_sweep(t.path(), &[3.0], &[0.1, 1.0], 30, 4);
    // A second folder with the same (D, Gamma), and a summary whose
    // mean_size disagrees with its avalanches.
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let dup = t.path().join("rerun/D3_G0.1");
    fs::create_dir_all(&dup).unwrap();
    fs::write(
        dup.join("avalanches.csv"),
        common::avalanche_csv(&mut rng, 3.0, 0.1, 30),
    )
    .unwrap();
    fs::write(
        dup.join("summary.json"),
        r#"{"outlet": 3.0, "gravity": 0.1, "mean_size": 12345.0}"#,
    )
    .unwrap();
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    assert_eq!(r.series.len(), 3);
    assert_warns(&r.warnings, "same parameters");
    assert_warns(&r.warnings, "mean_size = 12345");
}

/// Gives every series' summary.json a contact object as `silo` writes it.
fn with_contact(dir: &Path, contact: impl Fn(f64) -> String) {
    for entry in fs::read_dir(dir.join("series")).unwrap() {
        let path = entry.unwrap().path().join("summary.json");
        let text = fs::read_to_string(&path).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let g = v["gravity"].as_f64().unwrap();
        let text = text.trim_end().trim_end_matches('}').to_string();
        fs::write(&path, format!("{text}, \"contact\": {}}}", contact(g))).unwrap();
    }
}

#[test]
fn the_report_says_how_the_grains_softness_runs_with_gravity() {
    let options = AnalysisOptions {
        figures: false,
        ..AnalysisOptions::default()
    };
    // Without a recorded contact (an older series) there is nothing to say.
    let t = tempfile::tempdir().unwrap();
    common::write_sweep(t.path(), &[3.0], &[0.1, 1.0, 10.0], 30, 4);
    let r = analyze(t.path(), &options).unwrap();
    assert!(!r.summary_table().contains("Softness"));

    // "reference": kappa = 1e5 / Gamma, one restitution.
    with_contact(t.path(), |g| {
        format!(
            "{{\"softness\": {}, \"restitution_grain_grain\": 0.058327740509778556}}",
            1e5 / g
        )
    });
    let r = analyze(t.path(), &options).unwrap();
    let line = "Softness κ = k_n d/(m Γ g) from 1e6 (Γ = 0.1) to 1e4 (Γ = 10), restitution 0.0583 in every series";
    assert!(r.summary_table().contains(line), "{}", r.summary_table());
    let html = fs::read_to_string(r.output_dir.join("report.html")).unwrap();
    assert!(html.contains(line) && html.contains("in part a softness effect"));

    // "weight_damping": kappa = 1e5 / Gamma, over-damped from Gamma = 2.2 on.
    let t = tempfile::tempdir().unwrap();
    common::write_sweep(t.path(), &[3.0], &[0.1, 10.0], 30, 4);
    with_contact(t.path(), |g| {
        let e = if g < 1.0 { "0.5056" } else { "null" };
        format!(
            "{{\"softness\": {}, \"restitution_grain_grain\": {e}}}",
            1e5 / g
        )
    });
    let r = analyze(t.path(), &options).unwrap();
    assert!(
        r.summary_table()
            .contains("restitution from over-damped (Γ = 10) to 0.506 (Γ = 0.1)"),
        "{}",
        r.summary_table()
    );

    // "weight": one softness at every gravity, so only the numerics differ.
    let t = tempfile::tempdir().unwrap();
    common::write_sweep(t.path(), &[3.0], &[0.1, 10.0], 30, 4);
    with_contact(t.path(), |_| {
        "{\"softness\": 100000.00000000001, \"restitution_grain_grain\": 0.058}".into()
    });
    let r = analyze(t.path(), &options).unwrap();
    assert!(
        r.summary_table().contains(
            "Softness κ = k_n d/(m Γ g) = 1e5 in every series, restitution 0.058 in every series: \
             the contacts scale with the weight, so these series differ only in their numerics"
        ),
        "{}",
        r.summary_table()
    );

    // A series that records no contact (unfinished, or older) is not
    // spoken for: the sentence says so, and counts it.
    for entry in fs::read_dir(t.path().join("series")).unwrap() {
        let path = entry.unwrap().path().join("summary.json");
        let mut v: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
        if v["gravity"].as_f64() == Some(10.0) {
            v.as_object_mut().unwrap().remove("contact");
            fs::write(&path, v.to_string()).unwrap();
        }
    }
    let r = analyze(t.path(), &options).unwrap();
    assert!(
        r.summary_table().contains(
            "Softness κ = k_n d/(m Γ g) = 1e5 in every series that records it, restitution 0.058 \
             (docs/gravity.md). 1 of the 2 series records no contact"
        ),
        "{}",
        r.summary_table()
    );
}

#[test]
fn the_claims_hold_where_the_generating_laws_make_them_and_fail_where_not() {
    // The synthetic study: ln <s> linear in Gamma^0.5 with a slope that
    // grows with D, <s0> = 2 exp(0.25 D^2), Q = 40 Gamma^0.5 (D - 1)^1.5,
    // geometric sizes; but E_k = 5000 Gamma (D - 1), so E_k is not
    // proportional to (D - 1)^3 and that claim must fail.
    use silo_analysis::claims::{claims, Verdict};
    let t = tempfile::tempdir().unwrap();
    common::write_sweep(
        t.path(),
        &[2.5, 3.0, 4.0],
        &[0.001, 0.01, 0.1, 1.0],
        600,
        23,
    );
    let r = analyze(t.path(), &AnalysisOptions::default()).unwrap();
    let all = claims(&r);
    let verdict = |start: &str| {
        let c = all.iter().find(|c| c.claim.starts_with(start)).unwrap();
        (c.verdict, c.value, c.error)
    };
    for holds in [
        "ln <s> is linear",
        "the slope of ln <s>",
        "a finite <s0>",
        "<s0> = p1",
        "Q ∝ Gamma^0.5",
        "Q ∝ (D - 1)^1.5",
        "E_k ∝ Gamma",
        "p_b grows with Gamma",
        "n(s) is exponential",
    ] {
        assert_eq!(verdict(holds).0, Verdict::Holds, "{holds}: {:?}", all);
    }
    let (v, value, err) = verdict("E_k ∝ (D - 1)^3");
    assert_eq!(v, Verdict::Fails);
    assert!(
        (value.unwrap() - 1.0).abs() < 3.0 * err.unwrap(),
        "{value:?} ± {err:?}"
    );
    let (_, p2, e2) = verdict("<s0> = p1");
    assert!(
        (p2.unwrap() - 0.25).abs() < 3.0 * e2.unwrap(),
        "{p2:?} ± {e2:?}"
    );
    // The tables: claims.csv, claims.json and claims.md.
    for f in ["claims.csv", "claims.json", "claims.md"] {
        assert!(r.files.iter().any(|x| x == f), "{f} in {:?}", r.files);
    }
    let md = fs::read_to_string(r.output_dir.join("claims.md")).unwrap();
    assert_eq!(
        md.lines().filter(|l| l.contains("| fails |")).count(),
        all.iter().filter(|c| c.verdict == Verdict::Fails).count()
    );
}
