//! What a sparge run records besides the particle state: exits, sampled
//! trajectories, counters, bubble snapshots and the injection bookkeeping, and
//! their HDF5 groups (the layout `analyze` reads; documented in docs/ANALYZE.md §1
//! and docs/CHECKPOINT.md). The tables (exits, trajectories, counters) have an
//! unlimited first dimension: chunked, compressed, appendable with h5py.
//!
//! Snapshots already written to a checkpoint are not held in memory: each new
//! checkpoint copies them from the last one, one snapshot at a time, so a long run
//! does not grow in memory (it does decode and compress its whole history again at
//! every checkpoint).

use crate::checkpoint::checksum::{Digests, Element};
use crate::checkpoint::sparge_layout::{
    counters, exits, injection, snapshots, trajectories, NOZZLE_CENTER_M, NOZZLE_MODE, NOZZLE_SIZE_M,
};
use crate::checkpoint::{dataset, scalar_attr, str_attr, vec3_dataset, Stamp};
use crate::math::Vec3;
use hdf5::{File, Group};
use ndarray::{Array1, Array2};
use std::path::{Path, PathBuf};

/// One vented bubble.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exit {
    /// Bubble id.
    pub id: u64,
    /// Exit position, m.
    pub x_m: f64,
    /// Exit position, m.
    pub y_m: f64,
    /// Exit time, s.
    pub time_s: f64,
    /// Injection time, s.
    pub injection_time_s: f64,
}

/// A sampled position of a tracked bubble.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackPoint {
    /// Bubble id.
    pub id: u64,
    /// Time, s.
    pub time_s: f64,
    /// Position, m.
    pub position_m: Vec3,
}

/// Counters at one time: injected = vented + lost + in the box, always.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Counts {
    /// Bubbles injected so far.
    pub injected: u64,
    /// Bubbles vented at the water surface so far.
    pub vented: u64,
    /// Bubbles in the box now.
    pub in_box: u64,
    /// Bubbles that left the box other than through the surface (should stay 0).
    pub lost: u64,
}

/// The bubbles at one checkpoint, for ParaView and h5py.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Time, s.
    pub time_s: f64,
    /// Ids.
    pub id: Vec<u64>,
    /// Radii, m.
    pub radius_m: Vec<f64>,
    /// Positions, m.
    pub position_m: Vec<Vec3>,
    /// Velocities, m/s.
    pub velocity_m_s: Vec<Vec3>,
}

/// Injection bookkeeping (persistent: a resumed run continues the same schedule).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Injection {
    /// Injections due so far (one every interval from t = 0).
    pub requested: u64,
    /// Due injections waiting for room in the nozzle (at most 1: a full nozzle
    /// lowers the rate rather than bursting later).
    pub pending: u64,
    /// Due injections dropped: one was already waiting, or one of the same step
    /// found no room.
    pub dropped: u64,
    /// Id of the first bubble (bubble ids follow the soil's).
    pub first_bubble_id: u64,
    /// Injection time of each bubble in the box, by id (sorted by id).
    pub injection_time_s: Vec<(u64, f64)>,
    /// Soil grains removed from the nozzle box at the start.
    pub removed_soil: u64,
}

impl Injection {
    /// When the bubble `id` still in the box was injected, s.
    pub fn injected_at_s(&self, id: u64) -> Option<f64> {
        let k = self.injection_time_s.binary_search_by_key(&id, |b| b.0).ok()?;
        Some(self.injection_time_s[k].1)
    }
}

/// Everything recorded during a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// Vented bubbles, in order of exit.
    pub exits: Vec<Exit>,
    /// Sampled trajectories.
    pub track: Vec<TrackPoint>,
    /// Counter history: (time, counts).
    pub counters: Vec<(f64, Counts)>,
    /// Bubble snapshots at checkpoints, those taken since `earlier_snapshots`.
    pub snapshots: Vec<Snapshot>,
    /// The snapshots before those, in a checkpoint file.
    pub earlier_snapshots: Option<SnapshotFile>,
    /// Injection bookkeeping.
    pub injection: Injection,
    /// Bubbles lost through a wall (a bug or an instability if ever non-zero).
    pub lost: u64,
}

