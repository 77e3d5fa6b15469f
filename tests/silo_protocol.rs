//! The silo and its protocol: a pile at rest, reinjection, the blocking arch,
//! reproducibility. Small silos keep these fast; the physics does not need 630 grains.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silo::config::Config;
use silo::engine::contact::RADIUS;
use silo::engine::{Contact, Params};
use silo::series::protocol::{Event, Replica};
use silo::series::{self, RunOptions};
use silo::silo::arch::{find_arch, keystone_and_neighbours, ArchInput};
use silo::silo::{Geometry, Silo, SiloState};

fn small_config(outlet: f64, grains: u32) -> Config {
    let mut c = Config::default();
    c.silo.width = 10.0;
    c.silo.outlet = outlet;
    c.silo.grains = grains;
    c.protocol.clog_window = 5000;
    c
}

fn small_silo(cfg: &Config, seed: u64) -> (Silo, SiloState, ChaCha8Rng) {
    let g = Geometry {
        width: cfg.silo.width,
        outlet: cfg.silo.outlet,
        base_spacing: cfg.silo.base_spacing,
        convention: cfg.silo.outlet_convention,
    };
    let p = Params::new(
        &cfg.contact,
        cfg.dt(),
        cfg.protocol.gravity,
        cfg.numerics.skin,
    );
    let mut silo = Silo::new(g, p, cfg.silo.relocate_below);
    silo.reinjection_gap = cfg.silo.reinjection_gap;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut st = silo.empty();
    silo.fill(
        &mut st,
        cfg.silo.grains as usize,
        cfg.silo.fill_packing,
        &mut rng,
    )
    .unwrap();
    (silo, st, rng)
}

/// Step until the kinetic energy has stayed at or below `e_rest` for `window` steps.
fn settle(
    silo: &mut Silo,
    st: &mut SiloState,
    rng: &mut ChaCha8Rng,
    e_rest: f64,
    window: u64,
    max_steps: u64,
) -> u64 {
    let mut quiet = 0;
    for k in 0..max_steps {
        let s = silo.step(st, None, rng).unwrap();
        quiet = if s.kinetic_energy <= e_rest {
            quiet + 1
        } else {
            0
        };
        if quiet >= window {
            return k;
        }
    }
    panic!("did not settle in {max_steps} steps");
}

fn max_overlap(st: &SiloState) -> f64 {
    let w = &st.world;
    let (mobile, fixed) = w.contacts();
    let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let m = mobile.iter().map(|&(i, j)| 1.0 - d(w.pos[i], w.pos[j]));
    let f = fixed.iter().map(|&(i, k)| 1.0 - d(w.pos[i], w.fixed[k]));
    m.chain(f).fold(0.0, f64::max)
}

#[test]
fn a_settled_silo_is_at_rest_and_stays_so() {
    let cfg = small_config(3.0, 150);
    let (mut silo, mut st, mut rng) = small_silo(&cfg, 3);
    let e_rest = cfg.rest_energy();
    settle(&mut silo, &mut st, &mut rng, e_rest, 20_000, 2_000_000);
    let n = cfg.silo.grains as f64;
    for phase in ["settled", "20 000 steps later"] {
        let ke = st.world.kinetic_energy();
        assert!(
            ke / n < 1e-5,
            "{phase}: kinetic energy per grain {:.3e} m g d",
            ke / n
        );
        let overlap = max_overlap(&st);
        assert!(
            overlap > 0.0 && overlap < 2e-3,
            "{phase}: max overlap {overlap}"
        );
        // All grains inside the silo, none below the base.
        assert!(st
            .world
            .pos
            .iter()
            .all(|p| p[0] > 0.0 && p[0] < 10.0 && p[1] > RADIUS));
        for _ in 0..20_000 {
            silo.step(&mut st, None, &mut rng).unwrap();
        }
    }
    assert!(st.world.kinetic_energy() <= e_rest);
}

