//! ParaView sidecars: an XDMF 3 file beside an HDF5 checkpoint that describes its
//! particles as point clouds read in place from the HDF5 file, plus the box as an
//! outline. Written for ParaView's default XDMF reader (Xdmf3ReaderS), which draws a
//! Polyvertex grid only with explicit connectivity, crashes on empty grids, and
//! reads a row range of a dataset through the `FILE:/path|start:stride:count:dims`
//! hyperslab syntax. `tests/paraview.rs` loads every kind of sidecar in ParaView.
//!
//! Owns [`write_xdmf_sidecar`]. Each time step is a spatial collection of up to
//! three grids:
//! - `soil`: the rows of `/particles` with `kind` 0 (the first rows: ids are sorted
//!   and bubbles get larger ids than the soil);
//! - `bubbles`: the other rows of `/particles`, or a bubble snapshot
//!   (`/snapshots/NNNN/`, same datasets as `/particles`, a `time_s` attribute);
//! - `outline`: line segments (inline, with a cell array `part`: 0 box, 1 nozzle,
//!   2 water surface) from the configuration stored in the file.
//!
//! A grid with no particles is left out. A file with snapshots becomes a temporal
//! collection: one step per snapshot (the fixed soil and the outline of the first
//! step included by reference, `xi:include`, into the others) and the final state.
//! When `kind` is not one run of soil followed by bubbles, all of `/particles` is
//! one grid `particles`. To show another per-particle dataset, add its name to
//! [`POINT_DATA`]; the glyph view is `scripts/paraview-view.py`.

use crate::checkpoint::sparge_layout::snapshots;
use anyhow::{anyhow, bail, Context, Result};
use hdf5::types::{FloatSize, IntSize, TypeDescriptor};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Per-particle datasets shown as point data when present: name and whether it is a
/// 3-vector.
pub const POINT_DATA: [(&str, bool); 5] = [
    ("radius_m", false),
    ("kind", false),
    ("velocity_m_s", true),
    ("id", false),
    ("angular_velocity_rad_s", true),
];

/// Positions dataset name inside a particle group.
pub const POSITION: &str = "position_m";

/// Values of the outline's cell array `part`.
pub const PART_BOX: u8 = 0;
/// See [`PART_BOX`].
pub const PART_NOZZLE: u8 = 1;
/// See [`PART_BOX`].
pub const PART_WATER_SURFACE: u8 = 2;

/// A point grid: rows `start..start + count` of the datasets of an HDF5 group
/// whose datasets have `total` rows.
#[derive(Clone, Debug)]
struct PointGrid {
    name: &'static str,
    group: String,
    start: usize,
    count: usize,
    total: usize,
}

/// One grid of a time step.
#[derive(Clone, Debug)]
enum Block {
    Points(PointGrid),
    Outline,
    /// The grid at this position (1-based, among the elements) of the first step.
    Include(usize),
}

/// One time step (or the only one).
struct Step {
    time_s: f64,
    blocks: Vec<Block>,
}

/// Line segments of the outline: end points and the part of each segment.
#[derive(Debug, Default)]
struct Outline {
    points: Vec<[f64; 3]>,
    part: Vec<u8>,
}

impl Outline {
    /// The 12 edges of an axis-aligned box.
    fn cuboid(&mut self, lo: [f64; 3], hi: [f64; 3], part: u8) {
        let corner = |i: usize| {
            [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]
        };
        for a in 0..8usize {
            for bit in [1, 2, 4] {
                if a & bit == 0 {
                    self.segment(corner(a), corner(a | bit), part);
                }
            }
        }
    }

    /// The 4 edges of a horizontal rectangle at height `z`.
    fn rectangle(&mut self, lo: [f64; 2], hi: [f64; 2], z: f64, part: u8) {
        let c = [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]];
        for k in 0..4 {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            self.segment([a[0], a[1], z], [b[0], b[1], z], part);
        }
    }

    fn segment(&mut self, a: [f64; 3], b: [f64; 3], part: u8) {
        self.points.push(a);
        self.points.push(b);
        self.part.push(part);
    }
}

