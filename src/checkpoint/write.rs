//! Writing a checkpoint: validation (finite values, consistent arrays), the HDF5
//! layout, and the atomic replace (temporary name, fsync, rename, fsync of the
//! directory) so that a crash never leaves a half-written file under the real name.

use super::checksum::{Digests, Element};
use super::layout as l;
use super::space::Needed;
use super::{Checkpoint, CheckpointError, SCHEMA_VERSION};
use crate::math::Vec3;
use crate::physics::contact_law::{ContactHistory, HistoryField};
use crate::scene::{Wall, WallShape};
use hdf5::types::VarLenUnicode;
use hdf5::{Group, H5Type, Location};
use ndarray::{Array2, ArrayView, Dimension};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Arrays with at least this many rows are chunked and gzip-compressed; smaller
/// ones are stored contiguous (compression would not pay for its overhead).
const COMPRESS_MIN_ROWS: usize = 4096;
/// Rows per chunk of a compressed array.
const CHUNK_ROWS: usize = 16384;
/// gzip level: 4 is most of the gain of 9 for a fraction of the time.
const GZIP_LEVEL: u8 = 4;

/// Writes `ckpt` to `path` atomically. An existing `path` is replaced only when
/// `force` is set. Nothing is written when the checkpoint holds a non-finite value.
pub fn write(path: &Path, ckpt: &Checkpoint, force: bool) -> Result<(), CheckpointError> {
    write_with(path, ckpt, force, |_, _| Ok(()))
}

/// Like [`write`], and then lets the caller add its own groups to the same file
/// (`extra` runs after the checkpoint layout is written, before the file is
/// closed), entering every dataset it writes in the checksum's `Digests`. The names of the layout (`particles`, `contacts`, `walls`, `rng`,
/// `provenance`, `measurements`) are taken. An error from `extra` aborts the
/// write and removes the temporary file.
pub fn write_with(
    path: &Path,
    ckpt: &Checkpoint,
    force: bool,
    extra: impl FnOnce(&hdf5::File, &mut Digests) -> hdf5::Result<()>,
) -> Result<(), CheckpointError> {
    write_inner(path, ckpt, force, extra, false).map(|_| ())
}

/// Like [`write_with`], and returns the written file open for reading, with the
/// checksum entries of its datasets: opened before it took its name, so it is the
/// file this process wrote even if the name is removed or taken by another file
/// afterwards (a sparge run copies its earlier snapshots from it, issue 15, and
/// checks them against these entries). With the file, its [`Stamp`] as written
/// (before it took its name), to tell later whether anything wrote into it since.
pub fn write_with_held(
    path: &Path,
    ckpt: &Checkpoint,
    force: bool,
    extra: impl FnOnce(&hdf5::File, &mut Digests) -> hdf5::Result<()>,
) -> Result<(hdf5::File, Stamp, Digests), CheckpointError> {
    let (held, sums) = write_inner(path, ckpt, force, extra, true)?;
    let (file, stamp) = held.expect("held on request");
    Ok((file, stamp, sums))
}

/// A file's length and modification time when this process wrote (or read) it,
/// with a descriptor of it kept open: it is the same file however its name is
/// removed or taken, and a write into it (`cp other.h5 NAME` onto the live file
/// rewrites it in place) changes them.
#[derive(Clone, Debug)]
pub struct Stamp {
    file: std::sync::Arc<std::fs::File>,
    len: u64,
    modified: std::time::SystemTime,
}

impl Stamp {
    /// The stamp of the file at `path` now.
    pub fn of(path: &Path) -> std::io::Result<Stamp> {
        let file = std::fs::File::open(path)?;
        let m = file.metadata()?;
        Ok(Stamp {
            len: m.len(),
            modified: m.modified()?,
            file: std::sync::Arc::new(file),
        })
    }

    /// Whether the file was written since the stamp was taken (its length or
    /// modification time differ).
    pub fn changed(&self) -> std::io::Result<bool> {
        let m = self.file.metadata()?;
        Ok(m.len() != self.len || m.modified()? != self.modified)
    }
}

