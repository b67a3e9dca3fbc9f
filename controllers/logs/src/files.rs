//! Files a command writes: temporary names unique per host, process and file, atomic
//! renames, partial files removed on errors, panics and SIGINT/SIGTERM, and outputs that
//! must not be one of the command's inputs.
//!
//! Every file omnitwin writes is written under a temporary name first and renamed into
//! place when complete, so a reader (or a second process sharing the folder) never sees a
//! half-written file under its final name. The temporary files alive in this process are
//! registered here, so that an interrupted command removes them instead of leaving
//! gigabytes of `*.partial` behind.

use std::collections::BTreeSet;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};

/// The temporary files of this process that are not yet complete.
fn live() -> &'static Mutex<BTreeSet<PathBuf>> {
    static LIVE: OnceLock<Mutex<BTreeSet<PathBuf>>> = OnceLock::new();
    LIVE.get_or_init(|| Mutex::new(BTreeSet::new()))
}

fn lock_live() -> std::sync::MutexGuard<'static, BTreeSet<PathBuf>> {
    live().lock().unwrap_or_else(|p| p.into_inner())
}

/// This machine's host name, as the kernel has it (`unknown-host` when unreadable); part
/// of every temporary name so that processes on several hosts of one shared folder (a
/// cluster file system) never pick the same name.
pub fn host_name() -> &'static str {
    static HOST: OnceLock<String> = OnceLock::new();
    HOST.get_or_init(|| {
        let raw = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
        let clean: String = raw
            .trim()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' })
            .collect();
        if clean.is_empty() { "unknown-host".into() } else { clean }
    })
}

/// `<dir>/<name>.<host>-<pid>-<n>.partial`: a temporary name no other file, thread,
/// process or host writing beside `path` uses.
pub fn partial_name(path: &Path) -> PathBuf {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let name = path.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy());
    path.with_file_name(format!("{name}.{}-{}-{n}.partial", host_name(), std::process::id()))
}

/// A file being written under a temporary name: [`PartialFile::commit`] renames it to its
/// final name; dropping it uncommitted (an error, a panic) removes it.
#[derive(Debug)]
pub struct PartialFile {
    partial: PathBuf,
    path: PathBuf,
    committed: bool,
}

impl PartialFile {
    /// Reserves a temporary name beside `path` (nothing is created yet).
    pub fn new(path: &Path) -> Self {
        let partial = partial_name(path);
        lock_live().insert(partial.clone());
        Self {
            partial,
            path: path.to_path_buf(),
            committed: false,
        }
    }

    /// Where to write the contents.
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// The final name.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Moves the complete file to its final name (atomically, replacing an older one).
    pub fn commit(mut self) -> io::Result<PathBuf> {
        std::fs::rename(&self.partial, &self.path)?;
        self.committed = true;
        lock_live().remove(&self.partial);
        Ok(std::mem::take(&mut self.path))
    }
}

impl Drop for PartialFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
            lock_live().remove(&self.partial);
        }
    }
}

/// Writes `bytes` to `path` through a temporary file of its own and a rename, so that
/// readers see the old file or the new one, never a part.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let file = PartialFile::new(path);
    std::fs::write(file.partial(), bytes)?;
    file.commit().map(drop)
}

/// Creates `path` with `bytes` only if no file of that name exists, atomically (several
/// processes may race; exactly one creates it). `Ok(false)` when it existed already.
pub fn create_atomically(path: &Path, bytes: &[u8]) -> io::Result<bool> {
    let file = PartialFile::new(path);
    std::fs::write(file.partial(), bytes)?;
    // A hard link fails if the name exists: the atomic create-if-absent that a rename is not.
    match std::fs::hard_link(file.partial(), path) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(e),
    }
}

/// The contents of the text file at `path`, refused (not read on) when it holds more
/// than `max_bytes`: a user's file is read whole, and `/dev/zero` or a runaway log
/// must not take the machine's memory with it.
pub fn read_capped(path: &Path, max_bytes: u64) -> io::Result<String> {
    let bytes = read_bytes_capped(path, max_bytes)?;
    String::from_utf8(bytes).map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8 text"))
}

/// The bytes of the file at `path`, refused when it holds more than `max_bytes`.
pub fn read_bytes_capped(path: &Path, max_bytes: u64) -> io::Result<Vec<u8>> {
    use std::io::Read;
    let file = std::fs::File::open(path)?;
    if file.metadata()?.is_dir() {
        return Err(io::Error::new(io::ErrorKind::IsADirectory, "is a folder, not a file"));
    }
    let mut bytes = Vec::new();
    file.take(max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!(
                "larger than {} MB, more than a file of this kind holds",
                max_bytes.div_ceil(1 << 20)
            ),
        ));
    }
    Ok(bytes)
}

/// Opens (creating it empty if missing) a file that is only ever locked, never read:
/// `File::lock` and `try_lock` on it coordinate processes, on one host or over a network
/// file system, and the lock dies with its process.
pub fn lock_file(path: &Path) -> io::Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(path)
}

/// Removes every temporary file of this process that is not complete (on a signal).
pub fn remove_partial_files() {
    let mut live = lock_live();
    for p in live.iter() {
        let _ = std::fs::remove_file(p);
    }
    live.clear();
}

