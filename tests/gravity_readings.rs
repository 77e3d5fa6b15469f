//! The readings of the contact constants' units and the numerical channels
//! of gravity as keys (docs/gravity.md): each key moves what the physics
//! says it moves, and a key that were ignored or miswired fails here.

mod common;

use silo::config::Config;
use silo::engine::contact::{ContactLaw, Scaling, StepTime};
use silo::engine::{step, Params, Scratch, Walls, World};
use silo::series::protocol::{Event, Phase, Replica};
use std::process::Command;

/// A head-on collision of two grains at relative speed 1 under `law` at
/// `gravity` (acting on both alike, across the collision): the restitution,
/// and whether the grains came apart within `max_tau`.
fn head_on(law: &ContactLaw, gravity: f64, dt: f64, max_tau: f64) -> (f64, bool) {
    let p = Params::new(law, dt, gravity, 0.2);
    let walls = Walls {
        left: -1e3,
        right: 1e3,
    };
    let mut w = World::new(vec![], walls);
    w.add_grain([-0.505, 0.0], [0.5, 0.0]);
    w.add_grain([0.505, 0.0], [-0.5, 0.0]);
    let mut s = Scratch::default();
    let gap = |w: &World| (w.pos[1][0] - w.pos[0][0]) - 1.0;
    let mut touched = false;
    for _ in 0..(max_tau / dt) as u64 {
        step(&p, &mut w, &mut s, &mut ());
        if gap(&w) < 0.0 {
            touched = true;
        } else if touched {
            return (w.vel[1][0] - w.vel[0][0], true);
        }
    }
    assert!(touched, "the grains never met");
    (w.vel[1][0] - w.vel[0][0], false)
}

fn with(scaling: Scaling) -> ContactLaw {
    ContactLaw {
        scaling,
        ..ContactLaw::default()
    }
}

#[test]
fn each_reading_scales_its_own_constants() {
    let base = ContactLaw::default();
    for gravity in [0.25, 4.0] {
        let root = f64::sqrt(gravity);
        for (scaling, k, g) in [
            (Scaling::Reference, 1.0, 1.0),
            (Scaling::Weight, gravity, root),
            (Scaling::WeightStiffness, gravity, 1.0),
            (Scaling::WeightDamping, 1.0, root),
        ] {
            let law = with(scaling).at_gravity(gravity);
            assert_eq!(
                [law.kn, law.kt, law.gamma_n, law.gamma_t],
                [base.kn * k, base.kt * k, base.gamma_n * g, base.gamma_t * g],
                "{scaling:?} at Gamma = {gravity}"
            );
        }
    }
}

/// The restitution measured in the engine follows each reading: constant
/// when both or neither constant scales, rising with gravity when only the
/// stiffness does, falling when only the damping does.
#[test]
fn the_restitution_of_each_reading_follows_gravity_as_its_constants_say() {
    let measured = |scaling: Scaling, gravity: f64| {
        let law = with(scaling);
        let analytic = law
            .at_gravity(gravity)
            .head_on(0.5)
            .expect("under-damped")
            .0;
        let (e, apart) = head_on(&law, gravity, 1e-6, 1.0);
        assert!(apart, "{scaling:?} at Gamma = {gravity}: no rebound");
        assert!(
            (e - analytic).abs() < 0.01 * analytic + 1e-4,
            "{scaling:?} at Gamma = {gravity}: e = {e}, analytic {analytic}"
        );
        e
    };
    let (reference, weight) = (
        measured(Scaling::Reference, 2.0),
        measured(Scaling::Weight, 2.0),
    );
    assert!((reference - 0.058).abs() < 0.002 && (weight - 0.058).abs() < 0.002);
    // Only the stiffness: k = 2e5 at Gamma = 2 against 1e5 at 1.
    let (s1, s2) = (
        measured(Scaling::WeightStiffness, 1.0),
        measured(Scaling::WeightStiffness, 2.0),
    );
    assert!(s2 > 1.5 * s1, "stiffness only: e = {s1} at 1, {s2} at 2");
    // Only the damping: gamma = 300 sqrt(0.5) at Gamma = 0.5 against 300 at 1.
    let (d1, d05) = (
        measured(Scaling::WeightDamping, 1.0),
        measured(Scaling::WeightDamping, 0.5),
    );
    assert!(d05 > 1.5 * d1, "damping only: e = {d05} at 0.5, {d1} at 1");
}

