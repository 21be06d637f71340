//! Reading a checkpoint back: recognising the file (format and schema version),
//! checking every dataset's shape, and rebuilding a [`Checkpoint`] bit for bit.

use super::checksum::{Digests, Element};
use super::layout as l;
use super::write::{check_contact_keys, check_sorted};
use super::{Checkpoint, CheckpointError, Models, Provenance, RngState, Stage, Status, SCHEMA_VERSION};
use crate::engine::{ContactState, State};
use crate::math::{Aabb, Vec3};
use crate::particles::{ParticleKind, Particles};
use crate::physics::contact_law::ContactHistory;
use crate::scene::{Wall, WallShape};
use hdf5::types::VarLenUnicode;
use hdf5::{Group, H5Type, Location};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;

/// Reads the checkpoint at `path`. Fails with a clear error for a missing file, a
/// file that is not a sparge-pipe checkpoint, one of another schema version, or
/// inconsistent contents. Groups that a stage added (see [`super::write_with`]) are
/// ignored.
pub fn read(path: &Path) -> Result<Checkpoint, CheckpointError> {
    Ok(read_with_digests(path)?.0)
}

/// Like [`read`], and returns the checksum entries of every dataset of the file
/// (each decoded once, for the checkpoint and its checksum alike; a stage's
/// extra groups are decoded for their entries only).
pub fn read_with_digests(path: &Path) -> Result<(Checkpoint, Digests), CheckpointError> {
    probe_checkpoint(path)?;
    read_unprobed(path)
}

/// Reads the checkpoint at `path` first in a child process, as a stage goes on
/// to read it: libhdf5 can crash on damaged metadata (see `probe`).
pub(super) fn probe_checkpoint(path: &Path) -> Result<(), CheckpointError> {
    super::probe::probe(path, || -> Result<(), Box<dyn std::error::Error>> {
        read_unprobed(path)?;
        // The attributes the stages read besides these (the sparge record's), and
        // the datasets when no checksum made the read visit them all.
        let summed = super::checksum::stored(&open(path)?)?.is_some();
        Ok(super::probe::read_everything(path, !summed)?)
    })
}