fn write_inner(
    path: &Path,
    ckpt: &Checkpoint,
    force: bool,
    extra: impl FnOnce(&hdf5::File, &mut Digests) -> hdf5::Result<()>,
    hold: bool,
) -> Result<(Option<(hdf5::File, Stamp)>, Digests), CheckpointError> {
    validate(ckpt).map_err(|e| e.at(path))?;
    if !force && path.exists() {
        return Err(CheckpointError::Exists {
            path: path.to_path_buf(),
        });
    }
    let needed = super::space::estimate_bytes(path, ckpt.state.particles.len(), ckpt.contacts.pairs.len());
    let no_space = |free: u64, needed: Needed| CheckpointError::NoSpace {
        path: path.to_path_buf(),
        device: super::space::device_of(parent_dir(path)),
        free,
        needed,
        last_good: super::space::last_good(path),
    };
    if let Some(free) = super::space::free_bytes(parent_dir(path)).filter(|&f| f < needed) {
        return Err(no_space(free, Needed::About(needed)));
    }
    let temp = TempFile::new(path)?;
    let temp_path = temp.path.as_path();
    // A failure of HDF5 on a full file system is reported as that, in one line.
    let hdf5_err = |action: &str| {
        let action = action.to_string();
        move |cause| match super::space::free_bytes(parent_dir(path)) {
            Some(free) if free < 64 * 1024 => {
                let written = super::space::allocated_bytes(temp_path);
                no_space(free, Needed::after_failed_write(needed, written))
            }
            _ => CheckpointError::Hdf5 {
                path: path.to_path_buf(),
                action,
                cause,
            },
        }
    };
    // The checksum comes from the values as written: the file is not read back.
    let mut sums = Digests::default();
    {
        let file = hdf5::File::create(&temp.path).map_err(hdf5_err("creating the file"))?;
        write_layout(&file, ckpt, &mut sums).map_err(hdf5_err("writing the checkpoint layout"))?;
        extra(&file, &mut sums).map_err(hdf5_err("writing the stage's extra groups"))?;
        str_attr(&file, super::checksum::CHECKSUM_ATTR, &sums.checksum())
            .map_err(hdf5_err("recording the checksum of the datasets"))?;
        file.flush().map_err(hdf5_err("flushing"))?;
        file.close().map_err(hdf5_err("closing"))?;
    }
    let io_err = |p: &Path, action| {
        let p = p.to_path_buf();
        move |cause| CheckpointError::Io {
            path: p,
            action,
            cause,
        }
    };
    std::fs::File::open(&temp.path)
        .and_then(|f| f.sync_all())
        .map_err(io_err(&temp.path, "syncing the temporary file"))?;
    let held = if hold {
        let file = hdf5::File::open(&temp.path).map_err(hdf5_err("reopening the written file"))?;
        let stamp = Stamp::of(&temp.path).map_err(io_err(&temp.path, "noting the written file"))?;
        Some((file, stamp))
    } else {
        None
    };
    if force {
        std::fs::rename(&temp.path, path).map_err(io_err(path, "renaming the temporary file into place"))?;
    } else {
        // A hard link fails if the name was taken meanwhile, so a checkpoint that
        // appeared since the check above is still not overwritten.
        match std::fs::hard_link(&temp.path, path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                return Err(CheckpointError::Exists {
                    path: path.to_path_buf(),
                });
            }
            // File systems without hard links: fall back to a plain rename.
            Err(_) => {
                if path.exists() {
                    return Err(CheckpointError::Exists {
                        path: path.to_path_buf(),
                    });
                }
                std::fs::rename(&temp.path, path)
                    .map_err(io_err(path, "renaming the temporary file into place"))?;
            }
        }
    }
    // The temporary name is gone (renamed) or is a second link (removed here).
    temp.finish();
    let dir = parent_dir(path);
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io_err(dir, "syncing the directory"))?;
    Ok((held, sums))
}

/// The directory holding `path` (`.` for a bare file name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// The temporary file `.NAME.tmp-PID-N` beside the output, removed on drop unless
/// [`TempFile::finish`] was called after it was renamed.
struct TempFile {
    path: PathBuf,
}

