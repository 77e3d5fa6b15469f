//! The contact law against analytic two-body physics (docs/model.md §2).

use silo::engine::contact::{spring_energy, ContactLaw, INERTIA};
use silo::engine::{step, Params, Scratch, Walls, World};

fn open_space() -> Walls {
    Walls {
        left: -1e3,
        right: 1e3,
    }
}

/// Head-on collision at speed `v` (relative), returns (restitution, contact time).
fn head_on(fixed_target: bool, dt: f64) -> (f64, f64) {
    let (e, tc, _) = head_on_with(&ContactLaw::default(), fixed_target, dt);
    (e, tc)
}

/// Head-on collision of `law` at relative speed 1: (restitution, contact
/// time, deepest overlap).
fn head_on_with(law: &ContactLaw, fixed_target: bool, dt: f64) -> (f64, f64, f64) {
    let p = Params::new(law, dt, 0.0, 0.2);
    let v = 1.0;
    let mut w = if fixed_target {
        let mut w = World::new(vec![[0.0, 0.0]], open_space());
        w.add_grain([-1.0 - 0.01, 0.0], [v, 0.0]);
        w
    } else {
        let mut w = World::new(vec![], open_space());
        w.add_grain([-0.505, 0.0], [0.5 * v, 0.0]);
        w.add_grain([0.505, 0.0], [-0.5 * v, 0.0]);
        w
    };
    let mut s = Scratch::default();
    let gap = |w: &World| {
        let other = if fixed_target { [0.0, 0.0] } else { w.pos[1] };
        ((w.pos[0][0] - other[0]).powi(2) + (w.pos[0][1] - other[1]).powi(2)).sqrt() - 1.0
    };
    let rel = |w: &World| {
        if fixed_target {
            w.vel[0][0]
        } else {
            w.vel[0][0] - w.vel[1][0]
        }
    };
    let mut in_contact_steps = 0u64;
    let mut touched = false;
    let mut deepest = 0.0f64;
    for _ in 0..1_000_000 {
        step(&p, &mut w, &mut s, &mut ());
        deepest = deepest.max(-gap(&w));
        if gap(&w) < 0.0 {
            touched = true;
            in_contact_steps += 1;
        } else if touched {
            break;
        }
    }
    assert!(touched);
    (-rel(&w) / v, in_contact_steps as f64 * dt, deepest)
}

#[test]
fn impacts_overlap_as_deep_as_the_damped_oscillator_says() {
    // Undamped, under-damped (the default and a light damping), critically
    // damped for two grains (m_r = 1/2) and over-damped, against a grain
    // and against a fixed one.
    let critical = (2.0f64 * 1e5).sqrt();
    for gamma_n in [0.0, 300.0, 30.0, critical, 3000.0] {
        let law = ContactLaw {
            gamma_n,
            ..ContactLaw::default()
        };
        for (fixed, m_r) in [(false, 0.5), (true, 1.0)] {
            let (_, _, deepest) = head_on_with(&law, fixed, 1e-6);
            let analytic = law.impact_overlap(m_r, 1.0);
            assert!(
                (deepest - analytic).abs() / analytic < 2e-3,
                "gamma_n = {gamma_n}, fixed target {fixed}: {deepest} against {analytic}"
            );
        }
    }
    // Undamped, v sqrt(m_r / k): the damping only ever makes it shallower.
    let law = ContactLaw::default();
    let undamped = (0.5f64 / law.kn).sqrt();
    assert!(law.impact_overlap(0.5, 1.0) / undamped < 0.5);
}

#[test]
fn head_on_grain_grain_matches_analytic_restitution_and_contact_time() {
    let (e0, tc0) = ContactLaw::default().head_on(0.5).unwrap();
    let (e, tc) = head_on(false, 1e-6);
    assert!((e - e0).abs() / e0 < 0.01, "e = {e}, analytic {e0}");
    assert!((tc - tc0).abs() / tc0 < 0.01, "t_c = {tc}, analytic {tc0}");
    assert!((e0 - 0.058).abs() < 5e-4 && (tc0 - 9.47e-3).abs() < 1e-5);
}

#[test]
fn head_on_grain_fixed_matches_analytic_restitution_and_contact_time() {
    let (e0, tc0) = ContactLaw::default().head_on(1.0).unwrap();
    let (e, tc) = head_on(true, 1e-6);
    assert!((e - e0).abs() / e0 < 0.01, "e = {e}, analytic {e0}");
    assert!((tc - tc0).abs() / tc0 < 0.01, "t_c = {tc}, analytic {tc0}");
    assert!((e0 - 0.184).abs() < 5e-4 && (tc0 - 1.13e-2).abs() < 1e-4);
}

#[test]
fn restitution_at_1e5_dt_is_within_one_percent() {
    // A step of 1e-5 already resolves the collision to this bound.
    let (e0, tc0) = ContactLaw::default().head_on(0.5).unwrap();
    let (e, tc) = head_on(false, 1e-5);
    assert!((e - e0).abs() / e0 < 0.01, "e = {e}, analytic {e0}");
    assert!((tc - tc0).abs() / tc0 < 0.01, "t_c = {tc}, analytic {tc0}");
}

