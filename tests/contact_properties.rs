//! Property tests of the contact law over random collisions: grain–grain,
//! grain–base and grain–wall (smooth and frictional), head-on to grazing,
//! with spins, under every reading of the contact constants
//! (`contact.scaling`) at a random gravity.

mod common;

use proptest::prelude::*;
use silo::engine::contact::{spring_energy, ContactLaw, Scaling};
use silo::engine::{step, Params, Scratch, Walls, World};

fn open_space() -> Walls {
    Walls {
        left: -1e3,
        right: 1e3,
    }
}

/// Every value of `contact.scaling`, as serde names them (so a reading
/// added later is tested too); [`Scaling::ALL`] must list the same.
fn scalings() -> Vec<Scaling> {
    let every: Vec<Scaling> = common::every_variant::<Scaling>()
        .into_iter()
        .map(|(_, s)| s)
        .collect();
    assert_eq!(every, Scaling::ALL, "Scaling::ALL against serde's names");
    every
}

/// Kinetic energy plus the energy stored in every contact spring (a wall's
/// tangential spring included).
fn energy(w: &World, p: &Params) -> f64 {
    let (gg, gf) = (&p.grain_grain, &p.grain_fixed);
    let wall = p.rough_walls.as_ref().unwrap_or(gf);
    let xi =
        |a: [f64; 2], b: [f64; 2]| 1.0 - ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let mut e = w.kinetic_energy() + w.rotational_energy();
    for q in &w.neighbours.pairs {
        e += spring_energy(gg, xi(w.pos[q.i as usize], w.pos[q.j as usize]), q.zeta);
    }
    for q in &w.neighbours.anchored {
        e += spring_energy(gf, xi(w.pos[q.i as usize], w.fixed[q.j as usize]), q.zeta);
    }
    for (x, zeta) in w.pos.iter().zip(&w.wall_zeta) {
        let d = (w.walls.left + 0.5 - x[0])
            .max(x[0] - (w.walls.right - 0.5))
            .max(0.0);
        e += spring_energy(wall, d, *zeta);
    }
    e
}

/// The constants of `scaling` in force at `gravity`, walls of friction
/// `mu_w`; the collisions themselves are free (no gravity pulls the grains).
fn params(scaling: Scaling, gravity: f64, mu_w: f64) -> Params {
    let law = ContactLaw {
        scaling,
        ..ContactLaw::default()
    };
    let mut p = Params::new(&law, 1e-5, gravity, 0.2).with_wall_friction(mu_w);
    p.gravity = 0.0;
    p
}

#[derive(Debug, Clone, Copy)]
enum Target {
    Grain,
    Base,
    Wall,
}

/// A grain at speed `speed` heading at angle `angle` to the line of centres,
/// with impact parameter `b` and spin `omega`, against `target`, under `p`.
fn collide(p: &Params, target: Target, b: f64, speed: f64, omega: f64, omega_j: f64) -> Vec<World> {
    let mut w = match target {
        Target::Grain => World::new(vec![], open_space()),
        Target::Base => World::new(vec![[0.0, 0.0]], open_space()),
        // A wall at x = 0 approached obliquely.
        Target::Wall => World::new(
            vec![],
            Walls {
                left: 0.0,
                right: 1e3,
            },
        ),
    };
    match target {
        Target::Wall => {
            w.add_grain([0.52, 0.0], [-speed * (1.0 - b * b).sqrt(), speed * b]);
        }
        _ => {
            w.add_grain([-1.02, b], [speed, 0.0]);
        }
    }
    w.omega[0] = omega;
    if let Target::Grain = target {
        w.add_grain([0.0, 0.0], [0.0, 0.0]);
        w.omega[1] = omega_j;
    }
    let mut s = Scratch::default();
    let mut states = vec![w.clone()];
    for _ in 0..8000 {
        step(p, &mut w, &mut s, &mut ());
        states.push(w.clone());
    }
    states
}

fn target() -> impl Strategy<Value = Target> {
    prop_oneof![Just(Target::Grain), Just(Target::Base), Just(Target::Wall)]
}

/// Gravity `Gamma` from 0.1 to 10, uniform in its logarithm.
fn gravity() -> impl Strategy<Value = f64> {
    (-1.0f64..1.0).prop_map(|e| 10f64.powf(e))
}

