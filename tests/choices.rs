//! The open modelling choices of docs/model.md §9, each tested against the
//! physics it stands for, so that a choice ignored or wired wrong fails:
//!
//! | choice (key) | the test's physical fact |
//! |---|---|
//! | `contact.damping` | reduced-mass damping: every pair decays at `gamma_n / 2`, so a grain pair and a grain on a fixed grain rebound at their analytic restitutions (0.33 and 0.18, against direct damping's 0.058 and 0.18) |
//! | `contact.clamp_normal` | the clamped force never attracts, and the rebound is the clamp's analytic one |
//! | `contact.sliding_spring` | `limit`: the spring holds the Coulomb limit from the first sliding step; `spring_plus_dashpot`: spring and dashpot together on the limit; `capped` the spring alone |
//! | `contact.scaling` | `weight`: a grain sinks equally under its weight at every gravity; `weight_stiffness` and `weight_damping`: the restitution rises or falls with gravity as the analytic law says |
//! | `protocol.rest_energy` | `opening`: the threshold is the mean kinetic energy of the quiet window, so the first clog comes later |
//! | `silo.outlet_convention` | `centres`: the rims' centres `D` apart |
//! | `silo.base_spacing` | 1.5: the base still holds every grain |
//! | `silo.wall_friction` | grains bounce within the Coulomb limit, and a wedged pair rolls down at two thirds of `g`; the walls carry part of a clogged pile |
//! | `silo.reinjection` | `top`: grains released at a fixed height above the settled pile |
//! | `protocol.removal` | each rule takes its own grains, so its own course |
//! | `silo.width`, `silo.grains` | the bottom of a settled pile between smooth walls carries its whole weight |
//! | `numerics.dt`, `numerics.dt_scale`, `numerics.steps_per_contact` | the step limit follows the scaled contact time; `dt_scale` shortens every step; `steps_per_contact = N` resolves a collision in `N` steps at every gravity |
//! | `protocol.clog_window`, `protocol.clog_window_time` | the outlet opens after the pile stayed quiet for the window, a fixed number of free-fall times at every gravity under `clog_window_time` |

mod common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silo::config::{Config, RestEnergy};
use silo::engine::contact::{ContactLaw, Scaling, RADIUS};
use silo::engine::{self, Params, Scratch, Walls, World};
use silo::series::protocol::{Event, Replica};
use silo::series::{self, RunOptions};
use silo::silo::arch::Removal;
use silo::silo::{Geometry, OutletConvention, Reinjection};

/// The heights of the replica's grains' centres.
fn heights(r: &Replica) -> impl Iterator<Item = f64> + '_ {
    r.state.silo.world.pos.iter().map(|p| p[1])
}

fn small_config(grains: u32) -> Config {
    common::small_silo(2.5, grains)
}

/// The replica of `cfg` advanced until its outlet opens.
fn opened(cfg: &Config) -> Replica {
    let mut r = Replica::new(cfg, 0, cfg.avalanches).unwrap();
    loop {
        if let Some(Event::Opened { .. }) = r.advance().unwrap() {
            return r;
        }
    }
}

/// One grain dropped onto one fixed grain, left to come to rest: its overlap.
fn resting_overlap(law: &ContactLaw, gravity: f64) -> f64 {
    let p = Params::new(law, 1e-5, gravity, 0.2);
    let mut w = World::new(
        vec![[0.0, 0.0]],
        Walls {
            left: -50.0,
            right: 50.0,
        },
    );
    w.add_grain([0.0, 1.0], [0.0, 0.0]);
    let mut s = Scratch::default();
    for _ in 0..100_000 {
        engine::step(&p, &mut w, &mut s, &mut ());
    }
    assert!(w.vel[0][1].abs() < 1e-9, "not at rest: v = {:?}", w.vel[0]);
    1.0 - w.pos[0][1]
}

#[test]
fn weight_scaling_keeps_a_grain_equally_sunk_under_its_weight_at_every_gravity() {
    let reference = ContactLaw::default();
    let weight = ContactLaw {
        scaling: Scaling::Weight,
        ..ContactLaw::default()
    };
    // Statics: k_n xi = m Gamma g, so xi = Gamma / k_n in units of d.
    let xi_ref_4 = resting_overlap(&reference, 4.0);
    assert!(
        (xi_ref_4 - 4.0 / reference.kn).abs() < 1e-3 * xi_ref_4,
        "{xi_ref_4}"
    );
    for gravity in [0.25, 4.0] {
        let xi = resting_overlap(&weight, gravity);
        assert!(
            (xi - 1.0 / weight.kn).abs() < 1e-3 * xi,
            "weight scaling at Gamma = {gravity}: overlap {xi}, expected {}",
            1.0 / weight.kn
        );
    }
    // Dynamics: the same restitution, a contact time shorter by Gamma^0.5.
    let (e1, t1) = weight.at_gravity(1.0).head_on(0.5).unwrap();
    let (e9, t9) = weight.at_gravity(9.0).head_on(0.5).unwrap();
    assert!((e9 - e1).abs() < 1e-12 && (t9 - t1 / 3.0).abs() < 1e-12);
    assert_eq!(reference.at_gravity(9.0), reference);
}

