//! HDF5 files scanned and edited behind the program's back: every non-finite float
//! of a file, and the tampering of the hostile-input catalogue (one value, an
//! attribute, a dataset removed or replaced, the file cut short).

use std::path::Path;

/// Every float value (datasets and attributes, in every group) of an HDF5 file that
/// is not finite, as "path: count" lines; also returns how many float values were
/// scanned.
pub fn non_finite_floats(path: &Path) -> (Vec<String>, usize) {
    fn is_float(dtype: &hdf5::Datatype) -> bool {
        matches!(dtype.to_descriptor(), Ok(hdf5::types::TypeDescriptor::Float(_)))
    }
    fn scan_attrs(loc: &hdf5::Location, name: &str, bad: &mut Vec<String>, scanned: &mut usize) {
        for a in loc.attr_names().expect("attribute names") {
            let attr = loc.attr(&a).expect("attribute");
            if is_float(&attr.dtype().expect("dtype")) {
                let v: Vec<f64> = attr.read_raw().expect("read float attribute");
                *scanned += v.len();
                let n = v.iter().filter(|x| !x.is_finite()).count();
                if n > 0 {
                    bad.push(format!("{name}@{a}: {n} non-finite"));
                }
            }
        }
    }
    fn walk(g: &hdf5::Group, bad: &mut Vec<String>, scanned: &mut usize) {
        scan_attrs(g, &g.name(), bad, scanned);
        for d in g.datasets().expect("datasets") {
            scan_attrs(&d, &d.name(), bad, scanned);
            if is_float(&d.dtype().expect("dtype")) {
                let v: Vec<f64> = d.read_raw().expect("read float dataset");
                *scanned += v.len();
                let n = v.iter().filter(|x| !x.is_finite()).count();
                if n > 0 {
                    bad.push(format!("{}: {n} non-finite", d.name()));
                }
            }
        }
        for sub in g.groups().expect("groups") {
            walk(&sub, bad, scanned);
        }
    }
    let file = hdf5::File::open(path).expect("open for scan");
    let (mut bad, mut scanned) = (Vec::new(), 0);
    walk(&file, &mut bad, &mut scanned);
    (bad, scanned)
}

/// Rewrites one value of dataset `dataset` (e.g. `particles/position_m`) of the
/// checkpoint at `path`: element `index` of its values in storage order, of the
/// dataset's own type (`f64`, `u64`, `u8`).
pub fn tamper<T: hdf5::H5Type>(path: &Path, dataset: &str, index: usize, value: T) {
    let file = hdf5::File::open_rw(path).unwrap();
    let ds = file.dataset(dataset).unwrap();
    let mut v: Vec<T> = ds.read_raw().unwrap();
    v[index] = value;
    let a = ndarray::ArrayD::from_shape_vec(ds.shape(), v).unwrap();
    ds.write(a.view()).unwrap();
}

/// Replaces a string attribute of the root group.
pub fn set_root_str_attr(path: &Path, name: &str, value: &str) {
    set_root_attr(path, name, value.parse::<hdf5::types::VarLenUnicode>().unwrap());
}

/// Replaces a scalar attribute of the root group (any type).
pub fn set_root_attr<T: hdf5::H5Type>(path: &Path, name: &str, value: T) {
    let file = hdf5::File::open_rw(path).unwrap();
    if file.attr_names().unwrap().iter().any(|n| n == name) {
        file.delete_attr(name).unwrap();
    }
    file.new_attr::<T>()
        .shape(())
        .create(name)
        .unwrap()
        .write_scalar(&value)
        .unwrap();
}

/// Removes a root attribute.
pub fn delete_root_attr(path: &Path, name: &str) {
    hdf5::File::open_rw(path).unwrap().delete_attr(name).unwrap();
}

/// Removes dataset `name` of group `group`.
pub fn delete_dataset(path: &Path, group: &str, name: &str) {
    let file = hdf5::File::open_rw(path).unwrap();
    file.group(group).unwrap().unlink(name).unwrap();
}

/// Replaces a 1-D f64 dataset with `values` (any length).
pub fn replace_f64(path: &Path, group: &str, name: &str, values: &[f64]) {
    let file = hdf5::File::open_rw(path).unwrap();
    let g = file.group(group).unwrap();
    g.unlink(name).unwrap();
    g.new_dataset_builder().with_data(values).create(name).unwrap();
}

/// Cuts the file at `path` to `fraction` of its length.
pub fn truncate(path: &Path, fraction: f64) {
    let len = std::fs::metadata(path).unwrap().len();
    let f = std::fs::OpenOptions::new().write(true).open(path).unwrap();
    f.set_len((len as f64 * fraction) as u64).unwrap();
}

/// Replaces the contact pairs of a checkpoint with `ids`, each with the shear
/// force `shear` and no rolling moment.
pub fn set_pairs(path: &Path, ids: &[[u64; 2]], shear: [f64; 3]) {
    let file = hdf5::File::open_rw(path).unwrap();
    let g = file.group("contacts").unwrap();
    for name in ["pair_ids", "pair_shear_force_n", "pair_rolling_moment_n_m"] {
        g.unlink(name).unwrap();
    }
    let n = ids.len();
    let flat: Vec<u64> = ids.iter().flatten().copied().collect();
    let a = ndarray::Array2::from_shape_vec((n, 2), flat).unwrap();
    g.new_dataset_builder()
        .with_data(a.view())
        .create("pair_ids")
        .unwrap();
    let s = ndarray::Array2::from_shape_vec((n, 3), shear.repeat(n)).unwrap();
    g.new_dataset_builder()
        .with_data(s.view())
        .create("pair_shear_force_n")
        .unwrap();
    let r = ndarray::Array2::<f64>::zeros((n, 3));
    g.new_dataset_builder()
        .with_data(r.view())
        .create("pair_rolling_moment_n_m")
        .unwrap();
}