/// [`read_with_digests`] in this process, unprobed.
pub(super) fn read_unprobed(path: &Path) -> Result<(Checkpoint, Digests), CheckpointError> {
    let file = open(path)?;
    let r = Reader::new(path);
    let stage_name = r.str_attr(&file, "", l::STAGE)?;
    let stage = Stage::from_name(&stage_name).ok_or_else(|| {
        r.invalid(format!(
            "stage is {stage_name:?}, expected \"pack\", \"settle\" or \"sparge\""
        ))
    })?;
    let status_name = r.str_attr(&file, "", l::STATUS)?;
    let status = Status::from_name(&status_name).ok_or_else(|| {
        r.invalid(format!(
            "status is {status_name:?}, expected \"final\" or \"periodic\""
        ))
    })?;
    let step = r.scalar_attr::<u64>(&file, "", l::STEP)?;
    let time_s = r.scalar_attr::<f64>(&file, "", l::TIME_S)?;
    let dt_s = r.scalar_attr::<f64>(&file, "", l::DT_S)?;
    let config_yaml = r.str_attr(&file, "", l::CONFIG_YAML)?;
    let models = read_models(&r, &file)?;

    let g = r.group(&file, l::PARTICLES)?;
    let id: Vec<u64> = r.array(&g, l::PARTICLES, l::ID, None)?;
    let n = id.len();
    let kind = r
        .array::<u8>(&g, l::PARTICLES, l::KIND, Some(&[n]))?
        .into_iter()
        .enumerate()
        .map(|(k, code)| {
            ParticleKind::from_code(code).ok_or_else(|| {
                r.invalid(format!(
                    "particle {} has kind code {code} (0 soil, 1 bubble)",
                    id[k]
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let fixed = r
        .array::<u8>(&g, l::PARTICLES, l::FIXED, Some(&[n]))?
        .into_iter()
        .enumerate()
        .map(|(k, code)| match code {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(r.invalid(format!("particle {} has fixed = {code} (0 or 1)", id[k]))),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let particles = Particles {
        kind,
        radius_m: r.array(&g, l::PARTICLES, l::RADIUS_M, Some(&[n]))?,
        mass_kg: r.array(&g, l::PARTICLES, l::MASS_KG, Some(&[n]))?,
        position_m: r.vec3s(&g, l::PARTICLES, l::POSITION_M, n)?,
        velocity_m_s: r.vec3s(&g, l::PARTICLES, l::VELOCITY_M_S, n)?,
        angular_velocity_rad_s: r.vec3s(&g, l::PARTICLES, l::ANGULAR_VELOCITY_RAD_S, n)?,
        fixed,
        id,
    };
    check_sorted(&particles.id, "particle ids").map_err(|w| r.invalid(w))?;

    let g = r.group(&file, l::WALLS)?;
    let names: Vec<VarLenUnicode> = r.array(&g, l::WALLS, l::NAME, None)?;
    let w = names.len();
    let points = r.vec3s(&g, l::WALLS, l::POINT_M, w)?;
    let normals = r.vec3s(&g, l::WALLS, l::NORMAL, w)?;
    let (shapes, box_max): (Vec<u8>, Vec<Vec3>) = if g.link_exists(l::SHAPE) {
        (
            r.array(&g, l::WALLS, l::SHAPE, Some(&[w]))?,
            r.vec3s(&g, l::WALLS, l::BOX_MAX_M, w)?,
        )
    } else {
        (vec![l::SHAPE_PLANE; w], vec![Vec3::ZERO; w])
    };
    let walls = (0..w)
        .map(|k| {
            let shape = match shapes[k] {
                // Not `Wall::new`: it renormalises, and the stored normal must come back exactly.
                l::SHAPE_PLANE => WallShape::Plane {
                    point_m: points[k],
                    normal: normals[k],
                },
                l::SHAPE_BOX => WallShape::Box(Aabb {
                    min_m: points[k],
                    max_m: box_max[k],
                }),
                other => {
                    return Err(r.invalid(format!(
                        "wall {k} has shape code {other}; expected 0 (plane) or 1 (box)"
                    )))
                }
            };
            Ok(Wall {
                name: r.utf8(&names[k], &format!("/{}/{} row {k}", l::WALLS, l::NAME))?,
                shape,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;

    let g = r.group(&file, l::CONTACTS)?;
    let m = r
        .dataset(&g, l::CONTACTS, l::PAIR_IDS)?
        .shape()
        .first()
        .copied()
        .unwrap_or(0);
    let pair_ids: Vec<u64> = r.array(&g, l::CONTACTS, l::PAIR_IDS, Some(&[m, 2]))?;
    // One dataset per history field of the contact model (`ContactLaw::HISTORY`).
    let histories = |prefix, count| -> Result<Vec<ContactHistory>, CheckpointError> {
        let mut vectors = vec![[Vec3::ZERO; ContactHistory::VECTORS]; count];
        for (k, field) in models.contact.history().iter().enumerate() {
            let name = l::history_dataset(prefix, field);
            for (v, x) in vectors.iter_mut().zip(r.vec3s(&g, l::CONTACTS, &name, count)?) {
                v[k] = x;
            }
        }
        Ok(vectors.into_iter().map(ContactHistory::from_vectors).collect())
    };
    let pairs: Vec<([u64; 2], ContactHistory)> = pair_ids
        .chunks_exact(2)
        .map(|c| [c[0], c[1]])
        .zip(histories(l::PAIR_HISTORY, m)?)
        .collect();
    let wall_ids: Vec<u64> = r.array(&g, l::CONTACTS, l::WALL_PARTICLE_IDS, None)?;
    let k = wall_ids.len();
    let wall_index: Vec<u16> = r.array(&g, l::CONTACTS, l::WALL_INDEX, Some(&[k]))?;
    let wall_contacts: Vec<((u64, u16), ContactHistory)> = wall_ids
        .into_iter()
        .zip(wall_index)
        .zip(histories(l::WALL_HISTORY, k)?)
        .collect();
    check_contact_keys(
        pairs.iter().map(|(k, _)| *k),
        wall_contacts.iter().map(|(k, _)| *k),
        walls.len(),
    )
    .map_err(|w| r.invalid(w))?;

    let rng = if file.link_exists(l::RNG) {
        let g = r.group(&file, l::RNG)?;
        let algorithm = r.str_attr(&g, l::RNG, l::ALGORITHM)?;
        if algorithm != l::CHACHA8 {
            return Err(r.invalid(format!(
                "rng algorithm is {algorithm:?}, expected {:?}",
                l::CHACHA8
            )));
        }
        let hi = r.scalar_attr::<u64>(&g, l::RNG, l::WORD_POS_HI)?;
        let lo = r.scalar_attr::<u64>(&g, l::RNG, l::WORD_POS_LO)?;
        Some(RngState {
            seed: r.scalar_attr(&g, l::RNG, l::SEED)?,
            stream: r.scalar_attr(&g, l::RNG, l::STREAM)?,
            word_pos: (u128::from(hi) << 64) | u128::from(lo),
        })
    } else {
        None
    };

    let provenance = read_provenance(&r, &file)?;

    let g = r.group(&file, l::MEASUREMENTS)?;
    let mut measurements = BTreeMap::new();
    for name in g.attr_names().map_err(|e| r.hdf5(l::MEASUREMENTS, e))? {
        let value = r.scalar_attr::<f64>(&g, l::MEASUREMENTS, &name)?;
        measurements.insert(name, value);
    }

    let ckpt = Checkpoint {
        stage,
        status,
        config_yaml,
        models,
        state: State {
            particles,
            step,
            time_s,
            dt_s,
        },
        contacts: ContactState {
            pairs,
            walls: wall_contacts,
        },
        walls,
        rng,
        provenance,
        measurements,
    };
    super::validate::contents(&ckpt).map_err(|what| r.invalid(what))?;
    let (verdict, sums) = super::checksum::verify_with(&file, r.sums.take())
        .map_err(|e| r.hdf5("the datasets for their checksum", e))?;
    if let super::checksum::Verdict::Differs { stored, computed } = verdict {
        return Err(r.invalid(format!(
            "the datasets do not match the stored checksum (root attribute `{}` {stored}, computed {computed}): \
             the file was changed or damaged after it was written",
            super::checksum::CHECKSUM_ATTR
        )));
    }
    Ok((ckpt, sums))
}

/// The root attributes naming the models; absent in files written before they
/// were recorded, which were all made with the defaults.
fn read_models(r: &Reader<'_>, file: &hdf5::File) -> Result<Models, CheckpointError> {
    use crate::physics::{contact_law::ContactModel, fluid::DragModel};
    fn named<M: Copy + std::fmt::Display>(
        r: &Reader<'_>,
        file: &hdf5::File,
        attr: &str,
        all: &[M],
        from_name: fn(&str) -> Option<M>,
    ) -> Result<Option<M>, CheckpointError> {
        if !r.has_attr(file, "", attr)? {
            return Ok(None);
        }
        let name = r.str_attr(file, "", attr)?;
        let known = || all.iter().map(|m| m.to_string()).collect::<Vec<_>>().join(", ");
        from_name(&name).map(Some).ok_or_else(|| {
            r.invalid(format!(
                "root attribute `{attr}` is {name:?}, a model this sparge-pipe does not have (it has: {})",
                known()
            ))
        })
    }
    Ok(Models {
        contact: named(
            r,
            file,
            l::CONTACT_MODEL,
            &ContactModel::ALL,
            ContactModel::from_name,
        )?
        .unwrap_or_default(),
        drag: named(r, file, l::DRAG_MODEL, &DragModel::ALL, DragModel::from_name)?.unwrap_or_default(),
    })
}

/// Opens `path` read-only and checks that it is a checkpoint of [`SCHEMA_VERSION`].
pub(super) fn open(path: &Path) -> Result<hdf5::File, CheckpointError> {
    std::fs::metadata(path).map_err(|cause| CheckpointError::Io {
        path: path.to_path_buf(),
        action: "opening",
        cause,
    })?;
    let not_ours = |reason: String| CheckpointError::NotCheckpoint {
        path: path.to_path_buf(),
        reason,
    };
    super::probe::note(&format!("{} (opening)", path.display()));
    let file = hdf5::File::open(path).map_err(|e| not_ours(format!("not a readable HDF5 file ({e})")))?;
    let r = Reader::new(path);
    if !r.has_attr(&file, "", l::FORMAT_ATTR)? {
        return Err(not_ours(format!(
            "an HDF5 file without the root attribute `{}`",
            l::FORMAT_ATTR
        )));
    }
    let format = r.str_attr(&file, "", l::FORMAT_ATTR)?;
    if format != l::FORMAT {
        return Err(not_ours(format!(
            "its `{}` attribute is {format:?}, expected {:?}",
            l::FORMAT_ATTR,
            l::FORMAT
        )));
    }
    let found = u64::from(r.scalar_attr::<u32>(&file, "", l::SCHEMA_VERSION)?);
    if found != u64::from(SCHEMA_VERSION) {
        return Err(CheckpointError::SchemaVersion {
            path: path.to_path_buf(),
            found,
            expected: SCHEMA_VERSION,
        });
    }
    Ok(file)
}

/// The `/provenance` group.
pub(super) fn read_provenance(r: &Reader, file: &hdf5::File) -> Result<Provenance, CheckpointError> {
    let g = r.group(file, l::PROVENANCE)?;
    Ok(Provenance {
        program_version: r.str_attr(&g, l::PROVENANCE, l::PROGRAM_VERSION)?,
        seed: r.scalar_attr(&g, l::PROVENANCE, l::SEED)?,
        parent_path: r.opt_str_attr(&g, l::PROVENANCE, l::PARENT_PATH)?,
        parent_sha256: r.opt_str_attr(&g, l::PROVENANCE, l::PARENT_SHA256)?,
        parent_stage: r.opt_str_attr(&g, l::PROVENANCE, l::PARENT_STAGE)?,
        command_line: r.str_attr(&g, l::PROVENANCE, l::COMMAND_LINE)?,
        resumed_by: r
            .opt_str_attr(&g, l::PROVENANCE, l::RESUMED_BY)?
            .map(|lines| lines.lines().map(str::to_string).collect())
            .unwrap_or_default(),
        // Recorded since run date, host, threads and wall time were: optional.
        run_started_utc: r.opt_str_attr(&g, l::PROVENANCE, l::RUN_STARTED_UTC)?,
        host: r.opt_str_attr(&g, l::PROVENANCE, l::HOST)?,
        threads: r.opt_scalar_attr(&g, l::PROVENANCE, l::THREADS)?,
        wall_time_s: r.opt_scalar_attr(&g, l::PROVENANCE, l::WALL_TIME_S)?,
        invocation_started: None,
    })
}

/// The most a dataset's values can outgrow their file: deflate's limit
/// (about 1032:1), rounded up.
const MAX_EXPANSION: u128 = 1100;

/// Reading helpers that turn every failure into an error naming the file and the
/// object (`/group/name`).
pub(super) struct Reader<'p> {
    pub(super) path: &'p Path,
    /// Checksum entries of the datasets read so far.
    sums: RefCell<Digests>,
}

fn full_name(group: &str, name: &str) -> String {
    if group.is_empty() {
        format!("/{name}")
    } else {
        format!("/{group}/{name}")
    }
}

impl<'p> Reader<'p> {
    pub(super) fn new(path: &'p Path) -> Self {
        Reader {
            path,
            sums: RefCell::default(),
        }
    }

    pub(super) fn invalid(&self, what: String) -> CheckpointError {
        CheckpointError::Invalid {
            path: self.path.to_path_buf(),
            what,
        }
    }

    pub(super) fn hdf5(&self, object: &str, cause: hdf5::Error) -> CheckpointError {
        CheckpointError::Hdf5 {
            path: self.path.to_path_buf(),
            action: format!("reading {object}"),
            cause,
        }
    }

    pub(super) fn group(&self, file: &hdf5::File, name: &str) -> Result<Group, CheckpointError> {
        super::probe::note(&full_name("", name));
        if !file.link_exists(name) {
            return Err(self.invalid(format!("missing group /{name}")));
        }
        file.group(name).map_err(|e| self.hdf5(&full_name("", name), e))
    }

    fn has_attr(&self, loc: &Location, group: &str, name: &str) -> Result<bool, CheckpointError> {
        super::attribute::exists(loc, name).map_err(|e| self.hdf5(&full_name(group, name), e))
    }

    /// A required scalar attribute of `loc` (group `group`, "" for the root).
    pub(super) fn scalar_attr<T: H5Type>(
        &self,
        loc: &Location,
        group: &str,
        name: &str,
    ) -> Result<T, CheckpointError> {
        let full = full_name(group, name);
        super::probe::note(&full);
        if !self.has_attr(loc, group, name)? {
            return Err(self.invalid(format!("missing attribute {full}")));
        }
        let a = loc.attr(name).map_err(|e| self.hdf5(&full, e))?;
        // Shape and type first: libhdf5 would convert (or misread) any other.
        let shape = a.shape();
        if !shape.is_empty() {
            return Err(self.invalid(format!("attribute {full} has shape {shape:?}, expected a scalar")));
        }
        self.check_type::<T>(&a, &full)?;
        a.read_scalar::<T>().map_err(|e| self.hdf5(&full, e))
    }

    /// Refuses a dataset or attribute not stored as `T` (the reader would convert,
    /// and the checksum entries name the stored type).
    fn check_type<T: H5Type>(&self, c: &hdf5::Container, full: &str) -> Result<(), CheckpointError> {
        let found = c
            .dtype()
            .and_then(|t| t.to_descriptor())
            .map_err(|e| self.hdf5(full, e))?;
        let expected = T::type_descriptor();
        if found != expected {
            return Err(self.invalid(format!("{full} is of type {found}, expected {expected}")));
        }
        Ok(())
    }

    pub(super) fn str_attr(
        &self,
        loc: &Location,
        group: &str,
        name: &str,
    ) -> Result<String, CheckpointError> {
        let v = self.scalar_attr::<VarLenUnicode>(loc, group, name)?;
        self.utf8(&v, &full_name(group, name))
    }

    /// A stored string, checked to be UTF-8 (the library does not check it).
    fn utf8(&self, v: &VarLenUnicode, what: &str) -> Result<String, CheckpointError> {
        match std::str::from_utf8(v.as_bytes()) {
            Ok(s) => Ok(s.to_string()),
            Err(e) => Err(self.invalid(format!("{what} is not valid UTF-8 ({e})"))),
        }
    }

    pub(super) fn opt_scalar_attr<T: H5Type>(
        &self,
        loc: &Location,
        group: &str,
        name: &str,
    ) -> Result<Option<T>, CheckpointError> {
        if self.has_attr(loc, group, name)? {
            self.scalar_attr(loc, group, name).map(Some)
        } else {
            Ok(None)
        }
    }

    pub(super) fn opt_str_attr(
        &self,
        loc: &Location,
        group: &str,
        name: &str,
    ) -> Result<Option<String>, CheckpointError> {
        if self.has_attr(loc, group, name)? {
            self.str_attr(loc, group, name).map(Some)
        } else {
            Ok(None)
        }
    }

    fn dataset(&self, g: &Group, group: &str, name: &str) -> Result<hdf5::Dataset, CheckpointError> {
        super::probe::note(&full_name(group, name));
        if !g.link_exists(name) {
            return Err(self.invalid(format!("missing dataset {}", full_name(group, name))));
        }
        g.dataset(name).map_err(|e| self.hdf5(&full_name(group, name), e))
    }

    fn check_shape(
        &self,
        g: &Group,
        group: &str,
        name: &str,
        expected: &[usize],
    ) -> Result<(), CheckpointError> {
        let shape = self.dataset(g, group, name)?.shape();
        if shape != expected {
            return Err(self.invalid(format!(
                "{} has shape {shape:?}, expected {expected:?}",
                full_name(group, name)
            )));
        }
        Ok(())
    }

    /// A dataset's values in storage order; with `shape`, checked to have it
    /// (without, it must be one-dimensional).
    fn array<T: H5Type + Element>(
        &self,
        g: &Group,
        group: &str,
        name: &str,
        shape: Option<&[usize]>,
    ) -> Result<Vec<T>, CheckpointError> {
        let ds = self.dataset(g, group, name)?;
        match shape {
            Some(expected) => self.check_shape(g, group, name, expected)?,
            None if ds.ndim() != 1 => {
                let shape = ds.shape();
                return Err(self.invalid(format!(
                    "{} has shape {shape:?}, expected one dimension",
                    full_name(group, name)
                )));
            }
            None => {}
        }
        let full = full_name(group, name);
        self.check_type::<T>(&ds, &full)?;
        // A damaged dataspace can claim more values than any file of this size
        // holds (deflate packs at most ~1032:1): refused before allocating.
        let bytes = (ds.size() as u128) * (std::mem::size_of::<T>() as u128);
        let file_len = std::fs::metadata(self.path).map_or(0, |m| m.len()) as u128;
        if bytes > MAX_EXPANSION * file_len + 4096 {
            return Err(self.invalid(format!(
                "{full} has shape {:?} ({bytes} bytes), more than a file of {file_len} bytes can hold",
                ds.shape()
            )));
        }
        let values = ds
            .read_raw::<T>()
            .map_err(|e| self.hdf5(&full_name(group, name), e))?;
        self.sums.borrow_mut().add_in(g, name, &ds.shape(), &values);
        Ok(values)
    }

    /// An (n, 3) array of f64 as vectors.
    fn vec3s(&self, g: &Group, group: &str, name: &str, n: usize) -> Result<Vec<Vec3>, CheckpointError> {
        let flat: Vec<f64> = self.array(g, group, name, Some(&[n, 3]))?;
        Ok(flat
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect())
    }
}