#[test]
fn the_time_step_limit_follows_the_scaled_contact_time() {
    let mut c = Config::default();
    c.protocol.gravity = 10.0;
    c.numerics.dt = Some(5e-4);
    // Reference: t_c = 9.47e-3, the limit t_c/9 = 1.05e-3 admits 5e-4 (with a warning).
    assert!(!c.validate().unwrap().is_empty());
    c.contact.scaling = Scaling::Weight;
    let err = c.validate().unwrap_err().to_string();
    assert!(
        err.contains("numerics.dt") && err.contains("2.995e-3") && err.contains("weight"),
        "{err}"
    );
    // The scheduled step at Gamma = 10 (1.67e-5) is fine either way.
    c.numerics.dt = None;
    assert!(c.validate().is_ok());
}

#[test]
fn the_centres_convention_puts_the_rim_centres_d_apart() {
    for (convention, free) in [
        (OutletConvention::Gap, 3.0),
        (OutletConvention::Centres, 2.0),
    ] {
        let g = Geometry {
            width: 18.0,
            outlet: 3.0,
            base_spacing: 0.5,
            convention,
        };
        let (l, r) = g.rims();
        assert!(
            ((r - l) - (free + 2.0 * RADIUS)).abs() < 1e-12,
            "{convention:?}"
        );
        assert!((0.5 * (l + r) - 9.0).abs() < 1e-12);
        assert_eq!(g.free_span(), free);
    }
    // Wired through the configuration into the silo the protocol builds.
    let mut c = small_config(30);
    c.silo.outlet = 3.0;
    c.silo.outlet_convention = OutletConvention::Centres;
    let r = Replica::new(&c, 0, 1).unwrap();
    let (l, rr) = r.silo.geometry.rims();
    assert!(((rr - l) - 3.0).abs() < 1e-12);
    // D = 1.8 leaves a free span of 0.8 under "centres": nothing can pass.
    c.silo.outlet = 1.8;
    let err = c.validate().unwrap_err().to_string();
    assert!(
        err.contains("silo.outlet") && err.contains("D > 2"),
        "{err}"
    );
    c.silo.outlet_convention = OutletConvention::Gap;
    assert!(c.validate().is_ok());
}

#[test]
fn top_reinjection_releases_grains_at_a_fixed_height_above_the_settled_pile() {
    let mut c = small_config(60);
    c.silo.reinjection = Reinjection::Top;
    c.silo.reinjection_height = 5.0;
    let mut r = opened(&c);
    let top = heights(&r).fold(f64::MIN, f64::max) + RADIUS;
    assert_eq!(r.state.settled_top, Some(top));
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for g in [0, 17, 42] {
        r.silo
            .relocate_on_top(&mut r.state.silo, g, r.state.settled_top, &mut rng);
        let y = r.state.silo.world.pos[g][1];
        // Released at rest, 5 d above the settled top (or a diameter higher
        // per lift, if the place was taken by a grain released before).
        let lifts = (y - (top + 5.0 + RADIUS)) / (2.0 * RADIUS);
        assert!(
            lifts > -1e-9 && (lifts - lifts.round()).abs() < 1e-9,
            "y = {y}, top = {top}"
        );
        assert_eq!(r.state.silo.world.vel[g], [0.0, 0.0]);
    }
    // The surface rule puts a grain one gap above the local surface (the
    // highest top of the pile's other grains within a diameter of its x,
    // the base's top where there is none), or a diameter higher per lift:
    // never lower, and below the settled top plus a gap.
    let mut s = opened(&small_config(60));
    let gap = c.silo.reinjection_gap;
    for g in [17, 3, 51] {
        s.silo
            .relocate_on_top(&mut s.state.silo, g, s.state.settled_top, &mut rng);
        let st = &s.state.silo;
        let [x, y] = st.world.pos[g];
        let surface = st
            .world
            .pos
            .iter()
            .enumerate()
            .filter(|&(k, p)| {
                k != g && !st.in_flight[k] && p[1] > 0.0 && (p[0] - x).abs() < 2.0 * RADIUS
            })
            .map(|(_, p)| p[1] + RADIUS)
            .fold(RADIUS, f64::max);
        let lifts = (y - (surface + gap + RADIUS)) / (2.0 * RADIUS);
        assert!(
            lifts > -1e-9 && (lifts - lifts.round()).abs() < 1e-9,
            "grain {g}: y = {y}, the surface at x = {x} is {surface}"
        );
        assert!(y < top + gap + 1.0 + 1e-9, "y = {y}, top = {top}");
    }
}

/// A tiny series' avalanches.csv under `cfg`.
fn series_csv(cfg: &Config) -> Vec<u8> {
    let d = tempfile::tempdir().unwrap();
    series::run_series(cfg, d.path(), &RunOptions::quiet(1)).unwrap();
    std::fs::read(d.path().join(series::AVALANCHES_FILE)).unwrap()
}

#[test]
fn each_removal_rule_takes_its_own_grains_and_so_its_own_course() {
    let mut c = small_config(60);
    c.avalanches = 3;
    c.seed = 4;
    let runs: Vec<Vec<u8>> = [Removal::Keystone, Removal::Nearest, Removal::Random]
        .into_iter()
        .map(|rule| {
            c.protocol.removal = rule;
            series_csv(&c)
        })
        .collect();
    // The same fill and the same first clog; the rules part at the first arch.
    let first_row = |b: &[u8]| {
        String::from_utf8_lossy(b)
            .lines()
            .nth(1)
            .unwrap()
            .to_string()
    };
    assert_eq!(first_row(&runs[0]), first_row(&runs[1]));
    assert_ne!(runs[0], runs[1], "keystone vs nearest");
    assert_ne!(runs[0], runs[2], "keystone vs random");
    assert_ne!(runs[1], runs[2], "nearest vs random");
}