#[test]
fn reinjection_conserves_grains_and_counts_every_passage_once() {
    // An outlet of 6 in a silo of 18 practically never clogs: a steady,
    // dense discharge. (In a silo whose outlet is most of its width the flow
    // is a dilute rain and "the pile's surface" is no longer defined.)
    let mut cfg = small_config(6.0, 300);
    cfg.silo.width = 18.0;
    let (mut silo, mut st, mut rng) = small_silo(&cfg, 5);
    settle(
        &mut silo,
        &mut st,
        &mut rng,
        cfg.rest_energy(),
        2000,
        2_000_000,
    );
    let n = st.world.len();
    // The column's height as the mean height of the grains inside: the
    // surface itself tilts (a crater over the outlet, heaps at the walls).
    let top = |s: &SiloState| {
        let inside: Vec<f64> = s
            .world
            .pos
            .iter()
            .map(|p| p[1])
            .filter(|&y| y > 0.0)
            .collect();
        inside.iter().sum::<f64>() / inside.len() as f64
    };
    let height_before = top(&st);
    silo.open_outlet(&mut st);
    let (mut counted, mut seen) = (0u64, 0u64);
    let mut crossed = vec![false; n];
    let mut prev: Vec<[f64; 2]> = st.world.pos.clone();
    for _ in 0..300_000 {
        counted += u64::from(silo.step(&mut st, None, &mut rng).unwrap().passages);
        for (k, (p, q)) in st.world.pos.iter().zip(&prev).enumerate() {
            if q[1] >= 0.0 && p[1] < 0.0 && !crossed[k] {
                crossed[k] = true;
                seen += 1;
            }
            if p[1] > q[1] + 2.0 {
                crossed[k] = false; // relocated to the top
            }
        }
        prev.clone_from(&st.world.pos);
    }
    assert_eq!(st.world.len(), n, "the number of grains is conserved");
    assert!(seen > 200, "a real discharge: {seen} passages");
    assert_eq!(counted, seen, "every passage counted once");
    let inside = st.grains_inside();
    assert!(
        inside >= n - 10,
        "grains below the base are relocated promptly: {inside} of {n} inside"
    );
    // The column keeps its height (relocated grains land on its top).
    let height_after = top(&st);
    assert!(
        (height_after - height_before).abs() < 1.5,
        "mean height {height_before} -> {height_after}"
    );
    assert!(st
        .world
        .pos
        .iter()
        .all(|p| p[0] > 0.0 && p[0] < 18.0 && p[1] > -1.5));
}

/// A hand-built arch over an outlet of 3 between rims at x = 7 and x = 11:
/// six grains on a circle of radius 1.7 about (9, 0.6), feet on the rims;
/// decoys: a second layer resting in the arch's dimples (it spans the gap
/// too, through the arch) and a rattler on the left rim nearer the gap
/// than the arch's foot.
fn hand_built() -> (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<usize>) {
    let fixed = Geometry {
        width: 18.0,
        outlet: 3.0,
        base_spacing: 0.5,
        convention: silo::silo::OutletConvention::Gap,
    }
    .base();
    let (c, rho, phi0, chords) = ([9.0, 0.6], 1.7, 0.15, 5);
    let dphi = (std::f64::consts::PI - 2.0 * phi0) / chords as f64;
    let at = |r: f64, phi: f64| [c[0] - r * phi.cos(), c[1] + r * phi.sin()];
    let mut pos: Vec<[f64; 2]> = (0..=chords)
        .map(|k| at(rho, phi0 + k as f64 * dphi))
        .collect();
    let arch = (0..pos.len()).collect();
    pos.extend((0..chords).map(|k| at(2.5, phi0 + (k as f64 + 0.5) * dphi)));
    pos.push([7.9, -0.05]);
    (pos, fixed, arch)
}

