//! The exact gravity invariance of the stated model (docs/gravity.md).
//!
//! With both contact constants in units of the actual gravity
//! (`contact.scaling = "weight"`: `k ~ Gamma`, `gamma ~ Gamma^0.5`) and a
//! step `dt ~ Gamma^-0.5`, a series at `Gamma' = 4 Gamma` is the series at
//! `Gamma` with time halved: positions, angles and tangential springs equal
//! to the bit, velocities and spins exactly twice, forces and energies
//! exactly four times. Every factor is a power of two, so floating point
//! keeps it exact, and any bit that differs is a bug or a numerical channel
//! counted in steps (docs/physics.md names them).
//!
//! Two replicas are stepped in lockstep from the same seed and compared after
//! every step, through the settling, the opening, clogs and arch removals.
//! The negative controls break one constant by one ulp and must be caught.

use silo::config::{Config, RestEnergy};
use silo::engine::contact::{Scaling, SlidingSpring};
use silo::series::protocol::{Avalanche, Event, Phase, Replica, ReplicaState};
use silo::silo::arch::Removal;
use silo::silo::Reinjection;

/// A small silo under both constants in units of the actual gravity, at
/// `gravity` with the step `dt`.
fn weight_config(gravity: f64, dt: f64) -> Config {
    let mut c = Config {
        seed: 5,
        ..Config::default()
    };
    c.silo.width = 8.0;
    c.silo.outlet = 3.0;
    c.silo.grains = 80;
    c.protocol.clog_window = 3000;
    c.protocol.gravity = gravity;
    c.numerics.dt = Some(dt);
    c.contact.scaling = Scaling::Weight;
    c
}

/// `b == a * f` for every element, to the bit.
fn scaled(a: &[f64], b: &[f64], f: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x * f == *y)
}