#[test]
fn the_opening_threshold_is_the_mean_kinetic_energy_of_the_quiet_window() {
    let mut c = small_config(60);
    c.protocol.rest_energy = RestEnergy::Opening;
    let window = c.protocol.clog_window as usize;
    let mut r = Replica::new(&c, 0, 1).unwrap();
    let mut last: std::collections::VecDeque<f64> = Default::default();
    loop {
        let event = r.advance().unwrap();
        last.push_back(r.state.silo.world.kinetic_energy());
        if last.len() > window {
            last.pop_front();
        }
        if let Some(Event::Opened { .. }) = event {
            break;
        }
    }
    let mean = last.iter().sum::<f64>() / window as f64;
    let got = r.state.opening_mean.unwrap();
    assert!((got - mean).abs() < 1e-9 * mean, "{got} vs {mean}");
    assert!(got <= r.e_rest() && got > 0.0);
    assert_eq!(r.clog_threshold(), got);
    // The default keeps epsilon N Gamma for the clogs too.
    let d = opened(&small_config(60));
    assert_eq!(d.clog_threshold(), d.e_rest());
    assert!(d.state.opening_mean.unwrap() < d.e_rest());
}

#[test]
fn a_lower_clog_threshold_detects_the_first_clog_later() {
    // Same fill, same flow: only the threshold differs, so the stricter one
    // (the opening energy, below epsilon N Gamma) cannot declare a clog sooner.
    let mut c = small_config(60);
    c.avalanches = 1;
    let clog_tau = |b: &[u8]| -> f64 {
        let text = String::from_utf8_lossy(b).to_string();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let col = header.iter().position(|h| *h == "clog_tau").unwrap();
        text.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(col)
            .unwrap()
            .parse()
            .unwrap()
    };
    let per_grain = clog_tau(&series_csv(&c));
    c.protocol.rest_energy = RestEnergy::Opening;
    let opening = clog_tau(&series_csv(&c));
    assert!(
        opening > per_grain,
        "opening {opening} vs per grain {per_grain}"
    );
}

#[test]
fn a_base_of_spacing_one_and_a_half_holds_every_grain() {
    let g = Geometry {
        width: 8.0,
        outlet: 2.5,
        base_spacing: 1.5,
        convention: OutletConvention::Gap,
    };
    let mut all = g.base();
    all.extend(g.plug());
    all.sort_by(|a, b| a[0].total_cmp(&b[0]));
    // Surfaces at most 0.5 apart everywhere, the walls included.
    assert!(all[0][0] - RADIUS <= 0.5 + 1e-9, "{:?}", all[0]);
    assert!(8.0 - all[all.len() - 1][0] - RADIUS <= 0.5 + 1e-9);
    for w in all.windows(2) {
        assert!(w[1][0] - w[0][0] - 2.0 * RADIUS <= 0.5 + 1e-9, "{w:?}");
    }
    // A heavy pile on it rests above the base, in its dimples...
    let mut c = small_config(60);
    c.silo.base_spacing = 1.5;
    c.protocol.gravity = 3.0;
    c.avalanches = 2;
    let mut r = opened(&c);
    let lowest = heights(&r).fold(f64::MAX, f64::min);
    // A grain between two base grains 1.5 apart sits sqrt(1 - 0.75^2) = 0.66 up.
    assert!(lowest > 0.6, "lowest centre {lowest}");
    // ...and once open, grains leave only through the outlet (a grain
    // below the base elsewhere stops the run with an error).
    while !r.is_finished() {
        r.advance().unwrap();
    }
    assert!(r.state.total_passages > 0);
}

/// A grain thrown obliquely at a wall with no gravity: (v_y, omega) after.
fn bounce_off_wall(mu: f64, left: bool) -> ([f64; 2], f64) {
    let law = ContactLaw::default();
    let p = Params::new(&law, 1e-5, 0.0, 0.2).with_wall_friction(mu);
    let mut w = World::new(
        vec![],
        Walls {
            left: 0.0,
            right: 10.0,
        },
    );
    let (x, vx) = if left { (0.6, -1.0) } else { (9.4, 1.0) };
    w.add_grain([x, 5.0], [vx, -1.0]);
    let mut s = Scratch::default();
    for _ in 0..20_000 {
        engine::step(&p, &mut w, &mut s, &mut ());
    }
    assert!(w.vel[0][0] * vx < 0.0, "bounced back");
    assert_eq!(w.wall_zeta[0], 0.0, "the spring is forgotten once clear");
    (w.vel[0], w.omega[0])
}

#[test]
fn frictional_walls_brake_and_spin_a_grain_within_the_coulomb_limit() {
    for left in [true, false] {
        let (v, omega) = bounce_off_wall(0.0, left);
        assert_eq!(
            (v[1], omega),
            (-1.0, 0.0),
            "smooth walls: no tangential impulse"
        );
        let (v, omega) = bounce_off_wall(0.5, left);
        // Friction opposes the downward slip: v_y rises, and the grain rolls
        // down the wall (clockwise at the left wall, anticlockwise at the right).
        let dvy = v[1] + 1.0;
        let dvx = (v[0].abs() + 1.0) * 1.0; // |delta v_x|
        assert!(dvy > 0.01, "left = {left}: delta v_y = {dvy}");
        assert!(dvy <= 0.5 * dvx * (1.0 + 1e-6), "Coulomb: {dvy} > mu {dvx}");
        assert!(
            if left { omega < 0.0 } else { omega > 0.0 },
            "omega = {omega}"
        );
        // Angular impulse is R times the tangential one: I delta omega = R m delta v_y.
        assert!(
            (0.125 * omega.abs() - RADIUS * dvy).abs() < 1e-6,
            "{omega} {dvy}"
        );
    }
}

