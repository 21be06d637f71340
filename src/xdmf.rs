//! ParaView sidecars: an XDMF 3 file beside an HDF5 checkpoint that describes its
//! particles as a point cloud (Polyvertex topology, interleaved XYZ geometry) with
//! their per-particle datasets as point data, read in place from the HDF5 file.
//!
//! Owns [`write_xdmf_sidecar`]. Grids: the checkpoint's `/particles` group, and, when
//! the file has `/snapshots/NNNN/` groups (each with the same datasets as
//! `/particles` and an optional `time_s` attribute), a temporal collection of the
//! snapshots followed by the final state. To show another per-particle dataset, add
//! its name to [`POINT_DATA`].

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

/// One grid of the sidecar: an HDF5 group holding particle datasets.
struct GridSpec {
    name: String,
    group: String,
    time_s: Option<f64>,
}

/// Writes `<file>.xdmf` beside the HDF5 file `h5_path` (replacing an old one) and
/// returns its path. Fails when the file has no `/particles/position_m` of shape
/// (N, 3).
pub fn write_xdmf_sidecar(h5_path: &Path) -> Result<PathBuf> {
    let out = h5_path.with_extension("xdmf");
    let text = xdmf_text(h5_path).with_context(|| format!("XDMF sidecar for {}", h5_path.display()))?;
    let tmp = out.with_extension("xdmf.tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &out).with_context(|| format!("renaming to {}", out.display()))?;
    Ok(out)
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
    let mut grids = Vec::new();
    if let Ok(snaps) = file.group("snapshots") {
        let mut names = snaps
            .member_names()
            .map_err(|e| anyhow!("listing /snapshots: {e}"))?;
        names.sort();
        for n in names {
            let g = snaps.group(&n).map_err(|e| anyhow!("/snapshots/{n}: {e}"))?;
            let t = g.attr("time_s").ok().and_then(|a| a.read_scalar::<f64>().ok());
            grids.push(GridSpec {
                name: format!("snapshot {n}"),
                group: format!("/snapshots/{n}"),
                time_s: t,
            });
        }
    }
    let last_snapshot_time = grids
        .iter()
        .filter_map(|g| g.time_s)
        .fold(f64::NEG_INFINITY, f64::max);
    let add_final = grids.is_empty() || final_time.is_none_or(|t| t > last_snapshot_time);
    if add_final {
        grids.push(GridSpec {
            name: "particles".into(),
            group: "/particles".into(),
            time_s: final_time,
        });
    }

    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"utf-8\"?>");
    let _ = writeln!(
        x,
        "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">"
    );
    let _ = writeln!(x, "  <Domain>");
    let temporal = grids.len() > 1;
    if temporal {
        let _ = writeln!(
            x,
            "    <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">"
        );
    }
    for (i, g) in grids.iter().enumerate() {
        grid_xml(&mut x, &file, fname, g, i, if temporal { 6 } else { 4 })?;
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

fn data_item(x: &mut String, ds: &hdf5::Dataset, fname: &str, path: &str, pad: usize) -> Result<()> {
    let (nt, prec) = number_type(ds)?;
    let dims: Vec<String> = ds.shape().iter().map(|d| d.to_string()).collect();
    let _ = writeln!(
        x,
        "{:pad$}<DataItem Dimensions=\"{}\" NumberType=\"{nt}\" Precision=\"{prec}\" Format=\"HDF\">{}:{}</DataItem>",
        "",
        dims.join(" "),
        escape(fname),
        escape(path)
    );
    Ok(())
}

fn grid_xml(
    x: &mut String,
    file: &hdf5::File,
    fname: &str,
    g: &GridSpec,
    index: usize,
    pad: usize,
) -> Result<()> {
    let group = file.group(&g.group).map_err(|e| anyhow!("{}: {e}", g.group))?;
    let pos = group
        .dataset(POSITION)
        .map_err(|_| anyhow!("no dataset {}/{POSITION}", g.group))?;
    let shape = pos.shape();
    if shape.len() != 2 || shape[1] != 3 {
        bail!("{}/{POSITION} has shape {shape:?}, expected (N, 3)", g.group);
    }
    let n = shape[0];
    let p2 = pad + 2;
    let p4 = pad + 4;
    let _ = writeln!(
        x,
        "{:pad$}<Grid Name=\"{}\" GridType=\"Uniform\">",
        "",
        escape(&g.name)
    );
    let t = g.time_s.unwrap_or(index as f64);
    let _ = writeln!(x, "{:p2$}<Time Value=\"{t:e}\"/>", "");
    let _ = writeln!(
        x,
        "{:p2$}<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\"/>",
        ""
    );
    let _ = writeln!(x, "{:p2$}<Geometry GeometryType=\"XYZ\">", "");
    data_item(x, &pos, fname, &format!("{}/{POSITION}", g.group), p4)?;
    let _ = writeln!(x, "{:p2$}</Geometry>", "");
    for (name, vector) in POINT_DATA {
        let Ok(ds) = group.dataset(name) else { continue };
        let s = ds.shape();
        let ok = if vector {
            s.len() == 2 && s[0] == n && s[1] == 3
        } else {
            s.len() == 1 && s[0] == n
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
        data_item(x, &ds, fname, &format!("{}/{name}", g.group), p4)?;
        let _ = writeln!(x, "{:p2$}</Attribute>", "");
    }
    let _ = writeln!(x, "{:pad$}</Grid>", "");
    Ok(())
}
