//! Reader of a `sparge` result file: the part of the checkpoint layout that
//! `analyze` needs, checked once at the edge into plain typed arrays.
//!
//! Owns the schema below (documented for users and for the `sparge` stage in
//! `docs/ANALYZE.md`). A missing group, dataset or attribute is a clear error that
//! names it; a length mismatch between datasets of one group is an error too. To add
//! an input: add the field here, read it in [`SpargeResult::open`], document it in
//! `docs/ANALYZE.md`.
//!
//! | path | type, shape | meaning |
//! | --- | --- | --- |
//! | `@stage` | string | `"sparge"` (anything else is refused) |
//! | `@config_yaml` | string | resolved YAML config (`box: {x_m, y_m, z_m}`, `water: {surface_z_m}`) |
//! | `@time_s` | f64 | simulated time at the end of the run, s |
//! | `@nozzle_center_m` | f64 (3) | nozzle centre x, y, z, m |
//! | `@nozzle_size_m` | f64 (3) | nozzle box edge lengths, m |
//! | `/exits/{id, x_m, y_m, time_s, injection_time_s}` | u64 / f64 (E) | every vented bubble once |
//! | `/trajectories/{id, time_s}` | u64 / f64 (T) | sampled bubble positions, time-ordered per bubble |
//! | `/trajectories/position_m` | f64 (T, 3) | the positions |
//! | `/counters/{time_s, injected, vented, in_box}` | f64 / integer (C) | running counts |

use crate::checkpoint::checksum::{Digests, Element};
use crate::checkpoint::sparge_layout::{counters, exits, trajectories, NOZZLE_CENTER_M, NOZZLE_SIZE_M};
use crate::config::Node;
use anyhow::{anyhow, bail, Context, Result};
use hdf5::types::{VarLenAscii, VarLenUnicode};
use std::cell::RefCell;
use std::path::{Path, PathBuf};

/// Every vented bubble, once (`/exits`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Exits {
    /// Bubble id.
    pub id: Vec<u64>,
    /// Exit position x, m.
    pub x_m: Vec<f64>,
    /// Exit position y, m.
    pub y_m: Vec<f64>,
    /// Time the bubble touched the water surface, s.
    pub time_s: Vec<f64>,
    /// Time the bubble was injected, s.
    pub injection_time_s: Vec<f64>,
}

impl Exits {
    /// Number of exits.
    pub fn len(&self) -> usize {
        self.id.len()
    }
    /// True when no bubble vented.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }
}

/// Sampled bubble positions over time (`/trajectories`); rows are in time order per
/// bubble, bubbles interleaved.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectories {
    /// Bubble id of each row.
    pub id: Vec<u64>,
    /// Sample time of each row, s.
    pub time_s: Vec<f64>,
    /// Position of each row (x, y, z), m.
    pub position_m: Vec<[f64; 3]>,
}

/// Running counts (`/counters`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counters {
    /// Sample time, s.
    pub time_s: Vec<f64>,
    /// Bubbles injected so far.
    pub injected: Vec<u64>,
    /// Bubbles vented so far.
    pub vented: Vec<u64>,
    /// Bubbles in the box at that time.
    pub in_box: Vec<u64>,
}

/// What `analyze` reads from one sparge result file.
#[derive(Clone, Debug)]
pub struct SpargeResult {
    /// The file it was read from.
    pub path: PathBuf,
    /// The resolved configuration text.
    pub config_yaml: String,
    /// The configuration, parsed generically (for `--sweep-key`).
    pub config: Node,
    /// Simulated time at the end of the run, s.
    pub time_s: f64,
    /// Box edge lengths x, y, z, m (x and y centred on 0, z up from the floor).
    pub box_m: [f64; 3],
    /// Height of the water surface above the floor, m (the box top when unset).
    pub surface_z_m: f64,
    /// Nozzle centre, m.
    pub nozzle_center_m: [f64; 3],
    /// Nozzle edge lengths, m.
    pub nozzle_size_m: [f64; 3],
    /// The vented bubbles.
    pub exits: Exits,
    /// Sampled trajectories.
    pub trajectories: Trajectories,
    /// Running counts.
    pub counters: Counters,
    /// Mean height of the soil bed surface, m, from the soil of `/particles`
    /// (`measure::bed_height_m`); `None` without soil there (not needed: figures
    /// only).
    pub bed_height_m: Option<f64>,
}

impl SpargeResult {
    /// Reads and checks a sparge result file.
    pub fn open(path: &Path) -> Result<SpargeResult> {
        read(path).with_context(|| format!("reading sparge result {}", path.display()))
    }
}

