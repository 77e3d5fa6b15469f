//! ParaView output: VTK XML PolyData (`.vtp`, ASCII) per frame and a `.pvd`
//! collection that plays them as a time series.
//!
//! Points are the grain centres (z = 0), mobile grains first (point i is
//! `grains[i]`), then the fixed base grains. Point data: `radius`,
//! `velocity` (3 components, z = 0), `angular_velocity` (z), `speed`,
//! `contacts` (Int32; 0 for fixed grains), `fixed` (UInt8, 1 for base
//! grains), `arch` (UInt8, 1 for arch grains) and `id` (Int32, index in
//! `grains` or in `fixed`). One vertex cell per point, so ParaView shows
//! them; use the Glyph filter (sphere, scale by `radius`, factor 2) for
//! disks. Field data: `TimeValue`, `silo_width`, `outlet`, `gravity`.
//! Floats are written with Rust's shortest round-trip formatting, so they
//! read back bit for bit.

use crate::frame::{Frame, FIXED_DIAMETER};
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes one frame as a `.vtp` file.
pub fn write_vtp(frame: &Frame, path: &Path) -> Result<()> {
    write_atomic(path, &vtp_string(frame))
}

/// The `.vtp` document of one frame.
pub fn vtp_string(frame: &Frame) -> String {
    let nm = frame.grains.len();
    let n = nm + frame.fixed.len();
    let mut s = String::with_capacity(200 * n + 2000);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n",
    );
    s.push_str("<FieldData>\n");
    for (name, v) in [
        ("TimeValue", frame.time_tau),
        ("silo_width", frame.width),
        ("outlet", frame.outlet),
        ("gravity", frame.gravity),
    ] {
        let _ = writeln!(
            s,
            "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
            num(v)
        );
    }
    s.push_str("</FieldData>\n");
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );

    s.push_str("<PointData Scalars=\"speed\" Vectors=\"velocity\">\n");
    let fixed_r = 0.5 * FIXED_DIAMETER;
    array(&mut s, "Float64", "radius", 1, |o| {
        for g in &frame.grains {
            push(o, num(0.5 * g.diameter));
        }
        for _ in &frame.fixed {
            push(o, num(fixed_r));
        }
    });
    array(&mut s, "Float64", "velocity", 3, |o| {
        for g in &frame.grains {
            push(o, format!("{} {} 0", num(g.vel[0]), num(g.vel[1])));
        }
        for _ in &frame.fixed {
            push(o, "0 0 0".into());
        }
    });
    array(&mut s, "Float64", "angular_velocity", 1, |o| {
        for g in &frame.grains {
            push(o, num(g.omega));
        }
        for _ in &frame.fixed {
            push(o, "0".into());
        }
    });
    array(&mut s, "Float64", "speed", 1, |o| {
        for g in &frame.grains {
            push(o, num(g.speed()));
        }
        for _ in &frame.fixed {
            push(o, "0".into());
        }
    });
    array(&mut s, "Int32", "contacts", 1, |o| {
        for g in &frame.grains {
            push(o, g.contacts.min(i32::MAX as u32).to_string());
        }
        for _ in &frame.fixed {
            push(o, "0".into());
        }
    });
    array(&mut s, "UInt8", "fixed", 1, |o| {
        for _ in &frame.grains {
            push(o, "0".into());
        }
        for _ in &frame.fixed {
            push(o, "1".into());
        }
    });
    array(&mut s, "UInt8", "arch", 1, |o| {
        for i in 0..nm {
            push(o, if frame.in_arch(i) { "1" } else { "0" }.into());
        }
        for _ in &frame.fixed {
            push(o, "0".into());
        }
    });
    array(&mut s, "Int32", "id", 1, |o| {
        for i in 0..nm {
            push(o, i.to_string());
        }
        for i in 0..frame.fixed.len() {
            push(o, i.to_string());
        }
    });
    s.push_str("</PointData>\n");

    s.push_str("<Points>\n");
    array(&mut s, "Float64", "Points", 3, |o| {
        for g in &frame.grains {
            push(o, format!("{} {} 0", num(g.pos[0]), num(g.pos[1])));
        }
        for p in &frame.fixed {
            push(o, format!("{} {} 0", num(p[0]), num(p[1])));
        }
    });
    s.push_str("</Points>\n");

    s.push_str("<Verts>\n");
    array(&mut s, "Int32", "connectivity", 1, |o| {
        for i in 0..n {
            push(o, i.to_string());
        }
    });
    array(&mut s, "Int32", "offsets", 1, |o| {
        for i in 1..=n {
            push(o, i.to_string());
        }
    });
    s.push_str("</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    s
}

/// Shortest round-trip float ("1.25e-7", "0e0"): exact when read back, and
/// never the hundreds of digits `{}` gives for tiny numbers.
fn num(v: f64) -> String {
    format!("{v:e}")
}

fn push(o: &mut String, v: String) {
    o.push_str(&v);
    o.push('\n');
}

fn array(s: &mut String, ty: &str, name: &str, comps: usize, fill: impl FnOnce(&mut String)) {
    let _ = writeln!(
        s,
        "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">"
    );
    fill(s);
    s.push_str("</DataArray>\n");
}

/// Writes via a temporary file and a rename, so a reader (or a run that
/// stops) never sees a half-written file.
fn write_atomic(path: &Path, text: &str) -> Result<()> {
    silo_results::io::write_atomic(path, text.as_bytes())
}

/// A `.pvd` collection (ParaView time series), rewritten after every
/// entry so that it is valid at any moment of a run.
pub struct PvdWriter {
    path: PathBuf,
    dir: PathBuf,
    stem: String,
    entries: Vec<(f64, String)>,
}

impl PvdWriter {
    /// Starts a collection at `path` (e.g. `out/movie.pvd`), creating its
    /// folder and writing an empty collection.
    pub fn new(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "frame".into());
        let w = PvdWriter {
            path,
            dir,
            stem,
            entries: Vec::new(),
        };
        w.write()?;
        Ok(w)
    }

    /// Adds a data file at simulated time `time` (tau) and rewrites the
    /// collection. A file inside the collection's folder is referenced
    /// relative to it (the folder can be moved); others as given.
    pub fn add(&mut self, time: f64, file: &Path) -> Result<()> {
        let name = match file.strip_prefix(&self.dir) {
            Ok(rel) if !self.dir.as_os_str().is_empty() => rel.to_path_buf(),
            _ => file.to_path_buf(),
        };
        self.entries
            .push((time, name.to_string_lossy().replace('\\', "/")));
        self.write()
    }

    /// Writes `frame` as `<stem>_<NNNNNN>.vtp` beside the collection and adds
    /// it at `frame.time_tau`. Returns the file's path.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<PathBuf> {
        let file = self
            .dir
            .join(format!("{}_{:06}.vtp", self.stem, self.entries.len()));
        write_vtp(frame, &file)?;
        self.add(frame.time_tau, &file)?;
        Ok(file)
    }

    /// The (time, file) entries so far.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Path of the `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&self) -> Result<()> {
        let mut s = String::new();
        s.push_str("<?xml version=\"1.0\"?>\n");
        s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n");
        for (t, f) in &self.entries {
            let _ = writeln!(
                s,
                "<DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
                num(*t),
                xml_attr(f)
            );
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        write_atomic(&self.path, &s)
    }
}

fn xml_attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