/// Two grains side by side, wedged between walls 1.99 apart, after `t` tau
/// under gravity: how far they fell.  (A settled column of a loose fill in a
/// narrow silo shows the same thing: its grains roll, the wall springs stay
/// nearly unloaded, and the walls carry almost none of the weight.)
fn wedged_pair_drop(mu: f64, t: f64) -> f64 {
    let dt = 1e-5;
    let p = Params::new(&ContactLaw::default(), dt, 1.0, 0.2).with_wall_friction(mu);
    let mut w = World::new(
        vec![],
        Walls {
            left: 0.0,
            right: 1.99,
        },
    );
    w.add_grain([0.4975, 5.0], [0.0, 0.0]);
    w.add_grain([1.4925, 5.0], [0.0, 0.0]);
    let mut s = Scratch::default();
    for _ in 0..(t / dt).round() as usize {
        engine::step(&p, &mut w, &mut s, &mut ());
    }
    5.0 - 0.5 * (w.pos[0][1] + w.pos[1][1])
}

#[test]
fn a_wedged_pair_rolls_down_frictional_walls_at_two_thirds_of_g() {
    // Each wall is pressed with ~k_n * 0.0033 = 330 m g, far more than the
    // friction rolling needs, so the pair rolls without slipping: grain 0
    // clockwise, grain 1 anticlockwise, their surfaces at rest against each
    // other and against the walls. For a disk (I = m R^2 / 2) rolling down a
    // wall, m a = m g - F_t and I a / R = F_t R, so a = 2 g / 3.
    let fell = wedged_pair_drop(0.5, 0.5);
    let rolling = 2.0 / 3.0 * 0.5 * 0.5 * 0.5;
    assert!(
        (fell - rolling).abs() < 1e-5,
        "fell {fell}, rolling {rolling}"
    );
    // Smooth walls: free fall, g t^2 / 2.
    let fell = wedged_pair_drop(0.0, 0.5);
    assert!((fell - 0.125).abs() < 1e-6, "fell {fell}");
}

#[test]
fn a_replica_with_every_new_choice_resumes_bit_for_bit() {
    let mut c = small_config(60);
    c.avalanches = 3;
    c.contact.scaling = Scaling::Weight;
    c.protocol.gravity = 2.0;
    c.silo.wall_friction = 0.5;
    c.silo.reinjection = Reinjection::Top;
    c.protocol.rest_energy = RestEnergy::Opening;
    c.protocol.removal = Removal::Random;
    let c = c.resolved();
    let mut a = opened(&c);
    for _ in 0..30_000 {
        a.advance().unwrap();
    }
    let mut b = Replica::restore(&c, a.state.clone());
    while !a.is_finished() {
        a.advance().unwrap();
        b.advance().unwrap();
    }
    assert!(b.is_finished());
    assert_eq!(a.state.records, b.state.records);
    let bits = |r: &Replica| -> Vec<u64> {
        r.state
            .silo
            .world
            .pos
            .iter()
            .flat_map(|p| [p[0].to_bits(), p[1].to_bits()])
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert!(
        a.state.silo.world.wall_zeta.iter().any(|&z| z != 0.0),
        "walls in use"
    );
}

#[test]
fn the_bottom_of_a_settled_pile_between_smooth_walls_carries_its_whole_weight() {
    let mut c = small_config(60);
    c.protocol.gravity = 2.0;
    let r = opened(&c);
    let loads = r.state.opening_loads.unwrap();
    let weight = 60.0 * 2.0;
    assert!((loads.bottom - weight).abs() < 0.01 * weight, "{loads:?}");
    // The plug spans 2.5 + 1 of the 8 d: a fair share of the load, not all.
    assert!(
        loads.plug > 0.1 * weight && loads.plug < 0.9 * weight,
        "{loads:?}"
    );
    // summary.json reports them as pressures.
    let d = tempfile::tempdir().unwrap();
    c.avalanches = 1;
    series::run_series(&c, d.path(), &RunOptions::quiet(1)).unwrap();
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.path().join("summary.json")).unwrap()).unwrap();
    let bottom = s["bottom_pressure"][0].as_f64().unwrap();
    assert!((bottom - weight / 8.0).abs() < 0.01 * weight / 8.0, "{s}");
    assert_eq!(s["weight_per_width"].as_f64(), Some(weight / 8.0));
    assert!(s["outlet_pressure"][0].as_f64().unwrap() > 0.0);
}

/// The walls' share of the weight, `1 - bottom / weight`, at each of the
/// first `clogs` clogs of the small silo (the outlet open, the arch holding).
fn wall_shares_at_clogs(wall_friction: f64, clogs: usize) -> Vec<f64> {
    let mut c = small_config(60);
    c.silo.wall_friction = wall_friction;
    let weight = 60.0 * c.protocol.gravity;
    let mut r = Replica::new(&c, 0, clogs as u64).unwrap();
    r.keep_clogs = true;
    let mut shares = vec![];
    while shares.len() < clogs {
        if let Some(Event::Avalanche(_)) = r.advance().unwrap() {
            let loads = r.last_clog.take().unwrap().loads;
            assert_eq!(loads.plug, 0.0, "no plug once the outlet is open");
            shares.push(1.0 - loads.bottom / weight);
        }
    }
    shares
}