fn read(path: &Path) -> Result<SpargeResult> {
    crate::checkpoint::probe_file(path)?;
    let file = hdf5::File::open(path).map_err(|e| anyhow!("cannot open as HDF5: {e}"))?;
    // One pass: the checksum entries of the datasets read below are made from the
    // values as read; the checksum check reads only the others. Its verdict comes
    // first, as when it was a pass of its own.
    let sums = RefCell::new(Digests::default());
    let contents = read_contents(path, &file, &sums);
    if let crate::checkpoint::checksum::Verdict::Differs { stored, computed } =
        crate::checkpoint::checksum::verify_with(&file, sums.into_inner())
            .map_err(|e| anyhow!("checking the checksum: {e}"))?
            .0
    {
        bail!(
            "the datasets do not match the stored checksum (root attribute `content_sha256` {stored}, computed \
             {computed}): the file was changed or damaged after it was written"
        );
    }
    contents
}

fn read_contents(path: &Path, file: &hdf5::File, sums: &RefCell<Digests>) -> Result<SpargeResult> {
    let vec_f64 = |g: &hdf5::Group, group: &str, name: &str| vec_f64(sums, g, group, name);
    let vec_u64 = |g: &hdf5::Group, group: &str, name: &str| vec_u64(sums, g, group, name);
    let stage = str_attr(file, "stage")?;
    if stage != "sparge" {
        bail!("attribute `stage` is {stage:?}, expected \"sparge\" (analyze reads sparge results)");
    }
    let config_yaml = str_attr(file, "config_yaml")?;
    // Keys under the names of earlier builds are found by their current names too.
    let config = Node::parse(&config_yaml)
        .context("parsing attribute `config_yaml`")?
        .with_current_names();
    let time_s = f64_attr(file, "time_s")?;
    let box_m = [
        config_number(&config, "box.x_m")?,
        config_number(&config, "box.y_m")?,
        config_number(&config, "box.z_m")?,
    ];
    if box_m.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        bail!("config box {box_m:?} m is not a positive size");
    }
    let surface_z_m = match config.get("water.surface_z_m").and_then(Node::as_f64) {
        Some(z) => z,
        None => box_m[2],
    };
    let nozzle_center_m = vec3_attr(file, NOZZLE_CENTER_M)?;
    let nozzle_size_m = vec3_attr(file, NOZZLE_SIZE_M)?;

    let g = group(file, exits::GROUP)?;
    let exits = Exits {
        id: vec_u64(&g, exits::GROUP, exits::ID)?,
        x_m: vec_f64(&g, exits::GROUP, exits::X_M)?,
        y_m: vec_f64(&g, exits::GROUP, exits::Y_M)?,
        time_s: vec_f64(&g, exits::GROUP, exits::TIME_S)?,
        injection_time_s: vec_f64(&g, exits::GROUP, exits::INJECTION_TIME_S)?,
    };
    same_len(
        exits::GROUP,
        &[
            (exits::ID, exits.id.len()),
            (exits::X_M, exits.x_m.len()),
            (exits::Y_M, exits.y_m.len()),
            (exits::TIME_S, exits.time_s.len()),
            (exits::INJECTION_TIME_S, exits.injection_time_s.len()),
        ],
    )?;

    let g = group(file, trajectories::GROUP)?;
    let id = vec_u64(&g, trajectories::GROUP, trajectories::ID)?;
    let t = vec_f64(&g, trajectories::GROUP, trajectories::TIME_S)?;
    let pos = dataset(&g, trajectories::GROUP, trajectories::POSITION_M)?;
    let shape = pos.shape();
    let rows_of_3 = shape.len() == 2 && shape[1] == 3;
    let empty = shape.len() == 1 && shape[0] == 0;
    if !(rows_of_3 || empty) {
        bail!("/trajectories/position_m has shape {shape:?}, expected (T, 3)");
    }
    let flat: Vec<f64> = pos
        .read_raw()
        .map_err(|e| anyhow!("reading /trajectories/position_m: {e}"))?;
    sums.borrow_mut().add_read(&pos, &flat);
    let position_m: Vec<[f64; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    same_len(
        trajectories::GROUP,
        &[
            (trajectories::ID, id.len()),
            (trajectories::TIME_S, t.len()),
            (trajectories::POSITION_M, position_m.len()),
        ],
    )?;
    let trajectories = Trajectories {
        id,
        time_s: t,
        position_m,
    };

    let g = group(file, counters::GROUP)?;
    let counters = Counters {
        time_s: vec_f64(&g, counters::GROUP, counters::TIME_S)?,
        injected: vec_u64(&g, counters::GROUP, counters::INJECTED)?,
        vented: vec_u64(&g, counters::GROUP, counters::VENTED)?,
        in_box: vec_u64(&g, counters::GROUP, counters::IN_BOX)?,
    };
    same_len(
        counters::GROUP,
        &[
            (counters::TIME_S, counters.time_s.len()),
            (counters::INJECTED, counters.injected.len()),
            (counters::VENTED, counters.vented.len()),
            (counters::IN_BOX, counters.in_box.len()),
        ],
    )?;

    Ok(SpargeResult {
        path: path.to_path_buf(),
        config_yaml,
        config,
        time_s,
        box_m,
        surface_z_m,
        nozzle_center_m,
        nozzle_size_m,
        exits,
        trajectories,
        counters,
        bed_height_m: bed_height_m(file, box_m, sums),
    })
}