impl TempFile {
    fn new(target: &Path) -> Result<Self, CheckpointError> {
        // Distinguishes concurrent writes from threads of one process.
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let name = target.file_name().ok_or_else(|| CheckpointError::Invalid {
            path: target.to_path_buf(),
            what: "the output path has no file name".into(),
        })?;
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let temp_name = format!(".{}.tmp-{}-{}", name.to_string_lossy(), std::process::id(), n);
        Ok(TempFile {
            path: parent_dir(target).join(temp_name),
        })
    }

    /// Removes the temporary name (a no-op after a rename) and disarms the guard.
    fn finish(self) {
        let _ = std::fs::remove_file(&self.path);
        std::mem::forget(self);
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        // Best effort: the error that brought us here is the one to report.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// A validation failure, before the path is attached.
pub(super) enum Problem {
    NonFinite(String),
    Invalid(String),
}

impl Problem {
    pub(super) fn at(self, path: &Path) -> CheckpointError {
        let path = path.to_path_buf();
        match self {
            Problem::NonFinite(what) => CheckpointError::NonFinite { path, what },
            Problem::Invalid(what) => CheckpointError::Invalid { path, what },
        }
    }
}

fn finite(value: f64, what: impl FnOnce() -> String) -> Result<(), Problem> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Problem::NonFinite(format!("{} = {value}", what())))
    }
}

fn finite3(value: Vec3, what: impl FnOnce() -> String) -> Result<(), Problem> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Problem::NonFinite(format!(
            "{} = ({}, {}, {})",
            what(),
            value.x,
            value.y,
            value.z
        )))
    }
}

/// The vectors of `h` the contact model keeps (`fields`, its `ContactLaw::HISTORY`).
fn finite_history(
    h: &ContactHistory,
    fields: &[HistoryField],
    what: impl Fn() -> String,
) -> Result<(), Problem> {
    for (v, field) in h.vectors().into_iter().zip(fields) {
        finite3(v, || format!("{} of {}", field.name, what()))?;
    }
    Ok(())
}

/// Checks that the checkpoint can be written and read back: every value finite,
/// particle arrays of one length, particle ids strictly increasing, contact pairs
/// ordered, wall indices in range.
pub(super) fn validate(ckpt: &Checkpoint) -> Result<(), Problem> {
    let s = &ckpt.state;
    let p = &s.particles;
    finite(s.time_s, || "time_s".into())?;
    finite(s.dt_s, || "dt_s".into())?;
    check_particle_lengths(p).map_err(Problem::Invalid)?;
    check_sorted(&p.id, "particle ids").map_err(Problem::Invalid)?;
    for k in 0..p.len() {
        let id = p.id[k];
        finite(p.radius_m[k], || format!("radius_m of particle {id}"))?;
        finite(p.mass_kg[k], || format!("mass_kg of particle {id}"))?;
        finite3(p.position_m[k], || format!("position_m of particle {id}"))?;
        finite3(p.velocity_m_s[k], || format!("velocity_m_s of particle {id}"))?;
        finite3(p.angular_velocity_rad_s[k], || {
            format!("angular_velocity_rad_s of particle {id}")
        })?;
    }
    let c = &ckpt.contacts;
    check_contact_keys(
        c.pairs.iter().map(|(k, _)| *k),
        c.walls.iter().map(|(k, _)| *k),
        ckpt.walls.len(),
    )
    .map_err(Problem::Invalid)?;
    let fields = ckpt.models.contact.history();
    for ([a, b], h) in &c.pairs {
        finite_history(h, fields, || format!("contact {a}–{b}"))?;
    }
    for ((id, w), h) in &c.walls {
        finite_history(h, fields, || format!("contact of particle {id} with wall {w}"))?;
    }
    for w in &ckpt.walls {
        let (_, point_m, normal, box_max_m) = wall_fields(w);
        finite3(point_m, || format!("point_m of wall {}", w.name))?;
        finite3(normal, || format!("normal of wall {}", w.name))?;
        finite3(box_max_m, || format!("box_max_m of wall {}", w.name))?;
    }
    for (name, &value) in &ckpt.measurements {
        if name.is_empty() {
            return Err(Problem::Invalid("a measurement has an empty name".into()));
        }
        finite(value, || format!("measurement {name}"))?;
    }
    Ok(())
}

