//! ParaView files: `.vtp` and `.pvd` are well-formed, complete, and read
//! back exactly.

mod common;

use common::*;
use silo_render::*;

fn array<'a>(doc: &'a roxmltree::Document, name: &str) -> roxmltree::Node<'a, 'a> {
    doc.descendants()
        .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
        .unwrap_or_else(|| panic!("no array {name}"))
}

fn values(doc: &roxmltree::Document, name: &str) -> Vec<f64> {
    array(doc, name)
        .text()
        .unwrap_or("")
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn vtp_reads_back_exactly() {
    let mut f = synthetic_silo(3.5, 0.3, false, 9);
    // Awkward numbers: tiny, huge, negative zero, many digits.
    f.grains[0].vel = [1e-300, -0.1 + 0.2];
    f.grains[1].pos = [std::f64::consts::PI, -0.0];
    f.grains[2].omega = -12345.678901234567;
    f.arch = vec![3, 4];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.vtp");
    write_vtp(&f, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.attribute("type"), Some("PolyData"));
    let (nm, nf) = (f.grains.len(), f.fixed.len());
    let n = nm + nf;
    let piece = doc.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
    assert_eq!(
        piece.attribute("NumberOfPoints"),
        Some(n.to_string().as_str())
    );
    assert_eq!(
        piece.attribute("NumberOfVerts"),
        Some(n.to_string().as_str())
    );

    let point_arrays: Vec<&str> = doc
        .descendants()
        .find(|n| n.has_tag_name("PointData"))
        .unwrap()
        .children()
        .filter(|c| c.has_tag_name("DataArray"))
        .map(|c| c.attribute("Name").unwrap())
        .collect();
    for name in [
        "radius",
        "velocity",
        "angular_velocity",
        "speed",
        "contacts",
        "fixed",
        "arch",
        "id",
    ] {
        assert!(point_arrays.contains(&name), "{name} missing");
    }
    assert_eq!(array(&doc, "contacts").attribute("type"), Some("Int32"));
    assert_eq!(array(&doc, "fixed").attribute("type"), Some("UInt8"));
    assert_eq!(
        array(&doc, "velocity").attribute("NumberOfComponents"),
        Some("3")
    );

    let pts = values(&doc, "Points");
    let vel = values(&doc, "velocity");
    assert_eq!((pts.len(), vel.len()), (3 * n, 3 * n));
    for (i, g) in f.grains.iter().enumerate() {
        assert_eq!(pts[3 * i].to_bits(), g.pos[0].to_bits(), "x of {i}");
        assert_eq!(pts[3 * i + 1].to_bits(), g.pos[1].to_bits(), "y of {i}");
        assert_eq!(pts[3 * i + 2], 0.0);
        assert_eq!(vel[3 * i].to_bits(), g.vel[0].to_bits(), "vx of {i}");
        assert_eq!(vel[3 * i + 1].to_bits(), g.vel[1].to_bits(), "vy of {i}");
    }
    for (k, p) in f.fixed.iter().enumerate() {
        let i = nm + k;
        assert_eq!([pts[3 * i], pts[3 * i + 1]], *p);
        assert_eq!(&vel[3 * i..3 * i + 3], &[0.0, 0.0, 0.0]);
    }
    let omega = values(&doc, "angular_velocity");
    assert_eq!(omega[2], -12345.678901234567);
    let speed = values(&doc, "speed");
    assert_eq!(speed[5], f.grains[5].speed());
    let radius = values(&doc, "radius");
    assert!(radius.iter().all(|&r| r == 0.5));
    let fixed = values(&doc, "fixed");
    assert!(fixed[..nm].iter().all(|&v| v == 0.0) && fixed[nm..].iter().all(|&v| v == 1.0));
    let arch = values(&doc, "arch");
    assert_eq!(arch.iter().filter(|&&v| v == 1.0).count(), 2);
    assert_eq!((arch[3], arch[4]), (1.0, 1.0));
    let contacts = values(&doc, "contacts");
    assert_eq!(contacts[7], f.grains[7].contacts as f64);
    // One vertex per point.
    let conn = values(&doc, "connectivity");
    let offs = values(&doc, "offsets");
    assert_eq!(conn, (0..n).map(|i| i as f64).collect::<Vec<_>>());
    assert_eq!(offs, (1..=n).map(|i| i as f64).collect::<Vec<_>>());
    assert_eq!(values(&doc, "TimeValue"), vec![f.time_tau]);
    assert_eq!(values(&doc, "outlet"), vec![3.5]);
}

#[test]
fn pvd_is_valid_after_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let pvd_path = dir.path().join("run").join("silo.pvd");
    let mut pvd = PvdWriter::new(&pvd_path).unwrap();
    let parse_entries = || {
        let text = std::fs::read_to_string(&pvd_path).unwrap();
        let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
        assert_eq!(doc.root_element().attribute("type"), Some("Collection"));
        doc.descendants()
            .filter(|n| n.has_tag_name("DataSet"))
            .map(|n| {
                (
                    n.attribute("timestep").unwrap().parse::<f64>().unwrap(),
                    n.attribute("file").unwrap().to_string(),
                )
            })
            .collect::<Vec<_>>()
    };
    assert!(parse_entries().is_empty());
    let times = [0.0, 0.1 + 0.2, 12.5];
    for (k, &t) in times.iter().enumerate() {
        let mut f = synthetic_silo(3.0, 1.0, false, k as u64);
        f.time_tau = t;
        let file = pvd.write_frame(&f).unwrap();
        assert!(file.exists());
        let entries = parse_entries();
        assert_eq!(entries.len(), k + 1);
        assert_eq!(entries[k].0, t);
        // Relative to the collection's folder, and that file is the frame.
        let rel = dir.path().join("run").join(&entries[k].1);
        assert_eq!(rel, file);
        let text = std::fs::read_to_string(&rel).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert_eq!(values(&doc, "TimeValue"), vec![t]);
    }
    assert_eq!(pvd.entries().len(), 3);
    // Files written elsewhere are referenced as given.
    let other = dir.path().join("elsewhere.vtp");
    write_vtp(&synthetic_silo(3.0, 1.0, false, 0), &other).unwrap();
    pvd.add(20.0, &other).unwrap();
    assert_eq!(parse_entries()[3].1, other.to_string_lossy());
}