/// The bed surface of the soil rows of `/particles`, if any.
fn bed_height_m(file: &hdf5::File, box_m: [f64; 3], sums: &RefCell<Digests>) -> Option<f64> {
    fn read<T: hdf5::H5Type + Element>(
        g: &hdf5::Group,
        name: &str,
        sums: &RefCell<Digests>,
    ) -> Option<Vec<T>> {
        let ds = g.dataset(name).ok()?;
        let v: Vec<T> = ds.read_raw().ok()?;
        sums.borrow_mut().add_read(&ds, &v);
        Some(v)
    }
    let g = file.group("particles").ok()?;
    let kind: Vec<u8> = read(&g, "kind", sums)?;
    let r: Vec<f64> = read(&g, "radius_m", sums)?;
    let p: Vec<f64> = read(&g, "position_m", sums)?;
    if r.len() != kind.len() || p.len() != 3 * kind.len() {
        return None;
    }
    let soil: Vec<usize> = (0..kind.len()).filter(|&i| kind[i] == 0).collect();
    let positions: Vec<crate::math::Vec3> = soil
        .iter()
        .map(|&i| crate::math::Vec3::new(p[3 * i], p[3 * i + 1], p[3 * i + 2]))
        .collect();
    let radii: Vec<f64> = soil.iter().map(|&i| r[i]).collect();
    let footprint = crate::math::Aabb {
        min_m: crate::math::Vec3::new(-0.5 * box_m[0], -0.5 * box_m[1], 0.0),
        max_m: crate::math::Vec3::new(0.5 * box_m[0], 0.5 * box_m[1], box_m[2]),
    };
    crate::measure::bed_height_of(&positions, &radii, &footprint)
}

fn missing(what: &str) -> anyhow::Error {
    anyhow!("missing {what} (see docs/ANALYZE.md for the sparge result schema)")
}

fn str_attr(file: &hdf5::File, name: &str) -> Result<String> {
    let a = file
        .attr(name)
        .map_err(|_| missing(&format!("root attribute `{name}`")))?;
    if let Ok(v) = a.read_scalar::<VarLenUnicode>() {
        return Ok(v.as_str().to_string());
    }
    if let Ok(v) = a.read_scalar::<VarLenAscii>() {
        return Ok(v.as_str().to_string());
    }
    bail!("root attribute `{name}` is not a variable-length string")
}

fn f64_attr(file: &hdf5::File, name: &str) -> Result<f64> {
    let a = file
        .attr(name)
        .map_err(|_| missing(&format!("root attribute `{name}`")))?;
    a.read_scalar::<f64>()
        .map_err(|e| anyhow!("root attribute `{name}`: {e}"))
}

fn vec3_attr(file: &hdf5::File, name: &str) -> Result<[f64; 3]> {
    let a = file
        .attr(name)
        .map_err(|_| missing(&format!("root attribute `{name}`")))?;
    let v: Vec<f64> = a
        .read_raw()
        .map_err(|e| anyhow!("root attribute `{name}`: {e}"))?;
    match v.as_slice() {
        [x, y, z] => Ok([*x, *y, *z]),
        _ => bail!("root attribute `{name}` has {} values, expected 3", v.len()),
    }
}

fn config_number(config: &Node, key: &str) -> Result<f64> {
    config
        .get(key)
        .and_then(Node::as_f64)
        .ok_or_else(|| anyhow!("config_yaml has no number at `{key}`"))
}

fn group(file: &hdf5::File, name: &str) -> Result<hdf5::Group> {
    file.group(name).map_err(|_| missing(&format!("group /{name}")))
}

fn dataset(g: &hdf5::Group, group: &str, name: &str) -> Result<hdf5::Dataset> {
    g.dataset(name)
        .map_err(|_| missing(&format!("dataset /{group}/{name}")))
}

fn vec_f64(sums: &RefCell<Digests>, g: &hdf5::Group, group: &str, name: &str) -> Result<Vec<f64>> {
    let ds = dataset(g, group, name)?;
    let v = ds
        .read_raw::<f64>()
        .map_err(|e| anyhow!("reading /{group}/{name} as f64: {e}"))?;
    sums.borrow_mut().add_read(&ds, &v);
    Ok(v)
}

fn vec_u64(sums: &RefCell<Digests>, g: &hdf5::Group, group: &str, name: &str) -> Result<Vec<u64>> {
    let ds = dataset(g, group, name)?;
    let v = ds
        .read_raw::<u64>()
        .map_err(|e| anyhow!("reading /{group}/{name} as an unsigned integer: {e}"))?;
    sums.borrow_mut().add_read(&ds, &v);
    Ok(v)
}

fn same_len(group: &str, lens: &[(&str, usize)]) -> Result<()> {
    if let Some((first, n)) = lens.first() {
        for (name, m) in &lens[1..] {
            if m != n {
                bail!("/{group}/{name} has {m} rows but /{group}/{first} has {n}");
            }
        }
    }
    Ok(())
}