/// Every per-particle array has the length of `id`.
pub(super) fn check_particle_lengths(p: &crate::particles::Particles) -> Result<(), String> {
    let n = p.id.len();
    let lengths = [
        (l::KIND, p.kind.len()),
        (l::RADIUS_M, p.radius_m.len()),
        (l::MASS_KG, p.mass_kg.len()),
        (l::POSITION_M, p.position_m.len()),
        (l::VELOCITY_M_S, p.velocity_m_s.len()),
        (l::ANGULAR_VELOCITY_RAD_S, p.angular_velocity_rad_s.len()),
        (l::FIXED, p.fixed.len()),
    ];
    for (name, len) in lengths {
        if len != n {
            return Err(format!(
                "particle array {name} has {len} entries but there are {n} ids"
            ));
        }
    }
    Ok(())
}

/// Keys strictly increasing (the engine merges histories by key).
pub(super) fn check_sorted<T: Ord + std::fmt::Debug>(keys: &[T], what: &str) -> Result<(), String> {
    match keys.windows(2).position(|w| w[0] >= w[1]) {
        Some(k) => Err(format!(
            "{what} are not strictly increasing: {:?} then {:?}",
            keys[k],
            keys[k + 1]
        )),
        None => Ok(()),
    }
}

/// Contact keys: each pair ordered (first id smaller, the body the history is
/// on), each wall index naming an existing wall. The order of the lists is the
/// engine's business (it sorts them itself when it restores them).
pub(super) fn check_contact_keys(
    mut pairs: impl Iterator<Item = [u64; 2]>,
    mut walls: impl Iterator<Item = (u64, u16)>,
    wall_count: usize,
) -> Result<(), String> {
    if let Some([a, b]) = pairs.find(|[a, b]| a >= b) {
        return Err(format!(
            "contact pair ({a}, {b}) is not ordered by id (the first id must be the smaller)"
        ));
    }
    if let Some((id, w)) = walls.find(|(_, w)| *w as usize >= wall_count) {
        return Err(format!(
            "particle {id} touches wall {w}, but there are {wall_count} walls"
        ));
    }
    Ok(())
}

pub(crate) fn str_attr(loc: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v: VarLenUnicode = value
        .parse()
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e}")))?;
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)?
        .write_scalar(&v)
}

pub(crate) fn scalar_attr<T: H5Type>(loc: &Location, name: &str, value: T) -> hdf5::Result<()> {
    loc.new_attr::<T>().shape(()).create(name)?.write_scalar(&value)
}

/// A dataset, chunked and compressed when large, with a `units` attribute if
/// given, entered in `sums`.
pub(crate) fn dataset<'d, T: H5Type + Element + Clone, D: Dimension>(
    sums: &mut Digests,
    group: &Group,
    name: &str,
    data: ArrayView<'d, T, D>,
    units: Option<&str>,
) -> hdf5::Result<()> {
    let shape = data.shape().to_vec();
    match data.as_slice() {
        Some(values) => sums.add_in(group, name, &shape, values),
        None => sums.add_in(group, name, &shape, &data.iter().cloned().collect::<Vec<T>>()),
    }
    let rows = shape.first().copied().unwrap_or(0);
    let mut builder = group.new_dataset_builder().with_data(data);
    if rows >= COMPRESS_MIN_ROWS && hdf5::filters::deflate_available() {
        let mut chunk = shape.clone();
        chunk[0] = rows.min(CHUNK_ROWS);
        builder = builder.chunk(chunk).shuffle().deflate(GZIP_LEVEL);
    }
    let ds = builder.create(name)?;
    if let Some(units) = units {
        str_attr(&ds, l::UNITS, units)?;
    }
    Ok(())
}