#[test]
fn friction_sticks_below_the_coulomb_limit_and_slides_above_it() {
    // Quasi-static loading of one contact at a fixed overlap: the tangential
    // displacement grows steadily; the spring follows it while it sticks and
    // stays on the limit once it slides.
    let law = ContactLaw::default().grain_fixed();
    let xi = 1e-3;
    let fnorm = law.kn * xi;
    let (dt, vt) = (1e-4, 1e-2); // dashpot force 200 * 1e-2: 4 % of the limit
    let mut zeta = 0.0;
    let mut stuck_until = None;
    for k in 1..=4000 {
        let f = law.force(xi, 0.0, vt, &mut zeta, dt);
        let imposed = k as f64 * vt * dt;
        assert!(f.tangential.abs() <= law.mu * f.normal.abs() * (1.0 + 1e-12));
        let trial = law.kt * imposed + law.gt * vt;
        if trial < law.mu * fnorm {
            assert!(
                (zeta - imposed).abs() < 1e-9 * imposed,
                "sticks: the spring follows the displacement"
            );
            assert!(f.tangential.abs() < law.mu * fnorm);
        } else {
            stuck_until.get_or_insert(k);
            assert!(
                (f.tangential.abs() - law.mu * fnorm).abs() < 1e-9,
                "slides on the limit"
            );
            if law.kt * imposed > law.mu * fnorm {
                assert!(
                    (law.kt * zeta.abs() - law.mu * fnorm).abs() < 1e-9,
                    "the spring alone carries it"
                );
            } else {
                // The dashpot's share took the pair over the limit: the spring
                // keeps its elongation and is not stretched to the limit.
                assert!((zeta - imposed).abs() < 1e-9 * imposed);
            }
        }
    }
    assert!(stuck_until.is_some(), "the load went past the limit");
}

#[test]
fn a_grain_pressed_on_a_fixed_grain_and_pushed_sideways_sticks_or_slides() {
    // Grain on top of a fixed grain, pressed by gravity, its surface given a
    // tangential velocity by a spin: small spins stick (the spring stops the
    // spin), large ones slide at |F_t| = mu F_n.
    let law = ContactLaw::default();
    for (omega0, should_slide) in [(1e-3, false), (50.0, true)] {
        let p = Params::new(&law, 1e-5, 1.0, 0.2);
        let mut w = World::new(vec![[0.0, 0.0]], open_space());
        let rest = 1.0 - 1.0 / law.kn; // static overlap under its own weight
        w.add_grain([0.0, rest], [0.0, 0.0]);
        w.omega[0] = omega0;
        let mut s = Scratch::default();
        let mut slid = false;
        for _ in 0..2000 {
            step(&p, &mut w, &mut s, &mut ());
            let pair = w.neighbours.anchored[0];
            let xi = 1.0 - w.pos[0][1];
            let fnorm = law.kn * xi - law.gamma_n * w.vel[0][1];
            // Torque -R F_t: |F_t| from the spring or the limit.
            let ft = w.torque[0] / -0.5;
            assert!(
                ft.abs() <= law.mu * fnorm.abs() * (1.0 + 1e-9) + 1e-12,
                "|F_t| = {ft} > mu F_n"
            );
            if (ft.abs() - law.mu * fnorm.abs()).abs() < 1e-9 * fnorm.abs() && pair.zeta != 0.0 {
                slid = true;
            }
        }
        assert_eq!(slid, should_slide, "omega0 = {omega0}");
    }
}

/// Translational + rotational kinetic energy plus every spring's energy.
fn total_energy(w: &World, law: &ContactLaw) -> f64 {
    let gg = law.grain_grain();
    let gf = law.grain_fixed();
    let mut e = w.kinetic_energy() + w.rotational_energy();
    for p in &w.neighbours.pairs {
        let (a, b) = (w.pos[p.i as usize], w.pos[p.j as usize]);
        let xi = 1.0 - ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        e += spring_energy(&gg, xi, p.zeta);
    }
    for p in &w.neighbours.anchored {
        let (a, b) = (w.pos[p.i as usize], w.fixed[p.j as usize]);
        let xi = 1.0 - ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        e += spring_energy(&gf, xi, p.zeta);
    }
    e
}

