//! Hand-built frames shared by the tests.
#![allow(dead_code)]

use silo_render::{Frame, Grain};

/// Tiny deterministic generator (no dependency, same numbers everywhere).
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Lcg(seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407))
    }
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub fn grain(x: f64, y: f64, vx: f64, vy: f64) -> Grain {
    Grain {
        pos: [x, y],
        vel: [vx, vy],
        omega: 0.0,
        diameter: 1.0,
        contacts: 0,
    }
}

/// Base of the silo as the model lays it: rim grains at W/2 +- (D+1)/2,
/// then outward at spacing 0.5 to the walls.
pub fn base(width: f64, outlet: f64) -> Vec<[f64; 2]> {
    let c = 0.5 * width;
    let rim = 0.5 * (outlet + 1.0);
    let mut out = Vec::new();
    let mut x = c - rim;
    while x >= 0.0 {
        out.push([x, 0.0]);
        x -= 0.5;
    }
    let mut x = c + rim;
    while x <= width {
        out.push([x, 0.0]);
        x += 0.5;
    }
    out.sort_by(|a, b| a[0].total_cmp(&b[0]));
    out
}

/// A silo of width 18 with a hexagonal-ish pile about 35 high over a base
/// with an outlet of width `outlet`, and an arch of touching grains over
/// the outlet. `clogged`: tiny random speeds (1e-8..1e-4 d/tau) and the
/// arch listed; otherwise a flow-like field, fastest near the outlet, and
/// a few grains falling out below the base.
pub fn synthetic_silo(outlet: f64, gravity: f64, clogged: bool, seed: u64) -> Frame {
    let width = 18.0;
    let c = 0.5 * width;
    let mut rng = Lcg::new(seed);
    let fixed = base(width, outlet);
    let mut grains = Vec::new();
    let mut arch = Vec::new();

    // Arch: grains on a half circle resting on the two rims' tops.
    let ra = 0.5 * (outlet + 1.0);
    let n_arch = ((std::f64::consts::PI * ra) / 1.0).floor() as usize + 1;
    for k in 0..n_arch {
        let a = std::f64::consts::PI * (1.0 - k as f64 / (n_arch - 1) as f64);
        arch.push(grains.len());
        grains.push(grain(c + ra * a.cos(), 0.85 + ra * a.sin(), 0.0, 0.0));
    }

    // Hexagonal rows, jittered, skipping the cavity and overlaps.
    let dy = 3f64.sqrt() / 2.0;
    let mut j = 0;
    loop {
        let y = 0.87 + j as f64 * dy;
        if y > 35.0 {
            break;
        }
        let mut x = if j % 2 == 0 { 0.5 } else { 1.0 };
        while x <= width - 0.5 {
            let (gx, gy) = (x + 0.02 * (rng.next() - 0.5), y);
            let r_cav = (gx - c).hypot(gy - 0.85);
            let clash = grains
                .iter()
                .any(|g: &Grain| (g.pos[0] - gx).hypot(g.pos[1] - gy) < 0.98);
            if r_cav > ra + 0.9 && !clash {
                grains.push(grain(gx, gy, 0.0, 0.0));
            }
            x += 1.0;
        }
        j += 1;
    }
    // Velocities.
    let sg = gravity.sqrt();
    for g in grains.iter_mut() {
        if clogged {
            let s = 10f64.powf(-8.0 + 4.0 * rng.next());
            let a = 2.0 * std::f64::consts::PI * rng.next();
            g.vel = [s * a.cos(), s * a.sin()];
        } else {
            let r = (g.pos[0] - c).hypot(g.pos[1]);
            let s = sg * 1.1 * (-r / 5.0).exp();
            g.vel = [-(g.pos[0] - c) / r.max(1.0) * s * 0.3, -s];
            g.omega = 0.5 * (rng.next() - 0.5);
        }
        g.contacts = 2 + (rng.next() * 4.0) as u32;
    }
    if !clogged {
        arch.clear();
        for k in 0..3 {
            let y = -0.4 - 0.5 * k as f64;
            let v = sg * (1.2 + 0.4 * k as f64);
            grains.push(grain(c - 0.6 + 0.6 * k as f64, y, 0.0, -v));
        }
    }
    Frame {
        time_tau: if clogged { 4321.5 } else { 123.25 },
        width,
        outlet,
        gravity,
        grains,
        fixed,
        arch,
    }
}

/// Decodes an 8-bit RGB PNG: (width, height, pixels).
pub fn decode_png(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Colour of the pixel containing the point (x, y) (pixel coordinates).
pub fn pixel(rgb: &[u8], width: u32, p: [f32; 2]) -> [u8; 3] {
    let (x, y) = (p[0].floor() as usize, p[1].floor() as usize);
    let i = 3 * (y * width as usize + x);
    [rgb[i], rgb[i + 1], rgb[i + 2]]
}

/// Largest per-channel difference.
pub fn diff(a: [u8; 3], b: [u8; 3]) -> u8 {
    (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap()
}

/// A small silo (W = 18, D = 3) with the model's base and no pile.
pub fn empty_silo(gravity: f64) -> Frame {
    Frame {
        time_tau: 10.0,
        width: 18.0,
        outlet: 3.0,
        gravity,
        grains: Vec::new(),
        fixed: base(18.0, 3.0),
        arch: Vec::new(),
    }
}

/// `cmd` run to its end with its output captured (stdin closed), killed and
/// the test failed if it runs past `limit`; `Err` if it cannot start (not
/// installed).
pub fn output_within(
    cmd: &mut std::process::Command,
    limit: std::time::Duration,
) -> std::io::Result<std::process::Output> {
    use std::io::Read;
    use std::process::Stdio;
    fn drain<R: Read + Send + 'static>(pipe: Option<R>) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut bytes = vec![];
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut bytes);
            }
            bytes
        })
    }
    let what = format!("{cmd:?}");
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    let (stdout, stderr) = (drain(child.stdout.take()), drain(child.stderr.take()));
    let started = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} hung: still running after {limit:?}, killed");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    Ok(std::process::Output {
        status,
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    })
}