fn vec3_array(values: impl ExactSizeIterator<Item = Vec3>) -> hdf5::Result<Array2<f64>> {
    let n = values.len();
    let flat: Vec<f64> = values.flat_map(|v| v.to_array()).collect();
    Ok(Array2::from_shape_vec((n, 3), flat)?)
}

pub(crate) fn vec3_dataset(
    sums: &mut Digests,
    group: &Group,
    name: &str,
    values: impl ExactSizeIterator<Item = Vec3>,
    units: &str,
) -> hdf5::Result<()> {
    dataset(sums, group, name, vec3_array(values)?.view(), Some(units))
}

/// A wall as the file stores it: shape code, `point_m`, `normal`, `box_max_m`
/// (the fields a shape does not use are zero).
fn wall_fields(w: &Wall) -> (u8, Vec3, Vec3, Vec3) {
    match w.shape {
        WallShape::Plane { point_m, normal } => (l::SHAPE_PLANE, point_m, normal, Vec3::ZERO),
        WallShape::Box(b) => (l::SHAPE_BOX, b.min_m, Vec3::ZERO, b.max_m),
    }
}

/// Writes everything but the caller's extra groups.
fn write_layout(file: &hdf5::File, ckpt: &Checkpoint, sums: &mut Digests) -> hdf5::Result<()> {
    let s = &ckpt.state;
    let pv = &ckpt.provenance;
    str_attr(file, l::FORMAT_ATTR, l::FORMAT)?;
    scalar_attr(file, l::SCHEMA_VERSION, SCHEMA_VERSION)?;
    str_attr(file, l::STAGE, ckpt.stage.as_str())?;
    str_attr(file, l::STATUS, ckpt.status.as_str())?;
    str_attr(file, l::PROGRAM_VERSION, &pv.program_version)?;
    scalar_attr(file, l::STEP, s.step)?;
    scalar_attr(file, l::TIME_S, s.time_s)?;
    scalar_attr(file, l::DT_S, s.dt_s)?;
    scalar_attr(file, l::SEED, pv.seed)?;
    str_attr(file, l::CONFIG_YAML, &ckpt.config_yaml)?;
    str_attr(file, l::CONTACT_MODEL, ckpt.models.contact.name())?;
    str_attr(file, l::DRAG_MODEL, ckpt.models.drag.name())?;

    let p = &s.particles;
    let g = file.create_group(l::PARTICLES)?;
    dataset(sums, &g, l::ID, p.id.as_slice().into(), None)?;
    let kind: Vec<u8> = p.kind.iter().map(|k| k.code()).collect();
    dataset(sums, &g, l::KIND, kind.as_slice().into(), None)?;
    dataset(sums, &g, l::RADIUS_M, p.radius_m.as_slice().into(), Some("m"))?;
    dataset(sums, &g, l::MASS_KG, p.mass_kg.as_slice().into(), Some("kg"))?;
    vec3_dataset(sums, &g, l::POSITION_M, p.position_m.iter().copied(), "m")?;
    vec3_dataset(sums, &g, l::VELOCITY_M_S, p.velocity_m_s.iter().copied(), "m/s")?;
    vec3_dataset(
        sums,
        &g,
        l::ANGULAR_VELOCITY_RAD_S,
        p.angular_velocity_rad_s.iter().copied(),
        "rad/s",
    )?;
    let fixed: Vec<u8> = p.fixed.iter().map(|&f| u8::from(f)).collect();
    dataset(sums, &g, l::FIXED, fixed.as_slice().into(), None)?;

    let c = &ckpt.contacts;
    let g = file.create_group(l::CONTACTS)?;
    let pair_ids =
        Array2::from_shape_vec((c.pairs.len(), 2), c.pairs.iter().flat_map(|(k, _)| *k).collect())?;
    dataset(sums, &g, l::PAIR_IDS, pair_ids.view(), None)?;
    // One dataset per history field the contact model declares.
    let history = ckpt.models.contact.history();
    for (k, field) in history.iter().enumerate() {
        let name = l::history_dataset(l::PAIR_HISTORY, field);
        let values = c.pairs.iter().map(|(_, h)| h.vectors()[k]);
        vec3_dataset(sums, &g, &name, values, field.unit)?;
    }
    let ids: Vec<u64> = c.walls.iter().map(|((id, _), _)| *id).collect();
    dataset(sums, &g, l::WALL_PARTICLE_IDS, ids.as_slice().into(), None)?;
    let index: Vec<u16> = c.walls.iter().map(|((_, w), _)| *w).collect();
    dataset(sums, &g, l::WALL_INDEX, index.as_slice().into(), None)?;
    for (k, field) in history.iter().enumerate() {
        let name = l::history_dataset(l::WALL_HISTORY, field);
        let values = c.walls.iter().map(|(_, h)| h.vectors()[k]);
        vec3_dataset(sums, &g, &name, values, field.unit)?;
    }

    let g = file.create_group(l::WALLS)?;
    let names = ckpt
        .walls
        .iter()
        .map(|w| {
            w.name
                .parse::<VarLenUnicode>()
                .map_err(|e| hdf5::Error::from(format!("wall name: {e}")))
        })
        .collect::<hdf5::Result<Vec<_>>>()?;
    dataset(sums, &g, l::NAME, names.as_slice().into(), None)?;
    let shapes: Vec<u8> = ckpt.walls.iter().map(|w| wall_fields(w).0).collect();
    dataset(sums, &g, l::SHAPE, shapes.as_slice().into(), None)?;
    vec3_dataset(
        sums,
        &g,
        l::POINT_M,
        ckpt.walls.iter().map(|w| wall_fields(w).1),
        "m",
    )?;
    vec3_dataset(
        sums,
        &g,
        l::NORMAL,
        ckpt.walls.iter().map(|w| wall_fields(w).2),
        "1",
    )?;
    vec3_dataset(
        sums,
        &g,
        l::BOX_MAX_M,
        ckpt.walls.iter().map(|w| wall_fields(w).3),
        "m",
    )?;

    if let Some(rng) = &ckpt.rng {
        let g = file.create_group(l::RNG)?;
        str_attr(&g, l::ALGORITHM, l::CHACHA8)?;
        scalar_attr(&g, l::SEED, rng.seed)?;
        scalar_attr(&g, l::STREAM, rng.stream)?;
        scalar_attr(&g, l::WORD_POS_HI, (rng.word_pos >> 64) as u64)?;
        scalar_attr(&g, l::WORD_POS_LO, rng.word_pos as u64)?;
    }

    let g = file.create_group(l::PROVENANCE)?;
    str_attr(&g, l::PROGRAM_VERSION, &pv.program_version)?;
    scalar_attr(&g, l::SEED, pv.seed)?;
    for (name, value) in [
        (l::PARENT_PATH, &pv.parent_path),
        (l::PARENT_SHA256, &pv.parent_sha256),
        (l::PARENT_STAGE, &pv.parent_stage),
    ] {
        if let Some(value) = value {
            str_attr(&g, name, value)?;
        }
    }
    str_attr(&g, l::COMMAND_LINE, &pv.command_line)?;
    if !pv.resumed_by.is_empty() {
        str_attr(&g, l::RESUMED_BY, &pv.resumed_by.join("\n"))?;
    }
    for (name, value) in [(l::RUN_STARTED_UTC, &pv.run_started_utc), (l::HOST, &pv.host)] {
        if let Some(value) = value {
            str_attr(&g, name, value)?;
        }
    }
    if let Some(threads) = pv.threads {
        scalar_attr(&g, l::THREADS, threads)?;
    }
    if let Some(wall) = pv.wall_time_now_s() {
        scalar_attr(&g, l::WALL_TIME_S, wall)?;
    }

    let g = file.create_group(l::MEASUREMENTS)?;
    let units = file.create_group(l::MEASUREMENT_UNITS)?;
    for (name, &value) in &ckpt.measurements {
        scalar_attr(&g, name, value)?;
        str_attr(&units, name, super::measurement_unit(name))?;
    }
    Ok(())
}