/// Writes `<file>.xdmf` beside the HDF5 file `h5_path` (replacing an old one) and
/// returns its path. Fails when the file has no `/particles/position_m` of shape
/// (N, 3).
pub fn write_xdmf_sidecar(h5_path: &Path) -> Result<PathBuf> {
    let out = h5_path.with_extension("xdmf");
    let text = xdmf_text(h5_path).with_context(|| format!("XDMF sidecar for {}", h5_path.display()))?;
    let tmp = out.with_extension("xdmf.tmp");
    if let Err(e) = std::fs::write(&tmp, text) {
        // A full disk must not keep the part written (a periodic sidecar's failure
        // is only a warning: the run goes on).
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("writing {}", tmp.display()));
    }
    std::fs::rename(&tmp, &out).with_context(|| format!("renaming to {}", out.display()))?;
    Ok(out)
}

/// Rows of a particle group (of `position_m`).
fn rows(file: &hdf5::File, group: &str) -> Result<usize> {
    let pos = file
        .dataset(&format!("{group}/{POSITION}"))
        .map_err(|_| anyhow!("no dataset {group}/{POSITION}"))?;
    let shape = pos.shape();
    if shape.len() != 2 || shape[1] != 3 {
        bail!("{group}/{POSITION} has shape {shape:?}, expected (N, 3)");
    }
    Ok(shape[0])
}

/// How many leading rows of `/particles` are soil, when `kind` is a run of 0s
/// followed by non-zeros only.
fn soil_rows(file: &hdf5::File, n: usize) -> Option<usize> {
    let kind: Vec<u8> = file.dataset("particles/kind").ok()?.read_raw().ok()?;
    if kind.len() != n {
        return None;
    }
    let soil = kind.iter().take_while(|&&k| k == 0).count();
    kind[soil..].iter().all(|&k| k != 0).then_some(soil)
}