/// Collide grain 0 (moving at `v`, spinning at `omega`) into grain 1 (free
/// or fixed) with impact parameter `b`; returns the world after contact, and
/// checks along the way that the total energy never grows.
fn oblique(fixed: bool, b: f64, v: [f64; 2], omega: f64) -> (World, World) {
    let law = ContactLaw::default();
    let p = Params::new(&law, 1e-5, 0.0, 0.2);
    let mut w = if fixed {
        World::new(vec![[0.0, 0.0]], open_space())
    } else {
        World::new(vec![], open_space())
    };
    w.add_grain([-1.02, b], v);
    w.omega[0] = omega;
    if !fixed {
        w.add_grain([0.0, 0.0], [0.0, 0.0]);
        w.omega[1] = -0.3 * omega;
    }
    let start = w.clone();
    let mut s = Scratch::default();
    let e0 = total_energy(&w, &law);
    let mut prev = e0;
    for k in 0..20_000 {
        step(&p, &mut w, &mut s, &mut ());
        let e = total_energy(&w, &law);
        assert!(
            e <= prev * (1.0 + 1e-9) + 1e-15,
            "energy grew at step {k}: {prev} -> {e} (b = {b}, fixed = {fixed}, v = {v:?}, omega = {omega})"
        );
        prev = e;
    }
    assert!(prev <= e0);
    (start, w)
}

fn momentum(w: &World) -> ([f64; 2], f64) {
    let mut p = [0.0; 2];
    let mut l = 0.0;
    for k in 0..w.len() {
        p[0] += w.vel[k][0];
        p[1] += w.vel[k][1];
        l += w.pos[k][0] * w.vel[k][1] - w.pos[k][1] * w.vel[k][0] + INERTIA * w.omega[k];
    }
    (p, l)
}

#[test]
fn free_collisions_conserve_momentum_and_never_gain_energy() {
    for b in [0.0, 0.3, 0.7, 0.95, 0.995] {
        for omega in [0.0, 4.0, -20.0] {
            let (start, end) = oblique(false, b, [1.0, 0.0], omega);
            let (p0, l0) = momentum(&start);
            let (p1, l1) = momentum(&end);
            assert!((p0[0] - p1[0]).abs() < 1e-12 && (p0[1] - p1[1]).abs() < 1e-12);
            // The torque acts at radius d/2 while the centres are d - xi apart:
            // angular momentum is conserved up to the overlap's share (xi ~ 1e-3).
            let scale = l0.abs().max(1.0);
            assert!(
                (l0 - l1).abs() < 2e-3 * scale,
                "b = {b}, omega = {omega}: L {l0} -> {l1}"
            );
        }
    }
}

#[test]
fn grazing_impacts_on_fixed_grains_never_gain_energy() {
    for b in [0.0, 0.5, 0.9, 0.98, 0.999] {
        for (v, omega) in [([1.0, 0.0], 0.0), ([3.0, -0.2], 10.0), ([0.2, 0.0], -30.0)] {
            let (start, end) = oblique(true, b, v, omega);
            let k0 = start.kinetic_energy() + start.rotational_energy();
            let k1 = end.kinetic_energy() + end.rotational_energy();
            assert!(k1 <= k0, "kinetic energy grew: {k0} -> {k1}");
        }
    }
}

/// The two-grain collision at the study's steps: the schedule's (1e-3,
/// 1e-4, 1e-4/3, 1e-4/6) and `t_c / N` for N = 20, 40 (docs/model.md,
/// "The study's numerics"). Print the table with `cargo test --test
/// contact_physics restitution_and_contact_time_by_steps -- --nocapture`.
#[test]
fn restitution_and_contact_time_by_steps_per_contact() {
    let law = ContactLaw::default();
    let (e0, tc0) = law.head_on(0.5).unwrap();
    let steps = [
        ("schedule, Gamma <= 0.002", 1e-3),
        ("t_c / 20", tc0 / 20.0),
        ("t_c / 40", tc0 / 40.0),
        ("schedule, Gamma < 2", 1e-4),
        ("schedule, Gamma < 4.5", 1e-4 / 3.0),
        ("schedule, Gamma >= 4.5", 1e-4 / 6.0),
    ];
    println!("| step | dt (tau) | t_c / dt | restitution (exact {e0:.4}) | contact time (exact {tc0:.4e}) |");
    println!("|---|---|---|---|---|");
    let mut errors = vec![];
    for (name, dt) in steps {
        let (e, tc) = head_on(false, dt);
        println!(
            "| {name} | {dt:.3e} | {:.1} | {e:.4} ({:+.1} %) | {tc:.4e} ({:+.1} %) |",
            tc0 / dt,
            100.0 * (e / e0 - 1.0),
            100.0 * (tc / tc0 - 1.0)
        );
        errors.push((dt, (e / e0 - 1.0).abs(), (tc / tc0 - 1.0).abs()));
    }
    // A finer step resolves the collision better (up to 2 %: where the
    // last step of contact falls makes the measured value wander). The
    // restitution is within 10 % of the exact one at t_c / 40, within 6 %
    // at the schedule's 1e-4.
    errors.sort_by(|a, b| b.0.total_cmp(&a.0));
    for w in errors.windows(2) {
        assert!(w[1].1 <= w[0].1 + 0.02, "{errors:?}");
    }
    let at = |dt: f64| errors.iter().find(|x| (x.0 - dt).abs() < 1e-12).unwrap();
    assert!(at(tc0 / 40.0).1 < 0.10, "{errors:?}");
    assert!(at(1e-4).1 < 0.06, "{errors:?}");
}