/// Where only the stiffness scales, the contact is over-damped at low
/// gravity: the configuration runs with a warning, its step is bounded by
/// the relaxation time, and two grains that meet stay together unless the
/// normal force is clamped, when they part with a small restitution.
#[test]
fn an_over_damped_contact_runs_and_sticks_unless_the_normal_force_is_clamped() {
    let mut c = Config::default();
    c.contact.scaling = Scaling::WeightStiffness;
    c.protocol.gravity = 0.25;
    let warnings = c.validate().expect("an over-damped contact runs");
    assert!(
        warnings.iter().any(|w| w.contains("over-damped")),
        "{warnings:?}"
    );
    let law = c.contact_at_gravity();
    assert!(law.contact_time().is_none());
    // k = 2.5e4, gamma = 300: omega_0^2 = 5e4, beta = 300 for two grains.
    let lambda = 300.0 + (300.0f64 * 300.0 - 5e4).sqrt();
    assert_eq!(
        law.step_time(),
        StepTime::Relaxation(std::f64::consts::PI / lambda)
    );
    // The step is refused above t_r / 9.
    c.numerics.dt = Some(1.01 * std::f64::consts::PI / lambda / 9.0);
    let err = c.validate().unwrap_err().to_string();
    assert!(err.contains("unstable") && err.contains("t_r/9"), "{err}");

    let sticky = with(Scaling::WeightStiffness);
    let (v, apart) = head_on(&sticky, 0.25, 1e-5, 2.0);
    assert!(
        !apart && v.abs() < 1e-6,
        "unclamped: apart {apart}, v = {v}"
    );
    let clamped = ContactLaw {
        clamp_normal: true,
        ..sticky
    };
    let (e, apart) = head_on(&clamped, 0.25, 1e-5, 2.0);
    // Measured: e = 0.089 (docs/gravity.md).
    assert!(
        apart && e > 0.07 && e < 0.11,
        "clamped: apart {apart}, e = {e}"
    );
}

#[test]
fn where_only_the_damping_scales_the_contact_is_over_damped_at_high_gravity() {
    let law = with(Scaling::WeightDamping);
    assert!(law.at_gravity(2.0).contact_time().is_some());
    assert!(law.at_gravity(2.5).contact_time().is_none());
    let law = with(Scaling::WeightStiffness);
    assert!(law.at_gravity(0.5).contact_time().is_some());
    assert!(law.at_gravity(0.4).contact_time().is_none());
}

/// `numerics.steps_per_contact` fixes the step relative to the contact time
/// of the reading at every gravity, and is written out resolved.
#[test]
fn steps_per_contact_sets_the_step_from_the_contact_time_at_every_gravity() {
    let step = |scaling: Scaling, gravity: f64| {
        let mut c = Config::default();
        c.contact.scaling = scaling;
        c.protocol.gravity = gravity;
        c.numerics.steps_per_contact = Some(100.0);
        c.validate().unwrap();
        let r = c.resolved();
        assert_eq!(Config::from_toml(&r.to_toml()).unwrap(), r);
        r.validate().expect("the resolved configuration is valid");
        let replica = Replica::new(&c, 0, 1).unwrap();
        assert_eq!(replica.silo.params.dt, r.numerics.dt.unwrap());
        r.numerics.dt.unwrap()
    };
    let tc = ContactLaw::default().contact_time().unwrap();
    // Fixed constants: the same step at every gravity, unlike the schedule.
    assert_eq!(step(Scaling::Reference, 0.1), tc / 100.0);
    assert_eq!(step(Scaling::Reference, 10.0), tc / 100.0);
    // Both in units of the weight: t_c ~ Gamma^-0.5.
    let ratio = step(Scaling::Weight, 0.25) / step(Scaling::Weight, 4.0);
    assert!((ratio - 4.0).abs() < 1e-12, "{ratio}");
    // A step given beside it must be the one it gives.
    let mut c = Config::default();
    c.numerics.steps_per_contact = Some(100.0);
    c.numerics.dt = Some(1e-4);
    let err = c.validate().unwrap_err().to_string();
    assert!(err.contains("numerics.steps_per_contact"), "{err}");
    c.numerics.dt = None;
    c.numerics.dt_scale = 0.5;
    let err = c.validate().unwrap_err().to_string();
    assert!(
        err.contains("numerics.steps_per_contact")
            && err.contains("numerics.dt_scale both set the step"),
        "{err}"
    );
}