/// The outline from the configuration stored in the file: the box (floor to
/// `box.z_m`), the nozzle box and the water surface. `None` when the file holds no
/// readable configuration.
fn outline(file: &hdf5::File) -> Option<Outline> {
    let yaml: String = file
        .attr("config_yaml")
        .ok()?
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .ok()?
        .to_string();
    let config = crate::config::load_str(&yaml, "config_yaml", &[]).ok()?;
    let (hx, hy) = (config.r#box.x_m / 2.0, config.r#box.y_m / 2.0);
    let mut o = Outline::default();
    o.cuboid([-hx, -hy, 0.0], [hx, hy, config.r#box.z_m], PART_BOX);
    let nozzle = crate::scene::nozzle_box(&config.nozzle);
    o.cuboid(nozzle.min_m.to_array(), nozzle.max_m.to_array(), PART_NOZZLE);
    if let Some(z) = config.water.surface_z_m {
        o.rectangle([-hx, -hy], [hx, hy], z, PART_WATER_SURFACE);
    }
    Some(o)
}

/// The XDMF text describing `h5_path` (data referenced by the file's name, so the
/// sidecar must stay beside it).
pub fn xdmf_text(h5_path: &Path) -> Result<String> {
    let file = hdf5::File::open(h5_path).map_err(|e| anyhow!("cannot open as HDF5: {e}"))?;
    let fname = h5_path
        .file_name()
        .and_then(|s| s.to_str())
        .ok_or_else(|| anyhow!("file name is not valid UTF-8"))?;
    let final_time = file.attr("time_s").ok().and_then(|a| a.read_scalar::<f64>().ok());
    if file.group("particles").is_err() {
        bail!("no group /particles");
    }
    let n = rows(&file, "/particles")?;
    let soil = soil_rows(&file, n);
    let outline = outline(&file);
    let whole = |name, start, count| PointGrid {
        name,
        group: "/particles".into(),
        start,
        count,
        total: n,
    };

    // Snapshots: (group, time).
    let mut snapshots = Vec::new();
    if let Ok(snaps) = file.group(snapshots::GROUP) {
        let mut names = snaps
            .member_names()
            .map_err(|e| anyhow!("listing /snapshots: {e}"))?;
        names.sort();
        for name in names {
            let g = snaps
                .group(&name)
                .map_err(|e| anyhow!("/snapshots/{name}: {e}"))?;
            let t = g
                .attr(snapshots::TIME_S)
                .ok()
                .and_then(|a| a.read_scalar::<f64>().ok());
            snapshots.push((format!("/{}/{name}", snapshots::GROUP), t));
        }
    }
    let last_snapshot_time = snapshots
        .iter()
        .filter_map(|s| s.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let add_final = snapshots.is_empty() || final_time.is_none_or(|t| t > last_snapshot_time);

    // The blocks every step shares (the fixed soil, the outline), and the final state.
    let mut shared = Vec::new();
    let mut final_blocks = Vec::new();
    match soil {
        Some(s) => {
            if s > 0 {
                shared.push(Block::Points(whole("soil", 0, s)));
            }
            if n > s {
                final_blocks.push(Block::Points(whole("bubbles", s, n - s)));
            }
        }
        None => final_blocks.push(Block::Points(whole("particles", 0, n))),
    }
    if outline.is_some() {
        shared.push(Block::Outline);
    }

    let mut steps = Vec::new();
    for (k, (group, t)) in snapshots.iter().enumerate() {
        let count = rows(&file, group)?;
        let mut blocks = shared.clone();
        if count > 0 {
            blocks.push(Block::Points(PointGrid {
                name: "bubbles",
                group: group.clone(),
                start: 0,
                count,
                total: count,
            }));
        }
        steps.push(Step {
            time_s: t.unwrap_or(k as f64),
            blocks,
        });
    }
    if add_final {
        let mut blocks = shared.clone();
        blocks.extend(final_blocks);
        steps.push(Step {
            time_s: final_time.unwrap_or(snapshots.len() as f64),
            blocks,
        });
    }
    // Later steps include the shared grids of the first (positions: after <Time>).
    for step in steps.iter_mut().skip(1) {
        for (i, b) in step.blocks.iter_mut().enumerate().take(shared.len()) {
            *b = Block::Include(i + 2);
        }
    }

    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"utf-8\"?>");
    let _ = writeln!(
        x,
        "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">"
    );
    let _ = writeln!(x, "  <Domain>");
    let temporal = steps.len() > 1;
    let mut pad = 4;
    if temporal {
        let _ = writeln!(
            x,
            "    <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">"
        );
        pad = 6;
    }
    for (k, step) in steps.iter().enumerate() {
        let _ = writeln!(
            x,
            "{:pad$}<Grid Name=\"step {k}\" GridType=\"Collection\" CollectionType=\"Spatial\">",
            ""
        );
        let p2 = pad + 2;
        let _ = writeln!(x, "{:p2$}<Time Value=\"{:e}\"/>", "", step.time_s);
        for b in &step.blocks {
            match b {
                Block::Points(g) => point_grid_xml(&mut x, &file, fname, g, p2)?,
                Block::Outline => outline_xml(&mut x, outline.as_ref().expect("outline read"), p2),
                Block::Include(pos) => {
                    // Xdmf, Domain, series, first step, the grid (only later steps include).
                    let _ = writeln!(x, "{:p2$}<xi:include xpointer=\"element(/1/1/1/1/{pos})\"/>", "");
                }
            }
        }
        let _ = writeln!(x, "{:pad$}</Grid>", "");
    }
    if temporal {
        let _ = writeln!(x, "    </Grid>");
    }
    let _ = writeln!(x, "  </Domain>");
    let _ = writeln!(x, "</Xdmf>");
    Ok(x)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// XDMF number type and precision of a dataset.
fn number_type(ds: &hdf5::Dataset) -> Result<(&'static str, usize)> {
    let d = ds
        .dtype()
        .and_then(|t| t.to_descriptor())
        .map_err(|e| anyhow!("{}: {e}", ds.name()))?;
    let size = |s: IntSize| s as usize;
    Ok(match d {
        TypeDescriptor::Float(FloatSize::U4) => ("Float", 4),
        TypeDescriptor::Float(FloatSize::U8) => ("Float", 8),
        TypeDescriptor::Integer(IntSize::U1) => ("Char", 1),
        TypeDescriptor::Unsigned(IntSize::U1) => ("UChar", 1),
        TypeDescriptor::Integer(s) => ("Int", size(s)),
        TypeDescriptor::Unsigned(s) => ("UInt", size(s)),
        TypeDescriptor::Boolean => ("UChar", 1),
        other => bail!("{}: type {other} has no XDMF number type", ds.name()),
    })
}

/// A data item reading rows `g.start..g.start + g.count` of `ds` (all of it when
/// that is the whole dataset; else through the hyperslab suffix).
fn data_item(
    x: &mut String,
    ds: &hdf5::Dataset,
    fname: &str,
    path: &str,
    g: &PointGrid,
    pad: usize,
) -> Result<()> {
    let (nt, prec) = number_type(ds)?;
    let shape = ds.shape();
    let mut dims = vec![g.count];
    dims.extend_from_slice(&shape[1..]);
    let join = |v: &[usize]| v.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(" ");
    let slab = if g.start == 0 && g.count == g.total {
        String::new()
    } else {
        let rank = shape.len();
        let mut start = vec![0; rank];
        start[0] = g.start;
        format!(
            "|{}:{}:{}:{}",
            join(&start),
            join(&vec![1; rank]),
            join(&dims),
            join(&shape)
        )
    };
    let _ = writeln!(
        x,
        "{:pad$}<DataItem Dimensions=\"{}\" NumberType=\"{nt}\" Precision=\"{prec}\" Format=\"HDF\">{}:{}{slab}</DataItem>",
        "",
        join(&dims),
        escape(fname),
        escape(path)
    );
    Ok(())
}

/// Inline integers `0..n` (the Polyvertex connectivity), 20 to a line.
fn iota_item(x: &mut String, n: usize, pad: usize) {
    let _ = write!(
        x,
        "{:pad$}<DataItem Dimensions=\"{n}\" NumberType=\"Int\" Precision=\"4\" Format=\"XML\">",
        ""
    );
    for i in 0..n {
        let sep = if i == 0 {
            ""
        } else if i % 20 == 0 {
            "\n"
        } else {
            " "
        };
        let _ = write!(x, "{sep}{i}");
    }
    let _ = writeln!(x, "</DataItem>");
}

fn point_grid_xml(x: &mut String, file: &hdf5::File, fname: &str, g: &PointGrid, pad: usize) -> Result<()> {
    let group = file.group(&g.group).map_err(|e| anyhow!("{}: {e}", g.group))?;
    let pos = group
        .dataset(POSITION)
        .map_err(|_| anyhow!("no dataset {}/{POSITION}", g.group))?;
    let (p2, p4) = (pad + 2, pad + 4);
    let _ = writeln!(x, "{:pad$}<Grid Name=\"{}\" GridType=\"Uniform\">", "", g.name);
    let _ = writeln!(
        x,
        "{:p2$}<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\">",
        "", g.count
    );
    iota_item(x, g.count, p4);
    let _ = writeln!(x, "{:p2$}</Topology>", "");
    let _ = writeln!(x, "{:p2$}<Geometry GeometryType=\"XYZ\">", "");
    data_item(x, &pos, fname, &format!("{}/{POSITION}", g.group), g, p4)?;
    let _ = writeln!(x, "{:p2$}</Geometry>", "");
    for (name, vector) in POINT_DATA {
        let Ok(ds) = group.dataset(name) else { continue };
        let s = ds.shape();
        let ok = if vector {
            s.len() == 2 && s[0] == g.total && s[1] == 3
        } else {
            s.len() == 1 && s[0] == g.total
        };
        if !ok {
            continue;
        }
        let kind = if vector { "Vector" } else { "Scalar" };
        let _ = writeln!(
            x,
            "{:p2$}<Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">",
            ""
        );
        data_item(x, &ds, fname, &format!("{}/{name}", g.group), g, p4)?;
        let _ = writeln!(x, "{:p2$}</Attribute>", "");
    }
    let _ = writeln!(x, "{:pad$}</Grid>", "");
    Ok(())
}

fn outline_xml(x: &mut String, o: &Outline, pad: usize) {
    let (p2, p4) = (pad + 2, pad + 4);
    let segments = o.part.len();
    let _ = writeln!(x, "{:pad$}<Grid Name=\"outline\" GridType=\"Uniform\">", "");
    let _ = writeln!(
        x,
        "{:p2$}<Topology TopologyType=\"Polyline\" NumberOfElements=\"{segments}\" NodesPerElement=\"2\">",
        ""
    );
    iota_item(x, o.points.len(), p4);
    let _ = writeln!(x, "{:p2$}</Topology>", "");
    let _ = writeln!(x, "{:p2$}<Geometry GeometryType=\"XYZ\">", "");
    let _ = write!(
        x,
        "{:p4$}<DataItem Dimensions=\"{} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">",
        "",
        o.points.len()
    );
    for (i, p) in o.points.iter().enumerate() {
        let sep = if i == 0 { "" } else { "\n" };
        let _ = write!(x, "{sep}{:e} {:e} {:e}", p[0], p[1], p[2]);
    }
    let _ = writeln!(x, "</DataItem>");
    let _ = writeln!(x, "{:p2$}</Geometry>", "");
    let _ = writeln!(
        x,
        "{:p2$}<Attribute Name=\"part\" AttributeType=\"Scalar\" Center=\"Cell\">",
        ""
    );
    let _ = write!(
        x,
        "{:p4$}<DataItem Dimensions=\"{segments}\" NumberType=\"UChar\" Precision=\"1\" Format=\"XML\">",
        ""
    );
    let parts: Vec<String> = o.part.iter().map(|p| p.to_string()).collect();
    let _ = writeln!(x, "{}</DataItem>", parts.join(" "));
    let _ = writeln!(x, "{:p2$}</Attribute>", "");
    let _ = writeln!(x, "{:pad$}</Grid>", "");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cuboid_has_twelve_edges_of_the_box() {
        let mut o = Outline::default();
        o.cuboid([0.0, 0.0, 0.0], [1.0, 2.0, 3.0], PART_BOX);
        assert_eq!(o.part.len(), 12);
        let total: f64 = o
            .points
            .chunks(2)
            .map(|s| (0..3).map(|i| (s[1][i] - s[0][i]).abs()).sum::<f64>())
            .sum();
        assert_eq!(total, 4.0 * (1.0 + 2.0 + 3.0));
        o.rectangle([0.0, 0.0], [1.0, 2.0], 0.5, PART_WATER_SURFACE);
        assert_eq!(o.part.len(), 16);
        assert!(o.points[24..].iter().all(|p| p[2] == 0.5));
    }

    #[test]
    fn iota_lists_every_index() {
        let mut x = String::new();
        iota_item(&mut x, 45, 0);
        let body = x.split('>').nth(1).unwrap().split('<').next().unwrap();
        let v: Vec<usize> = body.split_whitespace().map(|s| s.parse().unwrap()).collect();
        assert_eq!(v, (0..45).collect::<Vec<_>>());
    }
}