fn contacts_of(pos: &[[f64; 2]], fixed: &[[f64; 2]]) -> (Vec<Contact>, Vec<Contact>) {
    let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let mut m = vec![];
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            if d2(pos[i], pos[j]) < 1.0 {
                m.push((i, j));
            }
        }
    }
    let mut f = vec![];
    for (i, &p) in pos.iter().enumerate() {
        for (k, &q) in fixed.iter().enumerate() {
            if d2(p, q) < 1.0 {
                f.push((i, k));
            }
        }
    }
    (m, f)
}

#[test]
fn a_hand_built_arch_is_found_exactly() {
    let (pos, fixed, arch) = hand_built();
    let (m, f) = contacts_of(&pos, &fixed);
    // The decoys are real: the second layer touches the arch, the rattler
    // touches the base only, and is nearer the gap than the foot.
    let rattler = pos.len() - 1;
    assert!(m.contains(&(0, 6)) && m.contains(&(1, 6)) && m.contains(&(4, 10)));
    assert!(
        f.iter().any(|&(g, _)| g == rattler)
            && !m.iter().any(|&(i, j)| i == rattler || j == rattler)
    );
    assert!((pos[rattler][0] - 9.0).abs() < (pos[0][0] - 9.0).abs());
    assert!(f.iter().any(|&(g, _)| g == 0) && f.iter().any(|&(g, _)| g == 5));
    let found = find_arch(&ArchInput {
        pos: &pos,
        fixed: &fixed,
        contacts: &m,
        base_contacts: &f,
        outlet_centre: 9.0,
    })
    .expect("an arch");
    assert_eq!(found, arch);
    assert_eq!(keystone_and_neighbours(&found, &pos), vec![2, 3, 4]);
}

#[test]
fn a_real_clog_has_an_arch_and_breaking_it_restarts_the_flow() {
    let cfg = small_config(2.5, 150);
    let (mut silo, mut st, mut rng) = small_silo(&cfg, 11);
    let e_rest = cfg.rest_energy();
    settle(&mut silo, &mut st, &mut rng, e_rest, 2000, 2_000_000);
    silo.open_outlet(&mut st);
    let mut clogs = 0;
    let mut restarted = 0;
    while clogs < 3 {
        settle(
            &mut silo,
            &mut st,
            &mut rng,
            e_rest,
            cfg.protocol.clog_window,
            5_000_000,
        );
        clogs += 1;
        let arch = silo
            .blocking_arch(&mut st)
            .expect("a clogged silo has a blocking arch");
        let (l, r) = silo.geometry.rims();
        let p = |g: usize| st.world.pos[g];
        // A chain of contacts from one side of the gap to the other, over it.
        assert!(arch.len() >= 3);
        for w in arch.windows(2) {
            let (a, b) = (p(w[0]), p(w[1]));
            assert!(
                (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) < 1.0,
                "consecutive grains touch"
            );
        }
        assert!(p(arch[0])[0] < l + 1.0 && p(*arch.last().unwrap())[0] > r - 1.0);
        assert!(
            arch.iter().all(|&g| p(g)[1] > 0.0 && p(g)[1] < 6.0),
            "the arch sits on the outlet"
        );
        for g in keystone_and_neighbours(&arch, &st.world.pos) {
            silo.relocate_on_top(&mut st, g, None, &mut rng);
        }
        let passed: u32 = (0..100_000)
            .map(|_| silo.step(&mut st, None, &mut rng).unwrap().passages)
            .sum();
        restarted += usize::from(passed > 0);
    }
    assert!(
        restarted >= 2,
        "breaking the arch restarted the flow {restarted} times of 3"
    );
}