/// After a flow, a clogged pile between smooth walls rests wholly on the
/// fixed grains (the arch's feet included); frictional walls, slid along,
/// hold a part of it. In this short pile (about 7 d high, 8 wide) that
/// part changes sign from clog to clog (pushed up by the flow, pulled down
/// by the rebound as it stops: a spring displacement of `mu F_n / k_t`
/// reverses it, docs/sensitivity.md "The walls at the clog"), so what
/// friction gives is its size: measured, an rms share of 5.6 % over the
/// first 8 clogs (0.4 % to 9.5 %, 5 of them beyond the smooth walls'
/// largest), against under 1.5 % at every clog between smooth walls.
#[test]
fn a_clogged_pile_rests_on_the_bottom_between_smooth_walls_and_partly_on_frictional_ones() {
    let rms = |s: &[f64]| (s.iter().map(|x| x * x).sum::<f64>() / s.len() as f64).sqrt();
    let smooth = wall_shares_at_clogs(0.0, 8);
    assert!(smooth.iter().all(|s| s.abs() < 0.015), "{smooth:?}");
    let rough = wall_shares_at_clogs(0.5, 8);
    assert!(rms(&rough) > 0.03, "rms {}: {rough:?}", rms(&rough));
    assert!(
        rms(&rough) > 4.0 * rms(&smooth),
        "{rough:?} against {smooth:?}"
    );
    assert!(
        rough.iter().filter(|s| s.abs() > 0.015).count() >= 4,
        "{rough:?}"
    );
    // Never more than Janssen's walls fully mobilised in either direction
    // carry: 1 - (lambda / H)(1 - exp(-H / lambda)) with lambda = W / (2 K
    // mu_w) = 16 d (K = 0.5), H = 7 d: 19 %.
    assert!(rough.iter().all(|s| s.abs() < 0.19), "{rough:?}");
}

#[test]
fn dt_scale_shortens_the_scheduled_step_at_every_gravity_and_is_written_out_resolved() {
    for gravity in [0.1, 3.0, 10.0] {
        let mut c = small_config(60);
        c.protocol.gravity = gravity;
        let scheduled = c.dt();
        c.numerics.dt_scale = 0.5;
        assert!(c.validate().is_ok());
        assert_eq!(c.dt(), 0.5 * scheduled, "Gamma = {gravity}");
        // The series' config.toml holds the step itself, read back the same.
        let r = c.resolved();
        assert_eq!(r.numerics.dt, Some(0.5 * scheduled));
        assert!(
            r.validate().is_ok(),
            "the resolved step agrees with its scale"
        );
        assert_eq!(Config::from_toml(&r.to_toml()).unwrap(), r);
        // A step given beside a scale must be the scaled one.
        let mut both = c.clone();
        both.numerics.dt = Some(scheduled);
        assert!(both.validate().is_err());
    }
    // The default writes nothing new: config.toml files of earlier versions
    // read back equal.
    assert!(!Config::default().to_toml().contains("dt_scale"));
}

/// The contact law a configuration's `[contact]` table gives.
fn contact_of(table: &str) -> ContactLaw {
    Config::from_toml(&format!("[contact]\n{table}\n"))
        .unwrap()
        .contact
}

/// Two grains colliding head on at relative speed 1, no gravity, with the
/// engine's step of `dt`: the restitution, and the least normal force
/// (positive: repulsion) over the contact.
fn head_on_collision(law: &ContactLaw, dt: f64) -> (f64, f64) {
    let (e, least, _) = head_on_collision_at(law, dt, 0.0);
    (e, least)
}

/// [`head_on_collision`] with the law taken at `gravity`: the two grains
/// fall side by side, so gravity leaves their horizontal collision alone.
/// Also the steps the contact lasted.
fn head_on_collision_at(law: &ContactLaw, dt: f64, gravity: f64) -> (f64, f64, u64) {
    let p = Params::new(law, dt, gravity, 0.2);
    let mut w = World::new(
        vec![],
        Walls {
            left: -1e3,
            right: 1e3,
        },
    );
    w.add_grain([-0.505, 0.0], [0.5, 0.0]);
    w.add_grain([0.505, 0.0], [-0.5, 0.0]);
    let mut s = Scratch::default();
    let (mut touched, mut least, mut steps) = (false, f64::INFINITY, 0);
    for _ in 0..1_000_000 {
        engine::step(&p, &mut w, &mut s, &mut ());
        if w.pos[1][0] - w.pos[0][0] < 1.0 {
            touched = true;
            steps += 1;
            // Grain 0 comes from the left: repulsion pushes it to -x.
            least = least.min(-w.force[0][0]);
        } else if touched {
            break;
        }
    }
    assert!(touched);
    (w.vel[1][0] - w.vel[0][0], least, steps)
}

/// The restitution of a head-on collision whose normal force is clamped at
/// zero: with `beta = gamma_n / 2 m`, `omega_0^2 = k_n / m` and `omega^2 =
/// omega_0^2 - beta^2`, the overlap is `xi = v0/omega e^(-beta t) sin(omega
/// t)`; the force `k_n xi + gamma_n xi'` first vanishes (the clamp then
/// lets the grains go at the speed they have) where `tan(omega t) = -2 beta
/// omega / (omega_0^2 - 2 beta^2)`, with `omega t` in `(pi/2, pi)`.
fn clamped_restitution(law: &ContactLaw, reduced_mass: f64) -> f64 {
    let (k, g) = (law.kn, law.gamma_n);
    let (beta, w0sq) = (g / (2.0 * reduced_mass), k / reduced_mass);
    let w = (w0sq - beta * beta).sqrt();
    let phase = (2.0 * beta * w).atan2(-(w0sq - 2.0 * beta * beta));
    let t = phase / w;
    -(-beta * t).exp() * (phase.cos() - beta / w * phase.sin())
}