/// Snapshots held by a checkpoint file, `/snapshots/0000` on.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotFile {
    /// The file.
    pub path: PathBuf,
    /// How many.
    pub count: usize,
    /// Time of the last, s.
    pub last_time_s: f64,
    /// The file kept open since it was written or read, so that the snapshots
    /// copied into the next checkpoint are the ones this process wrote even when
    /// the name was removed or taken by another file meanwhile (issue 15).
    pub held: HeldFile,
    /// The checksum entries of those snapshots' datasets, entered for the copies
    /// (which are not decoded).
    pub digests: Digests,
}

/// An open HDF5 file, or none (then the path is opened when needed), with its
/// stamp when this run wrote or read it. Equal to any other: it is how the
/// snapshots are reached, not what they are.
#[derive(Clone, Debug, Default)]
pub struct HeldFile(pub Option<File>, pub Option<Stamp>);

impl SnapshotFile {
    /// Refuses a held file written into since this run wrote or read it (another
    /// file copied onto it in place): its snapshots would no longer be this run's,
    /// and they are not held anywhere else. Checked before each copy, at the
    /// operating system's level (libhdf5 would read the new bytes through the
    /// structure it cached of the old ones).
    pub fn check_unchanged(&self) -> anyhow::Result<()> {
        let Some(stamp) = &self.held.1 else {
            return Ok(());
        };
        let changed = stamp
            .changed()
            .map_err(|e| anyhow::anyhow!("{}: checking the file this run holds: {e}", self.path.display()))?;
        if changed {
            anyhow::bail!(
                "{}: written into while this run held it (its length or modification time changed since the run \
                 wrote it, as when another file is copied onto it): its {} snapshots are no longer this run's, and \
                 a checkpoint without them would be wrong; nothing was written and the file is left as it is \
                 (rerun the stage from its input)",
                self.path.display(),
                self.count
            );
        }
        Ok(())
    }
}

impl PartialEq for HeldFile {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Record {
    /// Time of the last snapshot, s.
    pub fn last_snapshot_time_s(&self) -> Option<f64> {
        self.snapshots
            .last()
            .map(|s| s.time_s)
            .or(self.earlier_snapshots.as_ref().map(|e| e.last_time_s))
    }

