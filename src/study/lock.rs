//! The lock of each series of a sweep, `DIR/tasks/locks/<series>.lock`
//! (flock; named after the series' folder, so that it names the same
//! series when the plan is extended): held while a process prepares or runs
//! the series, so that two sweeps on one folder (two local ones, or a local
//! one and a SLURM task) never run the same series at once, and so that
//! `silo sweep status` can tell a running series from an interrupted one. The holder writes who it is
//! (pid, host, since when) into the file and empties it when it lets go;
//! the file is never removed (removing a lock file while another process
//! waits on it would let two processes hold "the" lock).

use super::slurm::{hostname, unix_now, TASKS_DIR};
use anyhow::{Context, Result};
use std::fs::{File, TryLockError};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How long a process waits for a lock before it takes the series as busy:
/// `silo sweep status` holds each lock for an instant to test it.
const PATIENCE: Duration = Duration::from_secs(3);

/// The lock file of the series in `folder` (relative to the sweep folder
/// `dir`, as `series/D3_G0.1`).
pub(crate) fn lock_path(dir: &Path, folder: &str) -> PathBuf {
    dir.join(TASKS_DIR)
        .join("locks")
        .join(format!("{folder}.lock"))
}

/// Who holds a series' lock, as the holder wrote it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Holder {
    pub pid: u32,
    pub host: String,
    /// Unix seconds.
    pub since: u64,
}

/// A held lock: released (and its holder's line erased) when dropped.
#[must_use = "the lock is released when this is dropped"]
pub(crate) struct SeriesLock(File);

impl Drop for SeriesLock {
    fn drop(&mut self) {
        // Before the file closes, which releases the lock.
        let _ = self.0.set_len(0);
    }
}

/// Takes the lock of the series in `folder` (held until the returned lock is
/// dropped), writing this process into it. `Ok(None)`: another process
/// holds it. Where the filesystem cannot lock, warns (once per call, naming
/// `who`) and goes on without the lock, as before locks existed.
pub(crate) fn take(dir: &Path, folder: &str, who: &str) -> Result<Option<SeriesLock>> {
    let path = lock_path(dir, folder);
    let parent = path.parent().expect("a lock file has a folder");
    std::fs::create_dir_all(parent)
        .with_context(|| format!("cannot create {}", parent.display()))?;
    let mut file = File::options()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    let deadline = Instant::now() + PATIENCE;
    loop {
        match file.try_lock() {
            Ok(()) => break,
            Err(TryLockError::WouldBlock) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(50))
            }
            Err(TryLockError::WouldBlock) => return Ok(None),
            Err(TryLockError::Error(e)) => {
                eprintln!(
                    "{who}: warning: cannot lock {} ({e}): going on without the lock",
                    path.display()
                );
                return Ok(Some(SeriesLock(file)));
            }
        }
    }
    // Who holds it, for `silo sweep status` (best effort: the lock is what
    // keeps others off, not this text).
    let text = format!("{} {} {}\n", std::process::id(), hostname(), unix_now());
    let _ = file
        .set_len(0)
        .and_then(|_| file.write_all(text.as_bytes()));
    Ok(Some(SeriesLock(file)))
}

/// Who holds the lock of the series in `folder` now, if anyone (`None` also where
/// there is no lock file or the filesystem cannot lock). A holder that
/// wrote nothing (an older SLURM task) reads as pid 0 on an unknown host.
pub(crate) fn holder(dir: &Path, folder: &str) -> Option<Holder> {
    let mut file = File::open(lock_path(dir, folder)).ok()?;
    match file.try_lock_shared() {
        Err(TryLockError::WouldBlock) => {}
        // Free (or not lockable): released at once when `file` drops.
        _ => return None,
    }
    let mut text = String::new();
    let _ = file.read_to_string(&mut text);
    let mut words = text.split_whitespace();
    let mut next = || words.next().unwrap_or_default().to_string();
    let (pid, host, since) = (next(), next(), next());
    Some(Holder {
        pid: pid.parse().unwrap_or(0),
        host: if host.is_empty() {
            "an unknown host".into()
        } else {
            host
        },
        since: since.parse().unwrap_or(0),
    })
}