#[test]
fn the_clamped_normal_force_never_attracts_and_lets_grains_rebound_faster() {
    // docs/model.md §9: the dashpot pulls the grains together at the end of
    // a collision, `F_n = k_n xi - gamma_n v_n < 0` as `xi` goes to 0; the
    // clamp cuts the force at 0, so the grains leave as soon as the spring
    // no longer pushes harder than the dashpot pulls.
    let free = contact_of("clamp_normal = false");
    let clamped = contact_of("clamp_normal = true");
    assert!(clamped.clamp_normal && !free.clamp_normal);
    let (e_free, least_free) = head_on_collision(&free, 1e-6);
    let (e_clamped, least_clamped) = head_on_collision(&clamped, 1e-6);
    // Unclamped: the analytic restitution of the linear spring-dashpot
    // (0.058), and an attraction of about gamma_n times the parting speed.
    let (e0, _) = free.head_on(0.5).unwrap();
    assert!(
        (e_free - e0).abs() < 0.01 * e0,
        "e = {e_free}, analytic {e0}"
    );
    assert!(
        least_free < -0.5 * free.gamma_n * e0,
        "least F_n = {least_free}: no attraction at the end of contact"
    );
    // Clamped: never an attraction, and the restitution the clamp's
    // analytic solution gives (0.221, nearly four times more).
    assert!(least_clamped >= 0.0, "least F_n = {least_clamped}");
    let e1 = clamped_restitution(&clamped, 0.5);
    assert!((e1 - 0.2207).abs() < 1e-3, "analytic {e1}");
    assert!(
        (e_clamped - e1).abs() < 0.01 * e1,
        "e = {e_clamped}, analytic {e1}"
    );
}

#[test]
fn spring_plus_dashpot_puts_spring_and_dashpot_together_on_the_coulomb_limit() {
    // docs/model.md §9: one contact at a fixed overlap, its tangential
    // displacement driven at a steady rate large enough that the dashpot
    // carries 40 % of the Coulomb limit (the engine's own pair law of the
    // configuration). Once it slides, the capped rule leaves the spring
    // alone on the limit, k_t |zeta| = mu F_n; spring_plus_dashpot (LAMMPS)
    // puts spring and dashpot together on it, k_t |zeta| = mu F_n -
    // gamma_t |v_t|: 30 instead of 50 here.
    let (xi, vt, dt) = (1e-3, 0.1, 1e-4);
    let slide = |table: &str| {
        let law = Params::new(&contact_of(table), dt, 1.0, 0.2).grain_fixed;
        let limit = law.mu * law.kn * xi;
        assert!((law.gt * vt - 0.4 * limit).abs() < 1e-9 * limit);
        let mut zeta = 0.0;
        let mut sliding = 0;
        for _ in 0..4000 {
            let f = law.force(xi, 0.0, vt, &mut zeta, dt);
            assert!(f.tangential.abs() <= limit * (1.0 + 1e-12));
            if (f.tangential.abs() - limit).abs() < 1e-9 * limit {
                sliding += 1;
            }
        }
        assert!(sliding > 1000, "{table}: slid {sliding} steps");
        (law.kt * zeta.abs(), law.gt * vt, limit)
    };
    let (spring, dashpot, limit) = slide("sliding_spring = \"spring_plus_dashpot\"");
    assert!(
        (spring + dashpot - limit).abs() < 1e-9 * limit,
        "spring {spring} + dashpot {dashpot} vs limit {limit}"
    );
    let (capped, _, limit) = slide("sliding_spring = \"capped\"");
    assert!(
        (capped - limit).abs() < 1e-9 * limit,
        "capped: spring {capped}"
    );
    assert!(
        (capped - spring - dashpot).abs() < 1e-9 * limit,
        "the two rules differ by the dashpot's share: {capped} vs {spring}"
    );
}

/// The restitution of a linear spring-dashpot of reduced mass `m_r` whose
/// dashpot applies `damping` (the force per unit relative speed): `e =
/// exp(-beta t_c)`, `beta = damping / 2 m_r`, `t_c = pi / sqrt(k_n / m_r -
/// beta^2)`. Written out here, apart from the engine's own formula.
fn spring_dashpot_restitution(kn: f64, damping: f64, reduced_mass: f64) -> f64 {
    let beta = damping / (2.0 * reduced_mass);
    let omega = (kn / reduced_mass - beta * beta).sqrt();
    (-beta * std::f64::consts::PI / omega).exp()
}

/// One grain at unit speed onto a fixed grain (an infinitely heavy
/// partner, reduced mass 1), no gravity: the restitution.
fn onto_fixed_grain(law: &ContactLaw, dt: f64) -> f64 {
    let p = Params::new(law, dt, 0.0, 0.2);
    let mut w = World::new(
        vec![[0.0, 0.0]],
        Walls {
            left: -1e3,
            right: 1e3,
        },
    );
    w.add_grain([-1.005, 0.0], [1.0, 0.0]);
    let mut s = Scratch::default();
    let mut touched = false;
    for _ in 0..1_000_000 {
        engine::step(&p, &mut w, &mut s, &mut ());
        if w.pos[0][0] > -1.0 {
            touched = true;
        } else if touched {
            break;
        }
    }
    assert!(touched);
    -w.vel[0][0]
}

