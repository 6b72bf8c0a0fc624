//! Whole-or-nothing file writes: every output file is written to a temporary file
//! in the same folder, flushed to disk, then renamed over the target, so a reader
//! (or a crash) never sees a half-written file.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically (temporary file in the same folder + rename).
///
/// # Errors
/// [`Error::Io`] naming `path` when the folder does not exist or is not writable, or
/// when writing, syncing or renaming fails. On error the temporary file is removed
/// and any existing file at `path` is left untouched.
///
/// # Example
/// ```
/// let dir = std::env::temp_dir().join(format!("apapf-doc-atomic-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let file = dir.join("plan.json");
/// apapf::io::write_atomic(&file, b"{}").unwrap();
/// assert_eq!(std::fs::read(&file).unwrap(), b"{}");
/// # std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let file_name = path
        .file_name()
        .ok_or_else(|| Error::io(path, "not a file path (no file name)"))?
        .to_string_lossy()
        .into_owned();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let temp =
        dir.join(format!(".{file_name}.tmp-{}-{}", std::process::id(), TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).open(&temp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&temp, path)?;
        Ok(())
    })();
    match result {
        Ok(()) => {
            // Make the rename itself durable where the platform allows it; failure to
            // sync a directory does not undo a completed rename, so it is not an error.
            #[cfg(unix)]
            if let Ok(d) = std::fs::File::open(&dir) {
                let _ = d.sync_all();
            }
            Ok(())
        }
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(Error::io(path, e))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("apapf-atomic-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn replaces_existing_file_and_leaves_no_temporary() {
        let d = temp_dir("replace");
        let f = d.join("out.txt");
        std::fs::write(&f, "old").unwrap();
        write_atomic(&f, b"new contents").unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "new contents");
        let leftovers: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(leftovers.len(), 1, "{leftovers:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn missing_folder_is_an_io_error_naming_the_path() {
        let d = temp_dir("missing");
        let f = d.join("no-such-folder").join("out.txt");
        let e = write_atomic(&f, b"x").unwrap_err();
        assert!(matches!(e, Error::Io { .. }));
        assert!(e.to_string().contains("no-such-folder"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
