//! The checksum of a checkpoint's datasets, stored as the root attribute
//! `content_sha256` (lower-case hex) and checked when the file is read. It covers
//! the datasets' decoded values (so it does not depend on chunking or
//! compression), their names, types and shapes; attributes are not covered
//! (docs/CHECKPOINT.md gives the exact byte stream, so that another reader can
//! check it).
//!
//! Per dataset an entry: its full path (`/particles/id`) and a NUL; a type tag
//! (`f8`, `u8` for 8-byte unsigned, `u4`, `u2`, `u1`, `str`) and a NUL; the rank
//! and each dimension as little-endian u64; and the SHA-256 (32 bytes) of its
//! values in storage order, little-endian, strings as a little-endian u64 byte
//! length and their UTF-8 bytes. The checksum is the SHA-256 of the entries in
//! lexicographic order of the paths. Entries are made from the values in memory
//! as they are written or read ([`Digests`]), in any order, so the file is never
//! read a second time for its checksum (a sparge run's earlier snapshots, copied
//! from its last checkpoint, are checked against the entries it holds for them).
//!
//! Files written before entries were used carry the SHA-256 of the flat stream
//! (the values themselves in place of their SHA-256); [`verify`] accepts those
//! too ([`flat`]).

use hdf5::types::{FloatSize, IntSize, TypeDescriptor, VarLenUnicode};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// Root attribute holding the checksum.
pub const CHECKSUM_ATTR: &str = "content_sha256";

/// A value type a checkpoint dataset holds, with its tag and little-endian bytes.
pub trait Element: Sized {
    /// The type tag of the byte stream.
    const TAG: &'static str;
    /// Feeds the values' little-endian bytes to `h`.
    fn feed(values: &[Self], h: &mut Sha256);
}

/// Values per buffered update (SHA-256 is slow fed value by value).
const BATCH: usize = 4096;

macro_rules! numeric_element {
    ($t:ty, $tag:literal) => {
        impl Element for $t {
            const TAG: &'static str = $tag;
            fn feed(values: &[Self], h: &mut Sha256) {
                let mut buf = Vec::with_capacity(BATCH * std::mem::size_of::<$t>());
                for chunk in values.chunks(BATCH) {
                    buf.clear();
                    buf.extend(chunk.iter().flat_map(|v| v.to_le_bytes()));
                    h.update(&buf);
                }
            }
        }
    };
}
numeric_element!(f64, "f8");
numeric_element!(u64, "u8");
numeric_element!(u32, "u4");
numeric_element!(u16, "u2");
numeric_element!(u8, "u1");