/// The clog and settle window as a time in units of `sqrt(d / (Gamma g))`:
/// the outlet opens after that many quiet steps, whatever the gravity.
#[test]
fn a_window_in_free_fall_times_lasts_the_same_at_every_gravity() {
    let quiet_steps_before_opening = |gravity: f64| {
        let mut c = Config::default();
        c.silo.width = 8.0;
        c.silo.grains = 60;
        c.protocol.gravity = gravity;
        c.protocol.clog_window_time = Some(0.3);
        c.validate().unwrap();
        let mut r = Replica::new(&c, 0, 1).unwrap();
        let mut longest = 0;
        // The fill settles in about 13 free-fall times `sqrt(d / (Gamma g))`.
        let limit = (50.0 / (gravity.sqrt() * c.dt())) as u64;
        for _ in 0..limit {
            if let Phase::Settling { quiet, .. } = r.state.phase {
                longest = longest.max(quiet);
            }
            if let Some(Event::Opened { .. }) = r.advance().unwrap() {
                return (longest + 1, c.window_steps(), c.dt());
            }
        }
        panic!("Gamma = {gravity}: the outlet did not open within {limit} steps")
    };
    for gravity in [0.25, 4.0] {
        let (quiet, window, dt) = quiet_steps_before_opening(gravity);
        assert_eq!(quiet, window, "Gamma = {gravity}");
        let free_fall_times = window as f64 * dt * gravity.sqrt();
        assert!(
            (free_fall_times - 0.3).abs() <= dt * gravity.sqrt(),
            "Gamma = {gravity}: {free_fall_times}"
        );
    }
    // The steps' window must then keep its default.
    let mut c = Config::default();
    c.protocol.clog_window_time = Some(0.3);
    c.protocol.clog_window = 5000;
    assert!(c
        .validate()
        .unwrap_err()
        .to_string()
        .contains("protocol.clog_window_time"));
}

/// `summary.json` and `config.toml` record the reading and the constants it
/// resolves to at the series' gravity.
#[test]
fn a_series_records_its_reading_and_resolved_constants() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        "avalanches = 1\n[silo]\nwidth = 8.0\ngrains = 60\n[contact]\nscaling = \"weight_damping\"\n\
         [protocol]\ngravity = 4.0\nclog_window = 3000\n",
    )
    .unwrap();
    let out = dir.path().join("run");
    let o = common::output_within(
        Command::new(env!("CARGO_BIN_EXE_silo"))
            .args(["run", "--quiet", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&out),
        common::WAIT,
        "a series under weight_damping",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let c = &summary["contact"];
    assert_eq!(c["scaling"], "weight_damping");
    assert_eq!(c["kn"], 1e5);
    assert_eq!(c["gamma_n"], 600.0);
    assert_eq!(c["over_damped"], true);
    assert!(c["restitution_grain_grain"].is_null());
    let text = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        text.contains("gamma_n = 6e2") && text.contains("over-damped"),
        "{text}"
    );
}

/// The constants of the softer grain (docs/gravity.md, the fifth reading):
/// `k / 9.81`, `gamma / sqrt(9.81)`, the same restitution.
fn softer(cfg: &mut Config, by: f64) {
    let c = &mut cfg.contact;
    (c.kn, c.kt) = (c.kn / by, c.kt / by);
    (c.gamma_n, c.gamma_t) = (c.gamma_n / by.sqrt(), c.gamma_t / by.sqrt());
}

#[test]
fn the_fill_overlap_estimate_bounds_the_deepest_overlap_of_a_real_fill() {
    // A small silo of grains three times softer than the default, at Gamma
    // = 10 (kappa = 3333): the estimate must hold from above, and not by far.
    let mut cfg = Config::default();
    cfg.silo.width = 10.0;
    cfg.silo.grains = 150;
    cfg.protocol.gravity = 10.0;
    softer(&mut cfg, 3.0);
    cfg.validate().unwrap();
    let estimate = cfg.fill_impact();
    let mut r = Replica::new(&cfg, 0, 1).unwrap();
    let mut deepest = 0.0f64;
    loop {
        let event = r.advance().unwrap();
        if let Some(o) = r.silo.deepest_overlap(&r.state.silo) {
            deepest = deepest.max(o.depth);
        }
        if let Some(Event::Opened { .. }) = event {
            break;
        }
    }
    assert!(
        deepest <= estimate.overlap && deepest >= 0.6 * estimate.overlap,
        "deepest {deepest} d, estimated {estimate:?}"
    );
}

