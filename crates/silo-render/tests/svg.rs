//! SVG snapshots: well-formed XML, one circle per grain, arch marked,
//! geometry consistent with the PNG layout.

mod common;

use common::*;
use silo_render::*;

fn class_has(node: &roxmltree::Node, word: &str) -> bool {
    node.attribute("class")
        .map(|c| c.split_whitespace().any(|w| w == word))
        .unwrap_or(false)
}

#[test]
fn one_circle_per_grain_and_arch_marked() {
    let f = synthetic_silo(3.0, 1.0, true, 5);
    assert!(f.arch.len() >= 3 && f.grains.len() > 500);
    let opts = RenderOptions::sized(700, 1000);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.svg");
    render_svg(std::slice::from_ref(&f), &opts, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.attribute("width"), Some("700"));
    assert_eq!(root.attribute("height"), Some("1000"));

    let circles: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("circle"))
        .collect();
    assert_eq!(circles.len(), f.grains.len() + f.fixed.len());
    let mobile = circles.iter().filter(|n| class_has(n, "mobile")).count();
    let fixed = circles.iter().filter(|n| class_has(n, "fixed")).count();
    assert_eq!((mobile, fixed), (f.grains.len(), f.fixed.len()));
    let mut arch: Vec<usize> = circles
        .iter()
        .filter(|n| class_has(n, "arch"))
        .map(|n| n.attribute("data-index").unwrap().parse().unwrap())
        .collect();
    arch.sort();
    let mut expected = f.arch.clone();
    expected.sort();
    assert_eq!(arch, expected);
    let rings = doc
        .descendants()
        .filter(|n| n.has_tag_name("path") && class_has(n, "arch-ring"))
        .count();
    assert_eq!(rings, f.arch.len());

    // Geometry: the same layout as the PNG, true radii.
    let p = layout(std::slice::from_ref(&f), &opts).unwrap().panels[0];
    for n in circles.iter().filter(|n| class_has(n, "mobile")) {
        let i: usize = n.attribute("data-index").unwrap().parse().unwrap();
        let num = |a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
        let c = p.to_pixel(f.grains[i].pos);
        assert!((num("cx") - c[0] as f64).abs() < 0.01);
        assert!((num("cy") - c[1] as f64).abs() < 0.01);
        assert!((num("r") - 0.5 * p.scale).abs() < 0.001);
    }
    // Caption with D, Gamma, t, and the colour bar's label.
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .collect();
    assert!(texts
        .iter()
        .any(|t| t.contains("D = 3") && t.contains("Γ = 1") && t.contains("τ")));
    assert!(texts.iter().any(|t| t.contains("√(Γgd)")));
    assert!(texts.iter().any(|t| t.contains("mm/s")));
}

#[test]
fn side_by_side_svg_and_escaping() {
    let a = synthetic_silo(2.5, 0.01, true, 1);
    let b = synthetic_silo(4.5, 10.0, false, 2);
    let opts = RenderOptions {
        title: Some("D = 2.5 & 4.5 <clogged>".into()),
        speed_unit: SpeedUnit::Absolute,
        ..RenderOptions::sized(1000, 800)
    };
    let svg = svg_string(&[a.clone(), b.clone()], &opts).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed XML");
    let n = doc
        .descendants()
        .filter(|n| n.has_tag_name("circle"))
        .count();
    assert_eq!(
        n,
        a.grains.len() + a.fixed.len() + b.grains.len() + b.fixed.len()
    );
    assert!(doc
        .descendants()
        .any(|n| n.has_tag_name("text") && n.text() == Some("D = 2.5 & 4.5 <clogged>")));
    // Two clipped panels.
    let panels = doc
        .descendants()
        .filter(|n| n.has_tag_name("g") && class_has(n, "panel"))
        .count();
    assert_eq!(panels, 2);
    // Absolute speeds: d/tau label, and mm/s exists for any gravity.
    assert!(svg.contains("(d/τ)") && svg.contains("mm/s"));
}