/// On SIGINT, SIGTERM or SIGHUP: removes this process's partial files and exits with
/// 128 + the signal's number, as a shell reports a killed command. Complete files are
/// left as they are, so an interrupted run leaves the previous run of its folder intact.
pub fn clean_up_on_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            remove_partial_files();
            eprintln!("\ninterrupted (signal {sig}): partial files removed, complete files kept");
            std::process::exit(128 + sig);
        }
    });
}

/// Removes the temporary files in `dir` left by processes of this host that no longer
/// run (a `SIGKILL`, a power cut): their names say the host and process. Files of live
/// processes, and of other hosts, are left alone.
pub fn remove_orphaned_partials(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mine = format!(".{}-", host_name());
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".partial") else {
            continue;
        };
        let Some(at) = stem.rfind(&mine) else { continue };
        let pid = stem[at + mine.len()..]
            .split('-')
            .next()
            .and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The error when an output path names one of the inputs.
#[derive(Debug, thiserror::Error)]
#[error("{output}: is also an input ({flag} would overwrite it); write to another file")]
pub struct OutputIsInput {
    /// The output as given.
    pub output: PathBuf,
    /// The option that named it.
    pub flag: String,
}

/// Refuses an output path that is (or, as a folder, contains) one of `inputs`: compared
/// as canonical paths, so `./a.png`, `a.png` and a symbolic link to it are all caught.
pub fn refuse_output_over_inputs(output: &Path, flag: &str, inputs: &[&Path]) -> Result<(), OutputIsInput> {
    let Some(out) = canonical_even_if_absent(output) else {
        return Ok(());
    };
    for input in inputs {
        let Ok(inp) = input.canonicalize() else { continue };
        if inp == out {
            return Err(OutputIsInput {
                output: output.to_path_buf(),
                flag: flag.into(),
            });
        }
    }
    Ok(())
}

/// The canonical form of `path`, or of its folder joined with its name when the file does
/// not exist yet.
fn canonical_even_if_absent(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(parent.canonicalize().ok()?.join(path.file_name()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: `/dev/zero` as a scene or configuration was read until memory ran out.
    #[test]
    fn a_file_larger_than_its_cap_is_refused_without_reading_it_all() {
        let e = read_capped(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("larger than 1 MB"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        assert!(read_capped(dir.path(), 10).unwrap_err().to_string().contains("folder"));
        let f = dir.path().join("a.txt");
        std::fs::write(&f, "0123456789").unwrap();
        assert_eq!(read_capped(&f, 10).unwrap(), "0123456789");
        assert!(read_capped(&f, 9).is_err());
    }

    #[test]
    fn two_partial_names_of_one_file_differ_and_name_host_and_process() {
        let a = partial_name(Path::new("/x/sweep.json"));
        let b = partial_name(Path::new("/x/sweep.json"));
        assert_ne!(a, b);
        let s = a.to_string_lossy();
        assert!(
            s.contains(&std::process::id().to_string()) && s.contains(host_name()),
            "{s}"
        );
        assert!(s.starts_with("/x/sweep.json.") && s.ends_with(".partial"), "{s}");
    }

    #[test]
    fn a_dropped_partial_file_is_removed_and_a_committed_one_kept() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.csv");
        let f = PartialFile::new(&path);
        std::fs::write(f.partial(), b"half").unwrap();
        let partial = f.partial().to_path_buf();
        drop(f);
        assert!(!partial.exists() && !path.exists());
        write_atomically(&path, b"whole").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"whole");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn partial_files_of_dead_processes_are_removed_and_others_kept() {
        let dir = tempfile::tempdir().unwrap();
        let host = host_name();
        // pid 0 never names a live process of ours; our own pid is alive.
        let dead = dir.path().join(format!("poses.csv.{host}-0-3.partial"));
        let alive = dir
            .path()
            .join(format!("poses.csv.{host}-{}-4.partial", std::process::id()));
        let other_host = dir.path().join("poses.csv.elsewhere-0-1.partial");
        let kept = dir.path().join("poses.csv");
        for p in [&dead, &alive, &other_host, &kept] {
            std::fs::write(p, b"x").unwrap();
        }
        remove_orphaned_partials(dir.path());
        assert!(!dead.exists());
        assert!(alive.exists() && other_host.exists() && kept.exists());
    }

    #[test]
    fn create_atomically_creates_once() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.json");
        assert!(create_atomically(&path, b"first").unwrap());
        assert!(!create_atomically(&path, b"second").unwrap());
        assert_eq!(std::fs::read(&path).unwrap(), b"first");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary file left"
        );
    }

    #[test]
    fn an_output_that_is_an_input_is_refused_however_spelt() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("f0.png");
        std::fs::write(&input, b"png").unwrap();
        let spelt = dir.path().join(".").join("f0.png");
        let e = refuse_output_over_inputs(&spelt, "--out", &[&input]).unwrap_err();
        assert!(e.to_string().contains("is also an input"), "{e}");
        let link = dir.path().join("link.png");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        assert!(refuse_output_over_inputs(&link, "--out", &[&input]).is_err());
        let other = dir.path().join("out.jsonl");
        assert!(refuse_output_over_inputs(&other, "--out", &[&input]).is_ok());
    }
}
