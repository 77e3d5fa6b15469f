//! Property tests of the contact law over random collisions: grain–grain,
//! grain–base and grain–wall, head-on to grazing, with spins.

use proptest::prelude::*;
use silo::engine::contact::{spring_energy, ContactLaw};
use silo::engine::{step, Params, Scratch, Walls, World};

fn open_space() -> Walls {
    Walls {
        left: -1e3,
        right: 1e3,
    }
}

/// Kinetic energy plus the energy stored in every contact spring (walls have none).
fn energy(w: &World, law: &ContactLaw) -> f64 {
    let (gg, gf) = (law.grain_grain(), law.grain_fixed());
    let xi =
        |a: [f64; 2], b: [f64; 2]| 1.0 - ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let mut e = w.kinetic_energy() + w.rotational_energy();
    for p in &w.neighbours.pairs {
        e += spring_energy(&gg, xi(w.pos[p.i as usize], w.pos[p.j as usize]), p.zeta);
    }
    for p in &w.neighbours.anchored {
        e += spring_energy(&gf, xi(w.pos[p.i as usize], w.fixed[p.j as usize]), p.zeta);
    }
    for (x, _) in w.pos.iter().zip(&w.vel) {
        let d = (w.walls.left + 0.5 - x[0])
            .max(x[0] - (w.walls.right - 0.5))
            .max(0.0);
        e += 0.5 * law.kn * d * d;
    }
    e
}

#[derive(Debug, Clone, Copy)]
enum Target {
    Grain,
    Base,
    Wall,
}

/// A grain at speed `speed` heading at angle `angle` to the line of centres,
/// with impact parameter `b` and spin `omega`, against `target`.
fn collide(target: Target, b: f64, speed: f64, omega: f64, omega_j: f64) -> Vec<World> {
    let law = ContactLaw::default();
    let p = Params::new(&law, 1e-5, 0.0, 0.2);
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
        step(&p, &mut w, &mut s, &mut ());
        states.push(w.clone());
    }
    states
}

fn target() -> impl Strategy<Value = Target> {
    prop_oneof![Just(Target::Grain), Just(Target::Base), Just(Target::Wall)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    /// The dashpots never add energy: kinetic plus spring energy never grows,
    /// grazing impacts included.
    #[test]
    fn a_collision_never_gains_energy(
        t in target(), b in 0.0f64..0.999, speed in 0.05f64..5.0, omega in -40.0f64..40.0, omega_j in -10.0f64..10.0,
    ) {
        let law = ContactLaw::default();
        let states = collide(t, b, speed, omega, omega_j);
        let mut prev = energy(&states[0], &law);
        for (k, w) in states.iter().enumerate().skip(1) {
            let e = energy(w, &law);
            prop_assert!(e <= prev * (1.0 + 1e-9) + 1e-15, "{t:?}: energy grew at step {k}: {prev} -> {e}");
            prev = e;
        }
    }

    /// In a free collision of two grains the forces are equal and opposite at
    /// every step, so the total momentum does not change.
    #[test]
    fn a_free_collision_conserves_momentum(
        b in 0.0f64..0.999, speed in 0.05f64..5.0, omega in -40.0f64..40.0, omega_j in -10.0f64..10.0,
    ) {
        let states = collide(Target::Grain, b, speed, omega, omega_j);
        let p0 = [states[0].vel[0][0] + states[0].vel[1][0], states[0].vel[0][1] + states[0].vel[1][1]];
        for w in &states[1..] {
            prop_assert_eq!(w.force[0][0], -w.force[1][0]);
            prop_assert_eq!(w.force[0][1], -w.force[1][1]);
            prop_assert_eq!(w.torque[0], w.torque[1]);
            let p = [w.vel[0][0] + w.vel[1][0], w.vel[0][1] + w.vel[1][1]];
            prop_assert!((p[0] - p0[0]).abs() < 1e-12 && (p[1] - p0[1]).abs() < 1e-12);
        }
    }

    /// The Coulomb limit holds in every contact at every step.
    #[test]
    fn friction_never_exceeds_the_coulomb_limit(
        t in target(), b in 0.0f64..0.999, speed in 0.05f64..5.0, omega in -40.0f64..40.0,
    ) {
        let law = ContactLaw::default();
        let states = collide(t, b, speed, omega, 0.0);
        for w in &states[1..] {
            // |torque| = R |F_t| on grain 0; the normal force from the overlap and rates.
            let ft = w.torque[0].abs() / 0.5;
            let f = (w.force[0][0].powi(2) + w.force[0][1].powi(2)).sqrt();
            // |F|^2 = F_n^2 + F_t^2, so |F_t| <= mu |F_n| means |F_t| <= mu |F| / sqrt(1 + mu^2).
            prop_assert!(ft <= law.mu * f / (1.0 + law.mu * law.mu).sqrt() * (1.0 + 1e-9) + 1e-12, "|F_t| = {ft}, |F| = {f}");
        }
    }
}