fn flat(v: &[[f64; 2]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

fn bits_equal(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// `None` when `b` is `a` with velocities times `s` and forces and energies
/// times `s^2`; otherwise what differs first.
fn differs(a: &ReplicaState, b: &ReplicaState, s: f64) -> Option<String> {
    let (wa, wb) = (&a.silo.world, &b.silo.world);
    let e = s * s;
    let checks: [(&str, bool); 16] = [
        ("steps", wa.steps == wb.steps),
        ("positions", bits_equal(&flat(&wa.pos), &flat(&wb.pos))),
        ("angles", bits_equal(&wa.angle, &wb.angle)),
        ("velocities", scaled(&flat(&wa.vel), &flat(&wb.vel), s)),
        ("spins", scaled(&wa.omega, &wb.omega, s)),
        ("forces", scaled(&flat(&wa.force), &flat(&wb.force), e)),
        ("torques", scaled(&wa.torque, &wb.torque, e)),
        ("wall springs", bits_equal(&wa.wall_zeta, &wb.wall_zeta)),
        (
            "tangential springs",
            wa.neighbours.pairs == wb.neighbours.pairs
                && wa.neighbours.anchored == wb.neighbours.anchored,
        ),
        (
            "neighbour builds",
            wa.neighbours.builds == wb.neighbours.builds
                && wa.neighbours.travel.to_bits() == wb.neighbours.travel.to_bits(),
        ),
        (
            "passages and flights",
            a.silo.passed == b.silo.passed
                && a.silo.in_flight == b.silo.in_flight
                && a.silo.open == b.silo.open
                && a.total_passages == b.total_passages,
        ),
        ("random generator", a.rng == b.rng),
        ("phase", same_phase(&a.phase, &b.phase, e)),
        (
            "opening",
            same_option(a.opening_energy, b.opening_energy, e)
                && same_option(a.opening_mean, b.opening_mean, e)
                && a.settled_top.map(f64::to_bits) == b.settled_top.map(f64::to_bits)
                && a.opening_loads.map(|l| [l.plug * e, l.bottom * e])
                    == b.opening_loads.map(|l| [l.plug, l.bottom]),
        ),
        ("zero run", a.zero_run == b.zero_run),
        (
            "records",
            a.records.len() == b.records.len()
                && a.records
                    .iter()
                    .zip(&b.records)
                    .all(|(x, y)| same_avalanche(x, y, s)),
        ),
    ];
    checks
        .iter()
        .find(|(_, ok)| !ok)
        .map(|(what, _)| format!("{what} differ at step {}", wa.steps))
}

fn same_option(a: Option<f64>, b: Option<f64>, f: f64) -> bool {
    a.map(|x| x * f) == b
}

fn same_phase(a: &Phase, b: &Phase, e: f64) -> bool {
    match (a, b) {
        (
            Phase::Settling {
                quiet: qa,
                quiet_sum: sa,
            },
            Phase::Settling {
                quiet: qb,
                quiet_sum: sb,
            },
        ) => qa == qb && sa * e == *sb,
        (Phase::Flowing(fa), Phase::Flowing(fb)) => {
            (
                fa.start_step,
                fa.passages,
                fa.first_step,
                fa.last_step,
                fa.quiet,
            ) == (
                fb.start_step,
                fb.passages,
                fb.first_step,
                fb.last_step,
                fb.quiet,
            )
        }
        (Phase::Finished, Phase::Finished) => true,
        _ => false,
    }
}

/// The same avalanche with time divided by `s`: counts equal, times `/ s`,
/// rates `* s`, energies `* s^2`.
fn same_avalanche(a: &Avalanche, b: &Avalanche, s: f64) -> bool {
    let e = s * s;
    let t = |x: f64| x / s;
    (
        a.replica,
        a.index,
        a.size,
        a.transient,
        a.arch_found,
        a.arch_grains,
        a.removed_grains,
    ) == (
        b.replica,
        b.index,
        b.size,
        b.transient,
        b.arch_found,
        b.arch_grains,
        b.removed_grains,
    ) && t(a.start_tau) == b.start_tau
        && t(a.clog_tau) == b.clog_tau
        && t(a.duration_tau) == b.duration_tau
        && t(a.duration_s) == b.duration_s
        && a.first_passage_tau.map(t) == b.first_passage_tau
        && a.last_passage_tau.map(t) == b.last_passage_tau
        && same_option(a.flow_rate_per_tau, b.flow_rate_per_tau, s)
        && same_option(a.flow_rate_per_s, b.flow_rate_per_s, s)
        && same_option(a.kinetic_energy, b.kinetic_energy, e)
        && same_option(a.kinetic_energy_mm2_s2, b.kinetic_energy_mm2_s2, e)
        && same_option(a.rotational_energy, b.rotational_energy, e)
        && same_option(a.pile_energy, b.pile_energy, e)
}

/// What a lockstep run went through.
#[derive(Debug, Default)]
struct Course {
    steps: u64,
    avalanches: usize,
    arches_removed: usize,
    sizes: Vec<u64>,
}

/// Step `a` and `b` in lockstep until `a` holds `avalanches`, comparing
/// their states after every step (`b`'s velocities `s` times `a`'s).
fn lockstep(a: &Config, b: &Config, s: f64, avalanches: u64) -> Result<Course, String> {
    let mut ra = Replica::new(a, 0, avalanches).map_err(|e| e.to_string())?;
    let mut rb = Replica::new(b, 0, avalanches).map_err(|e| e.to_string())?;
    let mut course = Course::default();
    let mut opened = false;
    while !ra.is_finished() {
        let ea = ra.advance().map_err(|e| e.to_string())?;
        let eb = rb.advance().map_err(|e| e.to_string())?;
        if let Some(why) = differs(&ra.state, &rb.state, s) {
            return Err(why);
        }
        match (&ea, &eb) {
            (None, None) | (Some(Event::Finished), Some(Event::Finished)) => {}
            (
                Some(Event::Opened { kinetic_energy: ka }),
                Some(Event::Opened { kinetic_energy: kb }),
            ) => {
                if ka * s * s != *kb {
                    return Err(format!("opening energies {ka} and {kb}"));
                }
                opened = true;
            }
            (Some(Event::Avalanche(x)), Some(Event::Avalanche(y))) => {
                if !same_avalanche(x, y, s) {
                    return Err(format!("avalanches {x:?} and {y:?}"));
                }
                course.avalanches += 1;
                course.arches_removed += usize::from(x.arch_found && x.removed_grains > 0);
                course.sizes.push(x.size);
            }
            _ => return Err(format!("events {ea:?} and {eb:?}")),
        }
    }
    if !rb.is_finished() {
        return Err("the second replica is not finished".into());
    }
    course.steps = ra.state.silo.world.steps;
    assert!(opened, "the outlet never opened");
    Ok(course)
}

/// The pair of configurations: `Gamma = 1, dt = 1e-4` and
/// `Gamma = 1 * ratio, dt = 1e-4 / ratio^0.5`, each changed by `choice`.
fn pair(ratio: f64, choice: impl Fn(&mut Config)) -> (Config, Config, f64) {
    let s = ratio.sqrt();
    let (mut a, mut b) = (weight_config(1.0, 1e-4), weight_config(ratio, 1e-4 / s));
    choice(&mut a);
    choice(&mut b);
    for c in [&a, &b] {
        c.validate().expect("a valid configuration");
    }
    (a, b, s)
}

/// The invariance under `choice`, at both ratios: a clog and an arch
/// removal at least, and the same course at both.
fn invariant_under(name: &str, choice: impl Fn(&mut Config) + Copy) {
    let mut courses = vec![];
    for ratio in [4.0, 0.25] {
        let (a, b, s) = pair(ratio, choice);
        let course =
            lockstep(&a, &b, s, 1).unwrap_or_else(|why| panic!("{name}, ratio {ratio}: {why}"));
        assert!(
            course.avalanches >= 2 && course.arches_removed >= 1,
            "{name}: {course:?}"
        );
        courses.push(course);
    }
    // Both ratios share the Gamma = 1 series: the same course.
    assert_eq!(courses[0].sizes, courses[1].sizes, "{name}");
    assert_eq!(courses[0].steps, courses[1].steps, "{name}");
}

#[test]
fn a_series_at_four_times_and_a_quarter_of_the_gravity_is_the_same_series_with_time_scaled() {
    invariant_under("the defaults", |_| {});
}

#[test]
fn the_invariance_holds_with_frictional_walls_and_reinjection_from_the_top() {
    invariant_under("wall friction", |c| c.silo.wall_friction = 0.5);
    invariant_under("reinjection from the top", |c| {
        c.silo.reinjection = Reinjection::Top;
        c.silo.reinjection_height = 5.0;
    });
}

#[test]
fn the_invariance_holds_with_the_opening_threshold_and_random_removal() {
    invariant_under("rest_energy = opening", |c| {
        c.protocol.rest_energy = RestEnergy::Opening
    });
    invariant_under("removal = random", |c| c.protocol.removal = Removal::Random);
}

#[test]
fn the_invariance_holds_under_each_sliding_rule() {
    for rule in [
        SlidingSpring::Capped,
        SlidingSpring::Limit,
        SlidingSpring::SpringPlusDashpot,
    ] {
        invariant_under(&format!("sliding_spring = {rule:?}"), |c| {
            c.contact.sliding_spring = rule
        });
    }
}

/// The negative controls: one constant of the fast series off by one ulp
/// (or the reading of one constant undone) breaks the invariance, and the
/// comparison says where.
#[test]
fn one_ulp_off_in_any_constant_breaks_the_invariance_and_is_caught() {
    type Break = fn(&mut Config);
    let breaks: [(&str, Break); 7] = [
        ("k_n", |c| c.contact.kn = f64::next_up(c.contact.kn)),
        ("k_t", |c| c.contact.kt = f64::next_up(c.contact.kt)),
        ("gamma_n", |c| {
            c.contact.gamma_n = f64::next_up(c.contact.gamma_n)
        }),
        ("gamma_t", |c| {
            c.contact.gamma_t = f64::next_up(c.contact.gamma_t)
        }),
        ("gravity", |c| {
            c.protocol.gravity = f64::next_up(c.protocol.gravity)
        }),
        ("dt", |c| c.numerics.dt = c.numerics.dt.map(f64::next_up)),
        // The damping left in reference units: gamma one factor 2 off.
        ("scaling", |c| c.contact.scaling = Scaling::WeightStiffness),
    ];
    for (what, broken) in breaks {
        let (a, mut b, s) = pair(4.0, |_| {});
        broken(&mut b);
        match lockstep(&a, &b, s, 1) {
            Ok(course) => panic!("{what} one ulp off went unnoticed: {course:?}"),
            Err(why) => assert!(why.contains("differ at step"), "{what}: {why}"),
        }
    }
}