#[test]
fn reduced_mass_damping_gives_every_pair_the_same_decay_rate_and_its_own_restitution() {
    // docs/model.md §9: under "direct" damping the dashpot is gamma_n v_n
    // whatever the pair, so the lighter pair (two grains, m_r = 1/2) decays
    // twice as fast as a grain on a fixed grain (m_r = 1). Under
    // "reduced_mass" it is gamma_n m_r v_n: every pair decays at gamma_n / 2.
    let direct = contact_of("damping = \"direct\"");
    let reduced = contact_of("damping = \"reduced_mass\"");
    let (k, g) = (reduced.kn, reduced.gamma_n);
    // The two readings' analytic restitutions, pair by pair.
    let pair_direct = spring_dashpot_restitution(k, g, 0.5);
    let pair_reduced = spring_dashpot_restitution(k, g * 0.5, 0.5);
    let fixed = spring_dashpot_restitution(k, g, 1.0);
    assert!((pair_direct - 0.058).abs() < 1e-3, "{pair_direct}");
    assert!((pair_reduced - 0.327).abs() < 1e-3, "{pair_reduced}");
    assert!((fixed - 0.184).abs() < 1e-3, "{fixed}");
    let dt = 1e-6;
    let measure = |law: &ContactLaw| (head_on_collision(law, dt).0, onto_fixed_grain(law, dt));
    let (pair_r, fixed_r) = measure(&reduced);
    assert!(
        (pair_r - pair_reduced).abs() < 0.01 * pair_reduced,
        "reduced mass, two grains: e = {pair_r}, analytic {pair_reduced} (direct damping's {pair_direct})"
    );
    assert!(
        (fixed_r - fixed).abs() < 0.01 * fixed,
        "reduced mass, onto a fixed grain: e = {fixed_r}, analytic {fixed}"
    );
    let (pair_d, fixed_d) = measure(&direct);
    assert!(
        (pair_d - pair_direct).abs() < 0.01 * pair_direct,
        "direct, two grains: e = {pair_d}, analytic {pair_direct}"
    );
    assert!(
        (fixed_d - fixed).abs() < 0.01 * fixed,
        "direct, onto a fixed grain: e = {fixed_d}, analytic {fixed}"
    );
    // The same decay rate for both pairs: ln(1/e) / t_c = gamma_n / 2.
    for (e, m_r) in [(pair_r, 0.5), (fixed_r, 1.0)] {
        let beta = g / 2.0;
        let t_c = std::f64::consts::PI / (k / m_r - beta * beta).sqrt();
        let rate = -e.ln() / t_c;
        assert!(
            (rate - beta).abs() < 0.01 * beta,
            "m_r = {m_r}: decay rate {rate}, gamma_n / 2 = {beta}"
        );
    }
}

#[test]
fn the_limit_rule_holds_the_spring_on_the_coulomb_limit_from_the_first_sliding_step() {
    // docs/model.md §9: a contact at a fixed overlap, its tangential
    // displacement driven so fast that the dashpot alone is 1.5 times the
    // Coulomb limit: it slides from its first step. The `limit` rule sets
    // the spring to the limit on every sliding step, k_t |zeta| = mu F_n at
    // once; `capped` leaves it at its own stretch, v_t dt a step, below the
    // limit. When the drive stops, the spring alone pushes back: with the
    // full Coulomb force under `limit`, with its small stretch under
    // `capped` (physics.md: the energy no force paid for).
    let (xi, vt, dt) = (1e-3, 1.0, 1e-4);
    let run = |table: &str| {
        let base = contact_of(table);
        // gamma_t chosen so that the dashpot is 1.5 mu F_n at v_t.
        let probe = Params::new(&base, dt, 1.0, 0.2).grain_fixed;
        let limit = probe.mu * probe.kn * xi;
        let law = ContactLaw {
            gamma_t: 1.5 * limit / vt,
            ..base
        };
        let law = Params::new(&law, dt, 1.0, 0.2).grain_fixed;
        assert!((law.gt * vt - 1.5 * limit).abs() < 1e-9 * limit);
        let mut zeta = 0.0;
        let mut driven = Vec::new();
        for _ in 0..5 {
            let f = law.force(xi, 0.0, vt, &mut zeta, dt);
            assert!(
                (f.tangential.abs() - limit).abs() < 1e-9 * limit,
                "{table}: not sliding"
            );
            driven.push(law.kt * zeta.abs());
        }
        // The drive stops: the spring's recoil, within the Coulomb limit.
        let recoil = law.force(xi, 0.0, 0.0, &mut zeta, dt).tangential.abs();
        (driven, recoil, law.kt * vt * dt, limit)
    };
    let (springs, recoil, stretch, limit) = run("sliding_spring = \"limit\"");
    for (i, spring) in springs.iter().enumerate() {
        assert!(
            (spring - limit).abs() < 1e-9 * limit,
            "limit rule, sliding step {}: k_t |zeta| = {spring}, the Coulomb limit {limit}",
            i + 1
        );
    }
    assert!(
        (recoil - limit).abs() < 1e-9 * limit,
        "limit rule: recoil {recoil}, the Coulomb limit {limit}"
    );
    let (springs, recoil, _, _) = run("sliding_spring = \"capped\"");
    for (i, spring) in springs.iter().enumerate() {
        let own = stretch * (i + 1) as f64;
        assert!(
            (spring - own).abs() < 1e-9 * own,
            "capped, sliding step {}: k_t |zeta| = {spring}, its stretch {own}",
            i + 1
        );
    }
    let last = springs[springs.len() - 1];
    assert!(
        (recoil - last).abs() < 1e-9 * limit && recoil < 0.5 * limit,
        "capped: recoil {recoil}, its stretch {last}, the limit {limit}"
    );
}