#[test]
fn a_series_records_avalanches_with_consistent_fields() {
    let mut cfg = small_config(2.5, 150);
    cfg.avalanches = 4;
    cfg.seed = 9;
    let mut r = Replica::new(&cfg, 0, cfg.avalanches).unwrap();
    let mut opened = false;
    while !r.is_finished() {
        if let Some(Event::Opened { kinetic_energy }) = r.advance().unwrap() {
            assert!(kinetic_energy <= r.e_rest());
            opened = true;
        }
    }
    assert!(opened);
    assert_eq!(r.state.records.len(), 5, "4 avalanches and the transient");
    assert!(r.state.records[0].transient && r.state.records[1..].iter().all(|a| !a.transient));
    let total: u64 = r.state.records.iter().map(|a| a.size).sum();
    assert_eq!(total, r.state.total_passages);
    for a in &r.state.records {
        assert!(a.clog_tau > a.start_tau);
        assert_eq!(
            a.flow_rate_per_tau.is_some(),
            a.size >= 2 && a.duration_tau > 0.0
        );
        if let (Some(f), Some(l)) = (a.first_passage_tau, a.last_passage_tau) {
            assert!(f >= a.start_tau && l >= f && (a.duration_tau - (l - f)).abs() < 1e-9);
            // The quiet window follows the last passage.
            assert!(a.clog_tau - l >= cfg.protocol.clog_window as f64 * cfg.dt() - 1e-9);
        }
        if a.size >= 2 {
            let e = a.kinetic_energy.unwrap();
            assert!(e > 0.0 && a.pile_energy.unwrap() <= e + 1e-12);
        }
    }
}

#[test]
fn same_seed_gives_byte_identical_avalanches_for_any_thread_count() {
    let mut cfg = small_config(2.5, 120);
    cfg.avalanches = 4;
    cfg.replicas = 2;
    let dirs: Vec<tempfile::TempDir> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    for (dir, threads) in dirs.iter().zip([1, 2, 1]) {
        let opts = RunOptions::quiet(threads);
        series::run_series(&cfg, dir.path(), &opts).unwrap();
    }
    let read =
        |d: &tempfile::TempDir| std::fs::read(d.path().join(series::AVALANCHES_FILE)).unwrap();
    let first = read(&dirs[0]);
    assert!(first.len() > 200);
    assert_eq!(first, read(&dirs[1]), "1 thread vs 2 threads");
    assert_eq!(first, read(&dirs[2]), "run again");
    let mut other = cfg.clone();
    other.seed += 1;
    let d = tempfile::tempdir().unwrap();
    let opts = RunOptions::quiet(2);
    series::run_series(&other, d.path(), &opts).unwrap();
    assert_ne!(first, read(&d), "another seed, another series");
}

/// `numerics.isa = "auto"` runs the AVX2 twins of the hot loops where the CPU
/// has AVX2; they must give the portable code's bits exactly (no fused
/// multiply-add, no reordered sums), through fill, flow, clogs and arches.
#[test]
fn avx2_and_portable_steps_give_identical_bits() {
    use silo::engine::Isa;
    let mut cfg = small_config(3.0, 150);
    cfg.avalanches = 3;
    cfg.seed = 4;
    let run = |isa: Isa| {
        let mut c = cfg.clone();
        c.numerics.isa = isa;
        let mut r = Replica::new(&c, 0, c.avalanches).unwrap();
        let mut steps = 0u64;
        while !r.is_finished() {
            r.advance().unwrap();
            steps += 1;
        }
        let w = &r.state.silo.world;
        let bits: Vec<u64> = w
            .pos
            .iter()
            .chain(&w.vel)
            .flat_map(|p| [p[0].to_bits(), p[1].to_bits()])
            .chain(w.omega.iter().chain(&w.angle).map(|x| x.to_bits()))
            .collect();
        let sizes: Vec<u64> = r.state.records.iter().map(|a| a.size).collect();
        (steps, sizes, bits)
    };
    let portable = run(Isa::Portable);
    assert!(portable.0 > 10_000 && portable.1.len() == 4);
    assert_eq!(run(Isa::Auto), portable);
    #[cfg(target_arch = "x86_64")]
    if !std::arch::is_x86_feature_detected!("avx2") {
        eprintln!("note: this CPU has no AVX2, so both runs used the portable code");
    }
}