    /// After a checkpoint with this record was written to `path` (`file`, whose
    /// checksum entries are `sums`): its snapshots are read from there from now on.
    pub fn snapshots_written_to(&mut self, path: &Path, file: File, stamp: Stamp, sums: &Digests) {
        let count = self.earlier_snapshots.as_ref().map_or(0, |e| e.count) + self.snapshots.len();
        if let Some(last_time_s) = self.last_snapshot_time_s() {
            self.earlier_snapshots = Some(SnapshotFile {
                path: path.to_path_buf(),
                count,
                last_time_s,
                held: HeldFile(Some(file), Some(stamp)),
                digests: snapshot_digests(sums, count),
            });
        }
        self.snapshots.clear();
    }
}

/// The entries of `sums` of the first `count` snapshots.
fn snapshot_digests(sums: &Digests, count: usize) -> Digests {
    let mut out = Digests::default();
    for k in 0..count {
        out.extend(&sums.under(&format!("/{}/{}/", snapshots::GROUP, snapshots::name(k))));
    }
    out
}

/// Rows per chunk of the growing tables (exits, trajectories, counters).
const TABLE_CHUNK_ROWS: usize = 4096;

/// A table column with an unlimited first dimension (chunked, compressed), so h5py
/// users can append to it; `width` 0 for a 1-D column, else the row width.
fn growing_column<T: hdf5::H5Type + Element + Copy>(
    sums: &mut Digests,
    g: &Group,
    name: &str,
    rows: usize,
    width: usize,
    flat: &[T],
    units: Option<&str>,
) -> hdf5::Result<()> {
    let builder = g.new_dataset::<T>().chunk(if width == 0 {
        vec![TABLE_CHUNK_ROWS]
    } else {
        vec![TABLE_CHUNK_ROWS, width]
    });
    let builder = if hdf5::filters::deflate_available() {
        builder.shuffle().deflate(4)
    } else {
        builder
    };
    let ds = if width == 0 {
        let ds = builder.shape(0..).create(name)?;
        ds.resize(rows)?;
        ds.write(&Array1::from_vec(flat.to_vec()))?;
        ds
    } else {
        let ds = builder.shape((0.., width)).create(name)?;
        ds.resize((rows, width))?;
        ds.write(&Array2::from_shape_vec((rows, width), flat.to_vec())?)?;
        ds
    };
    if let Some(units) = units {
        str_attr(&ds, "units", units)?;
    }
    let shape = if width == 0 { vec![rows] } else { vec![rows, width] };
    sums.add_in(g, name, &shape, flat);
    Ok(())
}

fn f64_column(
    sums: &mut Digests,
    g: &Group,
    name: &str,
    v: impl Iterator<Item = f64>,
    units: &str,
) -> hdf5::Result<()> {
    let data: Vec<f64> = v.collect();
    growing_column(sums, g, name, data.len(), 0, &data, Some(units))
}

fn u64_column(sums: &mut Digests, g: &Group, name: &str, v: impl Iterator<Item = u64>) -> hdf5::Result<()> {
    let data: Vec<u64> = v.collect();
    growing_column(sums, g, name, data.len(), 0, &data, None)
}

fn vec3_column(
    sums: &mut Digests,
    g: &Group,
    name: &str,
    v: impl Iterator<Item = Vec3>,
    units: &str,
) -> hdf5::Result<()> {
    let data: Vec<f64> = v.flat_map(|p| p.to_array()).collect();
    growing_column(sums, g, name, data.len() / 3, 3, &data, Some(units))
}

/// Writes the record's groups and the nozzle attributes into a checkpoint file.
pub fn write_record(
    sums: &mut Digests,
    file: &File,
    r: &Record,
    nozzle_center_m: Vec3,
    nozzle_size_m: Vec3,
    mode: &str,
) -> hdf5::Result<()> {
    let root: &Group = file;
    root.new_attr::<f64>()
        .shape(3)
        .create(NOZZLE_CENTER_M)?
        .write(&nozzle_center_m.to_array())?;
    root.new_attr::<f64>()
        .shape(3)
        .create(NOZZLE_SIZE_M)?
        .write(&nozzle_size_m.to_array())?;
    str_attr(root, NOZZLE_MODE, mode)?;

    let g = file.create_group(exits::GROUP)?;
    u64_column(sums, &g, exits::ID, r.exits.iter().map(|e| e.id))?;
    f64_column(sums, &g, exits::X_M, r.exits.iter().map(|e| e.x_m), "m")?;
    f64_column(sums, &g, exits::Y_M, r.exits.iter().map(|e| e.y_m), "m")?;
    f64_column(sums, &g, exits::TIME_S, r.exits.iter().map(|e| e.time_s), "s")?;
    f64_column(
        sums,
        &g,
        exits::INJECTION_TIME_S,
        r.exits.iter().map(|e| e.injection_time_s),
        "s",
    )?;

    let g = file.create_group(trajectories::GROUP)?;
    u64_column(sums, &g, trajectories::ID, r.track.iter().map(|t| t.id))?;
    f64_column(
        sums,
        &g,
        trajectories::TIME_S,
        r.track.iter().map(|t| t.time_s),
        "s",
    )?;
    vec3_column(
        sums,
        &g,
        trajectories::POSITION_M,
        r.track.iter().map(|t| t.position_m),
        "m",
    )?;

    let g = file.create_group(counters::GROUP)?;
    f64_column(sums, &g, counters::TIME_S, r.counters.iter().map(|c| c.0), "s")?;
    u64_column(
        sums,
        &g,
        counters::INJECTED,
        r.counters.iter().map(|c| c.1.injected),
    )?;
    u64_column(sums, &g, counters::VENTED, r.counters.iter().map(|c| c.1.vented))?;
    u64_column(sums, &g, counters::IN_BOX, r.counters.iter().map(|c| c.1.in_box))?;
    u64_column(sums, &g, counters::LOST, r.counters.iter().map(|c| c.1.lost))?;

    let g = file.create_group(snapshots::GROUP)?;
    let earlier = r.earlier_snapshots.as_ref().map_or(0, |e| e.count);
    if let Some(e) = &r.earlier_snapshots {
        copy_snapshots(sums, e, &g)?;
    }
    for (k, s) in r.snapshots.iter().enumerate() {
        write_snapshot(sums, &g, earlier + k, s)?;
    }

    let g = file.create_group(injection::GROUP)?;
    let i = &r.injection;
    scalar_attr(&g, injection::REQUESTED, i.requested)?;
    scalar_attr(&g, injection::PENDING, i.pending)?;
    scalar_attr(&g, injection::DROPPED, i.dropped)?;
    scalar_attr(&g, injection::FIRST_BUBBLE_ID, i.first_bubble_id)?;
    scalar_attr(&g, injection::REMOVED_SOIL, i.removed_soil)?;
    scalar_attr(&g, injection::LOST, r.lost)?;
    u64_column(
        sums,
        &g,
        injection::BUBBLE_ID,
        i.injection_time_s.iter().map(|b| b.0),
    )?;
    f64_column(
        sums,
        &g,
        injection::BUBBLE_INJECTION_TIME_S,
        i.injection_time_s.iter().map(|b| b.1),
        "s",
    )?;
    Ok(())
}

/// Writes snapshot `s` as group `NNNN` (`k`) of `g`.
fn write_snapshot(sums: &mut Digests, g: &Group, k: usize, s: &Snapshot) -> hdf5::Result<()> {
    let sg = g.create_group(&snapshots::name(k))?;
    scalar_attr(&sg, snapshots::TIME_S, s.time_s)?;
    dataset(sums, &sg, snapshots::ID, s.id.as_slice().into(), None)?;
    dataset(
        sums,
        &sg,
        snapshots::KIND,
        Array1::from_elem(s.id.len(), 1u8).view(),
        None,
    )?;
    dataset(
        sums,
        &sg,
        snapshots::RADIUS_M,
        s.radius_m.as_slice().into(),
        Some("m"),
    )?;
    vec3_dataset(
        sums,
        &sg,
        snapshots::POSITION_M,
        s.position_m.iter().copied(),
        "m",
    )?;
    vec3_dataset(
        sums,
        &sg,
        snapshots::VELOCITY_M_S,
        s.velocity_m_s.iter().copied(),
        "m/s",
    )
}

fn read_snapshot(sg: &Group) -> hdf5::Result<Snapshot> {
    Ok(Snapshot {
        time_s: sg.attr(snapshots::TIME_S)?.read_scalar()?,
        id: read_u64(sg, snapshots::ID)?,
        radius_m: read_f64(sg, snapshots::RADIUS_M)?,
        position_m: read_vec3(sg, snapshots::POSITION_M)?,
        velocity_m_s: read_vec3(sg, snapshots::VELOCITY_M_S)?,
    })
}

/// Copies the snapshots of `from` into `to` one at a time (memory stays that of one
/// snapshot), read and written again as [`write_snapshot`] writes them. Not with
/// H5Ocopy: libhdf5 1.10 crashes inside it when the disk fills (issue 15), while
/// these writes fail with an error. Each copy must have the checksum entries this
/// run holds for that snapshot: it is the one the run wrote or read.
fn copy_snapshots(sums: &mut Digests, from: &SnapshotFile, to: &Group) -> hdf5::Result<()> {
    let source = match &from.held.0 {
        Some(file) => file.clone(),
        None => File::open(&from.path)?,
    };
    let groups = source.group(snapshots::GROUP)?;
    for k in 0..from.count {
        let name = snapshots::name(k);
        write_snapshot(sums, to, k, &read_snapshot(&groups.group(&name)?)?)?;
        let prefix = format!("/{}/{name}/", snapshots::GROUP);
        if sums.under(&prefix) != from.digests.under(&prefix) {
            return Err(format!(
                "snapshot {name} of {} is not the one this run wrote or read (its values differ)",
                from.path.display()
            )
            .into());
        }
    }
    Ok(())
}

fn read_f64(g: &Group, name: &str) -> hdf5::Result<Vec<f64>> {
    Ok(g.dataset(name)?.read_1d::<f64>()?.to_vec())
}

fn read_u64(g: &Group, name: &str) -> hdf5::Result<Vec<u64>> {
    Ok(g.dataset(name)?.read_1d::<u64>()?.to_vec())
}

fn read_vec3(g: &Group, name: &str) -> hdf5::Result<Vec<Vec3>> {
    let a: Array2<f64> = g.dataset(name)?.read_2d()?;
    Ok(a.rows()
        .into_iter()
        .map(|r| Vec3::new(r[0], r[1], r[2]))
        .collect())
}

/// Reads the record of a sparge checkpoint, every snapshot included.
pub fn read_record(file: &File) -> hdf5::Result<Record> {
    read_record_parts(file, None, false)
}

/// Reads the record of the sparge checkpoint at `path` to resume it: the
/// snapshots stay in the file (to be copied into the next checkpoint); `sums`
/// are the file's checksum entries (from reading it).
pub fn read_record_to_resume(file: &File, path: &Path, sums: &Digests) -> hdf5::Result<Record> {
    read_record_parts(file, Some((path, sums)), false)
}

/// The record of a finished run to extend, as an uninterrupted longer run would hold
/// it at the same step: without the counter row and the snapshot that finishing
/// added at its last step when that step was not one of their intervals
/// (`extra_counter_row`, `extra_snapshot`).
pub fn read_record_to_extend(
    file: &File,
    path: &Path,
    sums: &Digests,
    extra_counter_row: bool,
    extra_snapshot: bool,
) -> hdf5::Result<Record> {
    let mut record = read_record_parts(file, Some((path, sums)), extra_snapshot)?;
    if extra_counter_row {
        record.counters.pop();
    }
    Ok(record)
}

fn read_record_parts(
    file: &File,
    snapshots_left_in: Option<(&Path, &Digests)>,
    leave_last_snapshot: bool,
) -> hdf5::Result<Record> {
    let g = file.group(exits::GROUP)?;
    let (id, x, y, t, ti) = (
        read_u64(&g, exits::ID)?,
        read_f64(&g, exits::X_M)?,
        read_f64(&g, exits::Y_M)?,
        read_f64(&g, exits::TIME_S)?,
        read_f64(&g, exits::INJECTION_TIME_S)?,
    );
    let exits = (0..id.len())
        .map(|k| Exit {
            id: id[k],
            x_m: x[k],
            y_m: y[k],
            time_s: t[k],
            injection_time_s: ti[k],
        })
        .collect();
    let g = file.group(trajectories::GROUP)?;
    let (id, t, p) = (
        read_u64(&g, trajectories::ID)?,
        read_f64(&g, trajectories::TIME_S)?,
        read_vec3(&g, trajectories::POSITION_M)?,
    );
    let track = (0..id.len())
        .map(|k| TrackPoint {
            id: id[k],
            time_s: t[k],
            position_m: p[k],
        })
        .collect();
    let g = file.group(counters::GROUP)?;
    let (t, inj, ven, inb, lost) = (
        read_f64(&g, counters::TIME_S)?,
        read_u64(&g, counters::INJECTED)?,
        read_u64(&g, counters::VENTED)?,
        read_u64(&g, counters::IN_BOX)?,
        read_u64(&g, counters::LOST)?,
    );
    let counters = (0..t.len())
        .map(|k| {
            (
                t[k],
                Counts {
                    injected: inj[k],
                    vented: ven[k],
                    in_box: inb[k],
                    lost: lost[k],
                },
            )
        })
        .collect();
    let g = file.group(snapshots::GROUP)?;
    let mut names = g.member_names()?;
    names.sort();
    if leave_last_snapshot {
        names.pop();
    }
    let mut snapshots = Vec::new();
    let mut earlier_snapshots = None;
    if let (Some((path, sums)), Some(last)) = (snapshots_left_in, names.last()) {
        let last_time_s = g.group(last)?.attr(snapshots::TIME_S)?.read_scalar()?;
        earlier_snapshots = Some(SnapshotFile {
            path: path.to_path_buf(),
            count: names.len(),
            last_time_s,
            held: HeldFile(Some(file.clone()), Stamp::of(path).ok()),
            digests: snapshot_digests(sums, names.len()),
        });
        names.clear();
    }
    for name in names {
        snapshots.push(read_snapshot(&g.group(&name)?)?);
    }
    let g = file.group(injection::GROUP)?;
    let ids = read_u64(&g, injection::BUBBLE_ID)?;
    let times = read_f64(&g, injection::BUBBLE_INJECTION_TIME_S)?;
    let injection = Injection {
        requested: g.attr(injection::REQUESTED)?.read_scalar()?,
        pending: g.attr(injection::PENDING)?.read_scalar()?,
        dropped: g.attr(injection::DROPPED)?.read_scalar()?,
        first_bubble_id: g.attr(injection::FIRST_BUBBLE_ID)?.read_scalar()?,
        removed_soil: g.attr(injection::REMOVED_SOIL)?.read_scalar()?,
        injection_time_s: ids.into_iter().zip(times).collect(),
    };
    let lost = g.attr(injection::LOST)?.read_scalar()?;
    Ok(Record {
        exits,
        track,
        counters,
        snapshots,
        earlier_snapshots,
        injection,
        lost,
    })
}