#[test]
fn the_half_readings_make_the_restitution_rise_or_fall_with_gravity() {
    // docs/gravity.md: "weight_stiffness" scales k ~ Gamma only, so the
    // damping ratio gamma_n / sqrt(k_n) falls as Gamma rises and the
    // grains grow bouncier; "weight_damping" scales gamma ~ Gamma^0.5
    // only, so they grow deader. The engine's collisions at Gamma = 1 and
    // 10 against the analytic law of the constants at that gravity.
    let law = ContactLaw::default();
    let analytic = |kn_factor: f64, gamma_factor: f64| {
        spring_dashpot_restitution(law.kn * kn_factor, law.gamma_n * gamma_factor, 0.5)
    };
    let collide = |scaling: &str, gravity: f64| {
        let law = contact_of(&format!("scaling = \"{scaling}\""));
        head_on_collision_at(&law, 1e-6, gravity).0
    };
    // weight_stiffness: 0.058 at Gamma = 1, 0.51 at 10.
    let (s1, s10) = (
        collide("weight_stiffness", 1.0),
        collide("weight_stiffness", 10.0),
    );
    let want = analytic(10.0, 1.0);
    assert!((want - 0.506).abs() < 1e-3, "{want}");
    assert!(
        (s1 - analytic(1.0, 1.0)).abs() < 0.01 * s1,
        "weight_stiffness at 1: {s1}"
    );
    assert!(
        (s10 - want).abs() < 0.01 * want,
        "weight_stiffness at Gamma = 10: e = {s10}, analytic {want}"
    );
    // weight_damping: 0.058 at Gamma = 1, 0.51 at 0.1.
    let (d1, d01) = (
        collide("weight_damping", 1.0),
        collide("weight_damping", 0.1),
    );
    let want = analytic(1.0, 0.1f64.sqrt());
    assert!(
        (d1 - analytic(1.0, 1.0)).abs() < 0.01 * d1,
        "weight_damping at 1: {d1}"
    );
    assert!(
        (d01 - want).abs() < 0.01 * want,
        "weight_damping at Gamma = 0.1: e = {d01}, analytic {want}"
    );
    // The reference reading keeps 0.058 at both.
    let r10 = collide("reference", 10.0);
    assert!(
        (r10 - analytic(1.0, 1.0)).abs() < 0.01 * r10,
        "reference at 10: {r10}"
    );
}

#[test]
fn steps_per_contact_resolves_a_collision_in_as_many_steps_at_every_gravity() {
    // docs/gravity.md: the source's schedule resolves a contact in 95 steps
    // at Gamma = 0.1 and 568 at 10; `numerics.steps_per_contact = N` sets
    // dt = t_c / N, so a head-on collision lasts N steps at both.
    for gravity in [0.1, 10.0] {
        let mut c = Config::default();
        c.protocol.gravity = gravity;
        let scheduled = head_on_collision_at(&c.contact, c.dt(), gravity).2;
        c.numerics.steps_per_contact = Some(20.0);
        c.validate().unwrap();
        let steps = head_on_collision_at(&c.contact, c.dt(), gravity).2;
        assert!(
            (19..=21).contains(&steps),
            "Gamma = {gravity}: the collision lasted {steps} steps, not 20"
        );
        let want = if gravity < 1.0 { 95 } else { 568 };
        assert!(
            scheduled.abs_diff(want) <= 1,
            "Gamma = {gravity}: the schedule's collision lasted {scheduled} steps, not {want}"
        );
    }
}

/// The steps of `cfg`'s fill, from its first to its opening, and the run of
/// steps at its end with a kinetic energy at or below `E_rest`.
fn quiet_run_at_opening(cfg: &Config) -> (u64, f64) {
    let mut r = Replica::new(cfg, 0, 1).unwrap();
    let mut run = 0u64;
    loop {
        let event = r.advance().unwrap();
        if r.state.silo.world.kinetic_energy() <= r.e_rest() {
            run += 1;
        } else {
            run = 0;
        }
        if let Some(Event::Opened { .. }) = event {
            return (run, r.silo.params.dt);
        }
    }
}

#[test]
fn the_outlet_opens_after_the_pile_stays_quiet_for_the_window() {
    // docs/model.md §4: the outlet opens once the kinetic energy has stayed
    // at or below E_rest for the window. `protocol.clog_window` counts it
    // in steps; `protocol.clog_window_time = T` in free-fall times
    // sqrt(d / (Gamma g)), the same at every gravity.
    let mut c = small_config(60);
    c.protocol.clog_window = 2000;
    let (run, _) = quiet_run_at_opening(&c);
    assert_eq!(run, 2000, "protocol.clog_window = 2000");
    for gravity in [1.0, 4.0] {
        let mut c = small_config(60);
        c.protocol.clog_window = Config::default().protocol.clog_window;
        c.protocol.gravity = gravity;
        c.protocol.clog_window_time = Some(0.5);
        c.validate().unwrap();
        let (run, dt) = quiet_run_at_opening(&c);
        let free_fall = run as f64 * dt * gravity.sqrt();
        assert!(
            (free_fall - 0.5).abs() < 1.5 * dt * gravity.sqrt(),
            "Gamma = {gravity}: quiet for {run} steps, {free_fall} free-fall times, not 0.5"
        );
    }
}
