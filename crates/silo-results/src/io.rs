//! How result files are written: atomically, so that a kill at any moment
//! leaves the old file or the new one, never a torn one; and the provenance
//! of a folder.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` atomically: a temporary file beside it, fsync,
/// rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("cannot write {}", path.display()))
}

/// Who wrote a folder: the program's version and the commit it was built
/// from.
#[derive(Clone, Copy, Debug)]
pub struct Provenance {
    pub version: &'static str,
    pub commit: &'static str,
}

/// Append this run to `provenance.json` in `dir` (a list, one entry
/// per run: version, commit, command line, start time).
pub fn append_provenance(dir: &Path, who: Provenance) -> Result<()> {
    let path = dir.join(crate::layout::PROVENANCE_FILE);
    let mut runs: Vec<serde_json::Value> = std::fs::read(&path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or_default();
    runs.push(serde_json::json!({
        "silo_version": who.version,
        "git_commit": who.commit,
        "command": std::env::args().collect::<Vec<_>>(),
        "started_unix_s": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
    }));
    write_atomic(
        &path,
        (serde_json::to_string_pretty(&runs)? + "\n").as_bytes(),
    )
}

/// Write `value` as pretty JSON, atomically, with a final newline.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    write_atomic(
        path,
        (serde_json::to_string_pretty(value)? + "\n").as_bytes(),
    )
}