#[test]
fn a_fill_too_soft_for_its_weight_is_warned_of_before_the_run() {
    let fill_warning = |cfg: &Config| {
        cfg.validate()
            .unwrap()
            .into_iter()
            .find(|w| w.contains("the fill drops"))
    };
    let mut cfg = Config::default();
    cfg.protocol.gravity = 10.0;
    // The source's softest grains (kappa = 1e4) overlap by 0.05 d: no warning.
    assert_eq!(fill_warning(&cfg), None, "{:?}", cfg.fill_impact());
    // The softer grain at Gamma = 10 (kappa = 1019) fails the state check in
    // the fill; at Gamma = 3 (kappa = 3398) it overlaps by 0.087 d.
    softer(&mut cfg, 9.81);
    for (gravity, kappa) in [(10.0, "1019"), (3.0, "3398")] {
        cfg.protocol.gravity = gravity;
        let w = fill_warning(&cfg).expect("warned");
        assert!(w.contains(kappa) && w.contains("silo.fill_packing"), "{w}");
    }
    // A denser start drops the grains less far: at 0.5 the estimate at
    // Gamma = 3 falls by a third, below the warning.
    cfg.silo.fill_packing = 0.5;
    assert_eq!(fill_warning(&cfg), None, "{:?}", cfg.fill_impact());
}

#[test]
fn the_reinjection_overlap_estimate_bounds_the_deepest_overlap_of_grains_falling_from_the_top() {
    // Grains reinjected from high above the pile (`"top"`, 60 d) at Gamma =
    // 10 (kappa = 1e4) land harder than the fill's (a drop of 23 d): the
    // deepest overlap of the flow is theirs, and the estimate must
    // hold it from above, and not by far (measured: 0.047 d in the first
    // avalanche, against 0.062 d estimated).
    let mut cfg = Config::default();
    cfg.silo.width = 10.0;
    cfg.silo.grains = 150;
    cfg.silo.reinjection = silo::silo::Reinjection::Top;
    cfg.silo.reinjection_height = 60.0;
    cfg.protocol.gravity = 10.0;
    cfg.validate().unwrap();
    let estimate = cfg.reinjection_impact().expect("grains fall from the top");
    assert!(
        estimate.overlap > cfg.fill_impact().overlap * 1.4,
        "{estimate:?}"
    );
    let mut r = Replica::new(&cfg, 0, 1).unwrap();
    // The deepest overlap from the opening to the end of the first avalanche.
    let (mut opened, mut deepest) = (false, 0.0f64);
    loop {
        let event = r.advance().unwrap();
        if opened {
            if let Some(o) = r.silo.deepest_overlap(&r.state.silo) {
                deepest = deepest.max(o.depth);
            }
        }
        match event {
            Some(Event::Opened { .. }) => opened = true,
            Some(Event::Avalanche(_)) => break,
            _ => {}
        }
    }
    assert!(
        deepest <= estimate.overlap && deepest >= 0.6 * estimate.overlap,
        "deepest {deepest} d, estimated {estimate:?}"
    );
}

#[test]
fn grains_reinjected_from_too_high_for_their_softness_are_warned_of_before_the_run() {
    let warning = |cfg: &Config| {
        cfg.validate()
            .unwrap()
            .into_iter()
            .find(|w| w.contains("silo.reinjection = \"top\""))
    };
    let mut cfg = Config::default();
    cfg.protocol.gravity = 10.0;
    cfg.silo.reinjection_height = 200.0;
    // The default reinjection releases grains a gap above the surface: the
    // height is not used, and nothing falls far.
    assert_eq!(cfg.reinjection_impact(), None);
    assert_eq!(warning(&cfg), None);
    cfg.silo.reinjection = silo::silo::Reinjection::Top;
    let w = warning(&cfg).expect("warned");
    assert!(
        w.contains("200 d") && w.contains("10000") && w.contains("silo.reinjection_height"),
        "{w}"
    );
    // From the default 20 d the source's softest grains stay shallow.
    cfg.silo.reinjection_height = 20.0;
    assert_eq!(warning(&cfg), None, "{:?}", cfg.reinjection_impact());
}
