//! Asking a file for an attribute without letting libhdf5 read more of it than
//! needed: shared by the reader and the checksum (which must not depend on each
//! other's code).

use hdf5::Location;

/// Whether `loc` has the attribute `name`, asked by name (`H5Aexists`), not by
/// listing every attribute: a listing decodes every attribute message of the
/// object, and libhdf5 can crash on a damaged one (issue 15, fuzzing).
pub(super) fn exists(loc: &Location, name: &str) -> hdf5::Result<bool> {
    let c = std::ffi::CString::new(name)
        .map_err(|_| hdf5::Error::from(format!("attribute name {name:?} holds a NUL")))?;
    // SAFETY: the id is open (held by `loc`) and the name NUL-terminated for the call.
    let found = hdf5::sync::sync(|| unsafe { hdf5_sys::h5a::H5Aexists(loc.id(), c.as_ptr()) });
    if found < 0 {
        return Err(format!("asking for attribute {name}").into());
    }
    Ok(found > 0)
}
