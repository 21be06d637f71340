//! Shared settled samples: a case's pack and settle stages run once per distinct
//! soil, in `OUTPUT_DIR/samples/KEY/`, and every case needing that soil sparges it.
//!
//! Owns the sample key (content: the SHA-256 of the configuration sections pack and
//! settle depend on, as `run` compares them, plus [`SAMPLE_MODEL_VERSION`]) and the
//! lock that makes two processes needing the same missing sample at once compute
//! it once: an exclusive `flock` on `samples/KEY.lock`, held while the sample is
//! checked and made. The kernel drops it when its process ends, `kill -9` included,
//! so a lock is never stale; the files themselves are written atomically by the
//! stages, so a killed process leaves the last good checkpoint and nothing torn.

use crate::config::{self, Config, StageName};
use crate::stages::fingerprint::fingerprint;
use crate::stages::pipeline::{run_pipeline_from, StageRun};
use sha2::{Digest, Sha256};
use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The model version a sample key includes: bump it when a change to the program
/// changes what pack or settle compute from the same configuration, so that old
/// samples are no longer shared.
pub const SAMPLE_MODEL_VERSION: &str = concat!("sparge-pipe ", env!("CARGO_PKG_VERSION"), ", sample model 1");

/// The stages a shared sample is made of.
pub fn is_sample_stage(stage: StageName) -> bool {
    matches!(stage, StageName::Pack | StageName::Settle)
}

/// The content key of the soil sample `config` asks for (16 hex digits).
pub fn sample_key(config: &Config) -> String {
    let mut hash = Sha256::new();
    hash.update(SAMPLE_MODEL_VERSION.as_bytes());
    hash.update(fingerprint(config, StageName::Settle).as_bytes());
    let digest = hash.finalize();
    digest.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

/// Where the shared sample of `config` lives under a study's output directory.
pub fn sample_dir(output_dir: &Path, config: &Config) -> PathBuf {
    output_dir.join("samples").join(sample_key(config))
}

/// An exclusive lock on a file, released when dropped (or when the process ends).
pub struct Lock {
    file: File,
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = self.file.unlock();
    }
}

fn open_lock_file(path: &Path) -> anyhow::Result<File> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    Ok(OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(path)?)
}

/// Takes the lock at `path` if no other process holds it.
pub fn try_lock(path: &Path) -> anyhow::Result<Option<Lock>> {
    let file = open_lock_file(path)?;
    match file.try_lock() {
        Ok(()) => Ok(Some(Lock { file })),
        Err(TryLockError::WouldBlock) => Ok(None),
        Err(TryLockError::Error(e)) => Err(anyhow::anyhow!("locking {}: {e}", path.display())),
    }
}

/// Takes the lock at `path`, waiting for another holder; `waiting` is called once
/// before a wait.
pub fn lock(path: &Path, waiting: &mut dyn FnMut()) -> anyhow::Result<Lock> {
    if let Some(lock) = try_lock(path)? {
        return Ok(lock);
    }
    waiting();
    let file = open_lock_file(path)?;
    file.lock()
        .map_err(|e| anyhow::anyhow!("locking {}: {e}", path.display()))?;
    Ok(Lock { file })
}

/// True when another process holds the lock at `path`.
pub fn is_locked(path: &Path) -> bool {
    path.exists() && matches!(try_lock(path), Ok(None))
}

/// Makes (or finds up to date) the shared sample `config` asks for, under its
/// lock; returns the sample directory and what each stage did. `config`'s stages
/// are narrowed to the sample's; a stage running at `deadline` pauses.
pub fn ensure_sample(
    output_dir: &Path,
    config: &Config,
    deadline: Option<Instant>,
    report: &mut dyn FnMut(&StageRun),
    waiting: &mut dyn FnMut(&Path),
) -> anyhow::Result<(PathBuf, Vec<StageRun>)> {
    let dir = sample_dir(output_dir, config);
    let lock_path = dir.with_extension("lock");
    let _lock = lock(&lock_path, &mut || waiting(&dir))?;
    let mut sample = config.clone();
    sample.output.stages.retain(|&s| is_sample_stage(s));
    sample.output.dir = dir.display().to_string();
    std::fs::create_dir_all(&dir)?;
    let yaml = config::to_yaml(&sample);
    let config_path = dir.join("config.yaml");
    if std::fs::read_to_string(&config_path).ok().as_deref() != Some(yaml.as_str()) {
        write_atomically(&config_path, &yaml)?;
    }
    let runs = run_pipeline_from(&sample, &dir, None, true, deadline, report)?;
    Ok((dir, runs))
}

/// Writes `text` to `path` through a temporary name and a rename.
pub fn write_atomically(path: &Path, text: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension(format!("tmp.{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_follows_the_soil_and_not_the_sparging() {
        let base = Config::default();
        let mut sparge = base.clone();
        sparge.sparge.injection_interval_s *= 2.0;
        sparge.output.dir = "elsewhere".into();
        assert_eq!(sample_key(&base), sample_key(&sparge));
        let mut seed = base.clone();
        seed.seed += 1;
        assert_ne!(sample_key(&base), sample_key(&seed));
        let mut settle = base.clone();
        settle.settle.ratio_limit = 1e-4;
        assert_ne!(sample_key(&base), sample_key(&settle));
        assert_eq!(sample_key(&base).len(), 16);
    }

    #[test]
    fn a_held_lock_is_seen_and_released_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.lock");
        let held = try_lock(&path).unwrap().expect("free");
        // flock locks belong to the open file: a second open in this process conflicts too.
        assert!(try_lock(&path).unwrap().is_none());
        assert!(is_locked(&path));
        drop(held);
        assert!(!is_locked(&path));
    }
}