/// The laws a collision is run under: every reading of the constants at
/// `gravity`, and for a wall both smooth and of friction `mu_w`.
fn laws(target: Target, gravity: f64, mu_w: f64) -> Vec<(String, Params)> {
    let walls: &[f64] = match target {
        Target::Wall => &[0.0, mu_w],
        _ => &[0.0],
    };
    let mut out = vec![];
    for s in scalings() {
        for &mu in walls {
            out.push((
                format!("{s:?}, Gamma = {gravity}, mu_w = {mu}"),
                params(s, gravity, mu),
            ));
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    /// The dashpots never add energy: kinetic plus spring energy never grows,
    /// grazing impacts included.
    #[test]
    fn a_collision_never_gains_energy(
        t in target(), b in 0.0f64..0.999, speed in 0.05f64..5.0, omega in -40.0f64..40.0, omega_j in -10.0f64..10.0,
        g in gravity(), mu_w in 0.05f64..1.0,
    ) {
        for (law, p) in laws(t, g, mu_w) {
            let states = collide(&p, t, b, speed, omega, omega_j);
            let mut prev = energy(&states[0], &p);
            for (k, w) in states.iter().enumerate().skip(1) {
                let e = energy(w, &p);
                prop_assert!(e <= prev * (1.0 + 1e-9) + 1e-15, "{t:?} ({law}): energy grew at step {k}: {prev} -> {e}");
                prev = e;
            }
        }
    }

    /// In a free collision of two grains the forces are equal and opposite at
    /// every step, so the total momentum does not change.
    #[test]
    fn a_free_collision_conserves_momentum(
        b in 0.0f64..0.999, speed in 0.05f64..5.0, omega in -40.0f64..40.0, omega_j in -10.0f64..10.0,
        g in gravity(),
    ) {
        for (law, p) in laws(Target::Grain, g, 0.0) {
            let states = collide(&p, Target::Grain, b, speed, omega, omega_j);
            let p0 = [states[0].vel[0][0] + states[0].vel[1][0], states[0].vel[0][1] + states[0].vel[1][1]];
            for w in &states[1..] {
                prop_assert_eq!(w.force[0][0], -w.force[1][0], "{}", law);
                prop_assert_eq!(w.force[0][1], -w.force[1][1], "{}", law);
                prop_assert_eq!(w.torque[0], w.torque[1], "{}", law);
                let q = [w.vel[0][0] + w.vel[1][0], w.vel[0][1] + w.vel[1][1]];
                prop_assert!((q[0] - p0[0]).abs() < 1e-12 && (q[1] - p0[1]).abs() < 1e-12, "{}", law);
            }
        }
    }

    /// The Coulomb limit holds in every contact at every step.
    #[test]
    fn friction_never_exceeds_the_coulomb_limit(
        t in target(), b in 0.0f64..0.999, speed in 0.05f64..5.0, omega in -40.0f64..40.0,
        g in gravity(), mu_w in 0.05f64..1.0,
    ) {
        for (law, p) in laws(t, g, mu_w) {
            // The one contact's friction coefficient: the wall's own, or the grains'.
            let mu = match t {
                Target::Wall => p.rough_walls.map_or(0.0, |r| r.mu),
                _ => p.grain_fixed.mu,
            };
            let states = collide(&p, t, b, speed, omega, 0.0);
            let (mut touched, mut rubbed) = (false, false);
            for w in &states[1..] {
                // |torque| = R |F_t| on grain 0; the normal force from the overlap and rates.
                let ft = w.torque[0].abs() / 0.5;
                let f = (w.force[0][0].powi(2) + w.force[0][1].powi(2)).sqrt();
                touched |= f > 0.0;
                rubbed |= ft > 0.0;
                // |F|^2 = F_n^2 + F_t^2, so |F_t| <= mu |F_n| means |F_t| <= mu |F| / sqrt(1 + mu^2).
                prop_assert!(ft <= mu * f / (1.0 + mu * mu).sqrt() * (1.0 + 1e-9) + 1e-12, "{t:?} ({law}): |F_t| = {ft}, |F| = {f}");
            }
            // Frictional walls do rub a grain that slides or spins against them.
            if let (Target::Wall, Some(_), true) = (t, p.rough_walls, b > 0.0 || omega != 0.0) {
                prop_assert!(rubbed || !touched, "{law}: no tangential force at the wall");
            }
        }
    }
}