/// A running sweep's mark, for `silo sweep status`: a shared lock on a
/// file, so that several holders may share one and status can test it.
/// Released when dropped.
#[must_use = "the mark is released when this is dropped"]
pub(crate) struct Mark(#[allow(dead_code)] File);

/// Marks `path`. Best effort (`None` where the filesystem cannot lock):
/// a mark only informs status.
fn mark(path: &Path) -> Option<Mark> {
    std::fs::create_dir_all(path.parent()?).ok()?;
    let file = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(path)
        .ok()?;
    // Blocking: status holds the lock exclusively for an instant only.
    file.lock_shared().ok()?;
    Some(Mark(file))
}

/// Whether some running process marks `path`.
fn is_marked(path: &Path) -> bool {
    match File::open(path) {
        Ok(f) => matches!(f.try_lock(), Err(TryLockError::WouldBlock)),
        Err(_) => false,
    }
}

/// The mark of a series that a running sweep holds back with `--hold`,
/// `DIR/tasks/holds/<series>.hold`; several sweeps may hold one series.
fn hold_path(dir: &Path, folder: &str) -> PathBuf {
    dir.join(TASKS_DIR)
        .join("holds")
        .join(format!("{folder}.hold"))
}

/// Marks the series in `folder` as held back by this process.
pub(crate) fn mark_held(dir: &Path, folder: &str) -> Option<Mark> {
    mark(&hold_path(dir, folder))
}

/// Whether a running sweep holds the series in `folder` back.
pub(crate) fn is_held(dir: &Path, folder: &str) -> bool {
    is_marked(&hold_path(dir, folder))
}

/// The mark of a fill of a series that waits for a core,
/// `DIR/tasks/waiting/<series>/replica-NNN.wait`: held from the fill's
/// queueing to its start, so that status can tell a series whose fills
/// wait behind those of earlier series.
fn wait_path(dir: &Path, folder: &str, replica: u32) -> PathBuf {
    dir.join(TASKS_DIR)
        .join("waiting")
        .join(folder)
        .join(format!("replica-{replica:03}.wait"))
}

/// Marks fill `replica` of the series in `folder` as waiting for a core.
pub(crate) fn mark_waiting(dir: &Path, folder: &str, replica: u32) -> Option<Mark> {
    mark(&wait_path(dir, folder, replica))
}

/// How many of the first `replicas` fills of the series in `folder` a
/// running sweep marks as waiting for a core.
pub(crate) fn waiting_fills(dir: &Path, folder: &str, replicas: u32) -> u32 {
    (0..replicas)
        .filter(|&k| is_marked(&wait_path(dir, folder, k)))
        .count() as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_lock_is_refused_to_a_second_taker_and_names_its_holder_until_released() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        assert_eq!(holder(dir, "series/a/D3_G1"), None, "no lock file yet");
        let held = take(dir, "series/a/D3_G1", "test").unwrap().expect("free");
        let h = holder(dir, "series/a/D3_G1").expect("held");
        assert_eq!((h.pid, h.host), (std::process::id(), hostname()));
        assert!(h.since > 0);
        // Another open file description is another taker, as another process.
        assert!(
            take(dir, "series/a/D3_G1", "test").unwrap().is_none(),
            "taken twice"
        );
        assert!(
            take(dir, "series/b/D3_G1", "test").unwrap().is_some(),
            "another series is free"
        );
        drop(held);
        assert_eq!(holder(dir, "series/a/D3_G1"), None, "released");
        let left = std::fs::read(lock_path(dir, "series/a/D3_G1")).unwrap();
        assert!(left.is_empty(), "the holder's line is erased: {left:?}");
        assert!(
            take(dir, "series/a/D3_G1", "test").unwrap().is_some(),
            "free again"
        );
    }

    #[test]
    fn a_series_is_held_while_any_sweep_marks_it_and_no_longer_after() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        assert!(!is_held(dir, "series/D3_G1"), "no mark yet");
        let one = mark_held(dir, "series/D3_G1").expect("marked");
        let two = mark_held(dir, "series/D3_G1").expect("two sweeps may hold one series");
        assert!(is_held(dir, "series/D3_G1"));
        assert!(!is_held(dir, "series/D4_G1"), "another series");
        drop(one);
        assert!(
            is_held(dir, "series/D3_G1"),
            "the other sweep still holds it"
        );
        drop(two);
        assert!(!is_held(dir, "series/D3_G1"), "released");
    }

    #[test]
    fn a_fill_waits_while_marked_and_no_longer_after() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        assert_eq!(waiting_fills(dir, "series/D3_G1", 4), 0, "no mark yet");
        let one = mark_waiting(dir, "series/D3_G1", 1).expect("marked");
        let three = mark_waiting(dir, "series/D3_G1", 3).expect("marked");
        assert_eq!(waiting_fills(dir, "series/D3_G1", 4), 2);
        assert_eq!(waiting_fills(dir, "series/D3_G1", 2), 1, "fill 3 is beyond");
        assert_eq!(waiting_fills(dir, "series/D4_G1", 4), 0, "another series");
        drop(one);
        assert_eq!(
            waiting_fills(dir, "series/D3_G1", 4),
            1,
            "fill 1 took a core"
        );
        drop(three);
        assert_eq!(waiting_fills(dir, "series/D3_G1", 4), 0, "released");
    }
}