impl Element for VarLenUnicode {
    const TAG: &'static str = "str";
    fn feed(values: &[Self], h: &mut Sha256) {
        for s in values {
            let b = s.as_bytes();
            h.update((b.len() as u64).to_le_bytes());
            h.update(b);
        }
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The path, tag and shape that open every dataset's part of the stream.
fn header(path: &str, tag: &str, shape: &[usize]) -> Vec<u8> {
    let mut out = Vec::with_capacity(path.len() + tag.len() + 8 * (shape.len() + 3));
    out.extend(path.as_bytes());
    out.push(0);
    out.extend(tag.as_bytes());
    out.push(0);
    out.extend((shape.len() as u64).to_le_bytes());
    for d in shape {
        out.extend((*d as u64).to_le_bytes());
    }
    out
}

/// The checksum entries of datasets, by full path, gathered as they are written or
/// read.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Digests(BTreeMap<String, Vec<u8>>);

impl Digests {
    /// Adds the dataset at `path` (full, `/group/name`) with these values in
    /// storage order.
    pub fn add<T: Element>(&mut self, path: &str, shape: &[usize], values: &[T]) {
        let mut h = Sha256::new();
        T::feed(values, &mut h);
        let mut entry = header(path, T::TAG, shape);
        entry.extend(h.finalize());
        self.0.insert(path.to_string(), entry);
    }

    /// Adds the dataset `name` of `group` (as [`Digests::add`]).
    pub fn add_in<T: Element>(&mut self, group: &hdf5::Group, name: &str, shape: &[usize], values: &[T]) {
        self.add(&full_path(group, name), shape, values);
    }

    /// Adds dataset `ds` with `values` read from it, when they were read as
    /// stored (no conversion by the library); otherwise [`complete`] reads it again
    /// for its entry.
    pub fn add_read<T: Element + hdf5::H5Type>(&mut self, ds: &hdf5::Dataset, values: &[T]) {
        let as_stored = ds
            .dtype()
            .and_then(|t| t.to_descriptor())
            .is_ok_and(|d| d == T::type_descriptor());
        if as_stored {
            self.add(&ds.name(), &ds.shape(), values);
        }
    }

    /// Whether the dataset at `path` has an entry.
    pub fn contains(&self, path: &str) -> bool {
        self.0.contains_key(path)
    }

    /// The entries whose paths start with `prefix`, as a set of their own.
    pub fn under(&self, prefix: &str) -> Digests {
        Digests(
            self.0
                .range(prefix.to_string()..)
                .take_while(|(p, _)| p.starts_with(prefix))
                .map(|(p, e)| (p.clone(), e.clone()))
                .collect(),
        )
    }

    /// Adds every entry of `other`.
    pub fn extend(&mut self, other: &Digests) {
        self.0.extend(other.0.iter().map(|(p, e)| (p.clone(), e.clone())));
    }

    /// The checksum of the datasets entered (lower-case hex).
    pub fn checksum(&self) -> String {
        let mut h = Sha256::new();
        for entry in self.0.values() {
            h.update(entry);
        }
        hex(&h.finalize())
    }
}

/// The full path of dataset `name` in `group` (`/name` in the root).
pub fn full_path(group: &hdf5::Group, name: &str) -> String {
    let g = group.name();
    if g == "/" {
        format!("/{name}")
    } else {
        format!("{g}/{name}")
    }
}

/// Every dataset's full path under `group` (itself at `prefix`), in no particular
/// order.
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

/// Reads the dataset at `path` and adds it (for those not read otherwise).
pub(super) fn add_from_file(d: &mut Digests, file: &hdf5::File, path: &str) -> hdf5::Result<()> {
    let ds = file.dataset(path)?;
    let shape = ds.shape();
    match ds.dtype()?.to_descriptor()? {
        TypeDescriptor::Float(FloatSize::U8) => d.add(path, &shape, &ds.read_raw::<f64>()?),
        TypeDescriptor::Unsigned(IntSize::U8) => d.add(path, &shape, &ds.read_raw::<u64>()?),
        TypeDescriptor::Unsigned(IntSize::U4) => d.add(path, &shape, &ds.read_raw::<u32>()?),
        TypeDescriptor::Unsigned(IntSize::U2) => d.add(path, &shape, &ds.read_raw::<u16>()?),
        TypeDescriptor::Unsigned(IntSize::U1) => d.add(path, &shape, &ds.read_raw::<u8>()?),
        TypeDescriptor::VarLenUnicode => d.add(path, &shape, &ds.read_raw::<VarLenUnicode>()?),
        other => return Err(format!("{path}: type {other} is not one a checkpoint holds").into()),
    }
    Ok(())
}

/// Completes `read` (entries of the datasets already read) with every other
/// dataset of `file`, each read once: the entries of the whole file.
pub fn complete(file: &hdf5::File, mut read: Digests) -> hdf5::Result<Digests> {
    let mut paths = Vec::new();
    dataset_paths(file, "", &mut paths)?;
    let listed: std::collections::BTreeSet<&String> = paths.iter().collect();
    // An entry for a dataset the file does not hold would hide its absence.
    read.0.retain(|p, _| listed.contains(p));
    for path in &paths {
        if !read.contains(path) {
            add_from_file(&mut read, file, path)?;
        }
    }
    Ok(read)
}

/// The checksum of the datasets of `file` (see the module doc).
pub fn compute(file: &hdf5::File) -> hdf5::Result<String> {
    Ok(complete(file, Digests::default())?.checksum())
}

/// The checksum of the older definition: SHA-256 of the entries' headers each
/// followed by the values themselves (not their SHA-256). Files written before
/// the entries were used carry it.
pub fn flat(file: &hdf5::File) -> hdf5::Result<String> {
    fn feed<T: Element>(h: &mut Sha256, path: &str, shape: &[usize], values: &[T]) {
        h.update(header(path, T::TAG, shape));
        T::feed(values, h);
    }
    let mut paths = Vec::new();
    dataset_paths(file, "", &mut paths)?;
    paths.sort();
    let mut h = Sha256::new();
    for path in &paths {
        let ds = file.dataset(path)?;
        let shape = ds.shape();
        let f = &mut h;
        match ds.dtype()?.to_descriptor()? {
            TypeDescriptor::Float(FloatSize::U8) => feed(f, path, &shape, &ds.read_raw::<f64>()?),
            TypeDescriptor::Unsigned(IntSize::U8) => feed(f, path, &shape, &ds.read_raw::<u64>()?),
            TypeDescriptor::Unsigned(IntSize::U4) => feed(f, path, &shape, &ds.read_raw::<u32>()?),
            TypeDescriptor::Unsigned(IntSize::U2) => feed(f, path, &shape, &ds.read_raw::<u16>()?),
            TypeDescriptor::Unsigned(IntSize::U1) => feed(f, path, &shape, &ds.read_raw::<u8>()?),
            TypeDescriptor::VarLenUnicode => feed(f, path, &shape, &ds.read_raw::<VarLenUnicode>()?),
            other => return Err(format!("{path}: type {other} is not one a checkpoint holds").into()),
        }
    }
    Ok(hex(&h.finalize()))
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

/// The stored checksum of `file`, if any.
pub fn stored(file: &hdf5::File) -> hdf5::Result<Option<String>> {
    if !super::attribute::exists(file, CHECKSUM_ATTR)? {
        return Ok(None);
    }
    let a = file.attr(CHECKSUM_ATTR)?;
    if !a.shape().is_empty() || a.dtype()?.to_descriptor()? != TypeDescriptor::VarLenUnicode {
        return Err(format!("root attribute `{CHECKSUM_ATTR}` is not a string").into());
    }
    // Not trusted to be UTF-8: a damaged one simply does not match.
    Ok(Some(
        String::from_utf8_lossy(a.read_scalar::<VarLenUnicode>()?.as_bytes()).into_owned(),
    ))
}

/// Checks the stored checksum of `file` against the entries `read` of the
/// datasets already read, reading only the others.
pub fn verify_with(file: &hdf5::File, read: Digests) -> hdf5::Result<(Verdict, Digests)> {
    let Some(stored) = stored(file)? else {
        return Ok((Verdict::Absent, read));
    };
    let all = complete(file, read)?;
    let computed = all.checksum();
    // A mismatch may be a file of the older definition: that costs a second pass.
    let verdict = if stored == computed || stored == flat(file)? {
        Verdict::Matches
    } else {
        Verdict::Differs { stored, computed }
    };
    Ok((verdict, all))
}

/// Checks the stored checksum of `file` against its datasets.
pub fn verify(file: &hdf5::File) -> hdf5::Result<Verdict> {
    Ok(verify_with(file, Digests::default())?.0)
}
