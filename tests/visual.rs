//! Pictures and ParaView files made from the simulator's own state.

mod common;

use silo::config::Config;
use silo::pictures as visual;
use silo::series::outputs::Output;
use silo::series::protocol::Replica;
use silo::series::{self, RunOptions};

fn tiny(outlet: f64) -> Config {
    Config {
        avalanches: 2,
        ..common::small_silo(outlet, 60)
    }
}

/// Numbers of the `DataArray` called `name` in a VTK XML file.
fn array(doc: &roxmltree::Document, name: &str) -> Vec<f64> {
    let node = doc
        .descendants()
        .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
        .unwrap_or_else(|| panic!("no array {name}"));
    node.text()
        .unwrap_or("")
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn vtk_frames_hold_the_simulation_positions_exactly() {
    let cfg = tiny(2.5);
    let dir = tempfile::tempdir().unwrap();
    let mut r = Replica::new(&cfg, 0, 1).unwrap();
    let mut out = visual::VtkFrames::new(dir.path(), 0, 20_000).unwrap();
    for _ in 0..80_000 {
        r.advance().unwrap();
        if r.state.silo.world.steps.is_multiple_of(20_000) {
            out.write(&r, None).unwrap();
        }
    }
    let pvd = std::fs::read_to_string(dir.path().join("vtk/replica-000.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&pvd).unwrap();
    let files: Vec<&str> = doc
        .descendants()
        .filter_map(|n| n.attribute("file"))
        .collect();
    assert_eq!(
        files.len(),
        4,
        "frames at steps 20 000, 40 000, 60 000, 80 000"
    );
    let last = std::fs::read_to_string(dir.path().join("vtk").join(files[3])).unwrap();
    let doc = roxmltree::Document::parse(&last).unwrap();
    let points = array(&doc, "Points");
    let fixed = array(&doc, "fixed");
    let n = r.state.silo.world.len();
    let nf = r.state.silo.world.fixed.len();
    assert_eq!(points.len(), 3 * (n + nf));
    assert_eq!(fixed.iter().filter(|&&f| f == 1.0).count(), nf);
    for (k, p) in r.state.silo.world.pos.iter().enumerate() {
        assert_eq!(
            [points[3 * k], points[3 * k + 1], points[3 * k + 2]],
            [p[0], p[1], 0.0]
        );
    }
    let vel = array(&doc, "velocity");
    assert_eq!(vel[0], r.state.silo.world.vel[0][0]);
    assert_eq!(array(&doc, "radius").len(), n + nf);
    assert!(
        array(&doc, "contacts").iter().any(|&c| c > 0.0),
        "a pile has contacts"
    );
}

#[test]
fn a_run_with_snapshots_writes_one_picture_per_clog_with_its_arch() {
    let cfg = tiny(2.5);
    let dir = tempfile::tempdir().unwrap();
    let snapshots = visual::ClogSnapshots::maker();
    let result = series::run_series_with(
        &cfg,
        dir.path(),
        &RunOptions::quiet(1),
        &|| {},
        &[&*snapshots],
    )
    .unwrap();
    let shots: Vec<_> = std::fs::read_dir(dir.path().join("snapshots/replica-000"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    let clogs = result.records.len();
    assert_eq!(shots.iter().filter(|f| f.ends_with(".png")).count(), clogs);
    assert_eq!(shots.iter().filter(|f| f.ends_with(".svg")).count(), clogs);
    let svg =
        std::fs::read_to_string(dir.path().join("snapshots/replica-000/clog-0000.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let arch = doc
        .descendants()
        .filter(|n| {
            n.attribute("class").is_some_and(|c| c.contains("arch")) && n.has_tag_name("circle")
        })
        .count();
    assert_eq!(
        arch as u32, result.records[0].arch_grains,
        "the arch of the clog is highlighted"
    );
}

#[test]
fn a_movie_of_two_silos_has_one_frame_per_clock_tick() {
    let cfgs = [tiny(3.0), {
        let mut c = tiny(3.0);
        c.protocol.gravity = 4.0;
        c
    }];
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("m.gif");
    let opts =
        silo_render::MovieOptions::gif(&gif, silo_render::RenderOptions::sized(320, 240), 10.0);
    let frames = visual::movie(&cfgs, 0.5, 0.1, opts, false).unwrap();
    assert_eq!(frames, 6);
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
}
