//! One time step of the standard silo (630 grains, D = 5, Gamma = 1,
//! dt = 1e-4) while it discharges, and while it rests.
//! `cargo bench --bench step`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use silo::config::Config;
use silo::series::protocol::{Phase, Replica};

fn discharging() -> Replica {
    let mut c = Config::default();
    c.silo.outlet = 5.0;
    c.numerics.dt = Some(1e-4);
    let mut r = Replica::new(&c, 0, u64::MAX).unwrap();
    while matches!(r.state.phase, Phase::Settling { .. }) {
        r.advance().unwrap();
    }
    for _ in 0..20_000 {
        r.advance().unwrap(); // a developed flow
    }
    r
}

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.throughput(Throughput::Elements(630));
    let mut r = discharging();
    g.bench_function("discharge D=5", |b| b.iter(|| r.advance().unwrap()));
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
