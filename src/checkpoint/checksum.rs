//! The checksum of a checkpoint's datasets: SHA-256 over every dataset of the
//! file, in name order, stored as the root attribute `content_sha256` (lower-case
//! hex) and checked when the file is read. It covers the datasets' decoded
//! values (so it does not depend on chunking or compression), their names, types
//! and shapes; attributes are not covered (docs/CHECKPOINT.md gives the exact
//! byte stream, so that another reader can check it).
//!
//! Byte stream, per dataset in lexicographic order of its full path: the path
//! (`/particles/id`) and a NUL; a type tag (`f8`, `u8` for 8-byte unsigned, `u4`,
//! `u2`, `u1`, `str`) and a NUL; the rank and each dimension as little-endian
//! u64; the values in storage order, little-endian, strings as a little-endian
//! u64 byte length and their UTF-8 bytes.

use hdf5::types::{FloatSize, IntSize, TypeDescriptor, VarLenUnicode};
use sha2::{Digest, Sha256};

/// Root attribute holding the checksum.
pub const CHECKSUM_ATTR: &str = "content_sha256";

/// Every dataset's full path under `group` (itself at `prefix`), in no particular
/// order ([`compute`] sorts the full paths).
fn dataset_paths(group: &hdf5::Group, prefix: &str, out: &mut Vec<String>) -> hdf5::Result<()> {
    for name in group.member_names()? {
        let path = format!("{prefix}/{name}");
        if let Ok(g) = group.group(&name) {
            dataset_paths(&g, &path, out)?;
        } else if group.dataset(&name).is_ok() {
            out.push(path);
        }
    }
    Ok(())
}

/// The values of a numeric dataset in storage order, each as its little-endian bytes.
fn little_endian<T: hdf5::H5Type, const N: usize>(
    ds: &hdf5::Dataset,
    to_le_bytes: fn(T) -> [u8; N],
) -> hdf5::Result<Vec<u8>> {
    Ok(ds.read_raw::<T>()?.into_iter().flat_map(to_le_bytes).collect())
}

/// The checksum of the datasets of `file` (see the module doc).
pub fn compute(file: &hdf5::File) -> hdf5::Result<String> {
    let mut paths = Vec::new();
    dataset_paths(file, "", &mut paths)?;
    paths.sort();
    let mut h = Sha256::new();
    for path in &paths {
        let ds = file.dataset(path)?;
        let shape = ds.shape();
        let descriptor = ds.dtype()?.to_descriptor()?;
        let (tag, bytes): (&str, Vec<u8>) = match descriptor {
            TypeDescriptor::Float(FloatSize::U8) => ("f8", little_endian(&ds, f64::to_le_bytes)?),
            TypeDescriptor::Unsigned(IntSize::U8) => ("u8", little_endian(&ds, u64::to_le_bytes)?),
            TypeDescriptor::Unsigned(IntSize::U4) => ("u4", little_endian(&ds, u32::to_le_bytes)?),
            TypeDescriptor::Unsigned(IntSize::U2) => ("u2", little_endian(&ds, u16::to_le_bytes)?),
            TypeDescriptor::Unsigned(IntSize::U1) => ("u1", ds.read_raw::<u8>()?),
            TypeDescriptor::VarLenUnicode => (
                "str",
                ds.read_raw::<VarLenUnicode>()?
                    .iter()
                    .flat_map(|s| {
                        let b = s.as_str().as_bytes();
                        (b.len() as u64)
                            .to_le_bytes()
                            .into_iter()
                            .chain(b.iter().copied())
                    })
                    .collect(),
            ),
            other => return Err(format!("{path}: type {other} is not one a checkpoint holds").into()),
        };
        h.update(path.as_bytes());
        h.update([0]);
        h.update(tag.as_bytes());
        h.update([0]);
        h.update((shape.len() as u64).to_le_bytes());
        for d in &shape {
            h.update((*d as u64).to_le_bytes());
        }
        h.update(&bytes);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// What checking a file's checksum found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The stored checksum matches the datasets.
    Matches,
    /// The file carries no checksum (written before checksums were recorded).
    Absent,
    /// The datasets do not give the stored checksum.
    Differs {
        /// The stored checksum.
        stored: String,
        /// The checksum of the datasets as read.
        computed: String,
    },
}

/// Checks the stored checksum of `file` against its datasets.
pub fn verify(file: &hdf5::File) -> hdf5::Result<Verdict> {
    if !file.attr_names()?.iter().any(|n| n == CHECKSUM_ATTR) {
        return Ok(Verdict::Absent);
    }
    let stored = file
        .attr(CHECKSUM_ATTR)?
        .read_scalar::<VarLenUnicode>()?
        .as_str()
        .to_string();
    let computed = compute(file)?;
    Ok(if stored == computed {
        Verdict::Matches
    } else {
        Verdict::Differs { stored, computed }
    })
}

/// Computes the checksum of the (closed) file at `path` and stores it in it.
pub(super) fn stamp(path: &std::path::Path) -> hdf5::Result<()> {
    let file = hdf5::File::open_rw(path)?;
    let sum = compute(&file)?;
    super::write::str_attr(&file, CHECKSUM_ATTR, &sum)?;
    file.flush()?;
    file.close()
}
