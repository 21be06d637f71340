# Installs what cargo does not bring, when it is missing: the HDF5 C library
# (Debian/Ubuntu libhdf5-dev), for the h5py check Python's h5py, and for the
# cross-check against an established DEM code LIGGGHTS (Debian's liggghts).
# Sourced by scripts/demo and scripts/test. On other systems install HDF5 yourself
# and set HDF5_DIR (or `module load hdf5`), see README.md.

as_root() {
    if [ "$(id -u)" = 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
        echo "need root to install $*: install it by hand (see README.md)" >&2; return 1; fi
}

ensure_hdf5() {
    if [ -n "${HDF5_DIR:-}" ] || pkg-config --exists hdf5 2>/dev/null || dpkg -s libhdf5-dev >/dev/null 2>&1; then
        return 0
    fi
    if command -v apt-get >/dev/null; then
        echo "installing the HDF5 C library (libhdf5-dev) ..." >&2
        as_root apt-get update -qq && as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libhdf5-dev pkg-config >/dev/null
    else
        echo "HDF5 not found: install the HDF5 C library and set HDF5_DIR (see README.md)" >&2
        return 1
    fi
}

ensure_h5py() {
    python3 -c 'import h5py, numpy' 2>/dev/null && return 0
    echo "installing h5py for the h5py check ..." >&2
    python3 -m pip install -q h5py numpy 2>/dev/null \
        || python3 -m pip install -q --break-system-packages h5py numpy
}

ensure_liggghts() {
    if [ -n "${LIGGGHTS:-}" ] || command -v liggghts >/dev/null; then
        return 0
    fi
    if command -v apt-get >/dev/null; then
        echo "installing LIGGGHTS (liggghts) for the cross-check of tests/liggghts_compare/ ..." >&2
        as_root apt-get update -qq && as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq liggghts >/dev/null
    else
        echo "LIGGGHTS not found: install it (binary liggghts, or set LIGGGHTS), or set SPARGE_SKIP_LIGGGHTS=1" >&2
        return 1
    fi
}

# ParaView's pvpython (Debian python3-paraview, recommended by paraview) and, for a
# machine without a display, xvfb-run (xvfb, with xauth): tests/paraview.rs loads
# every kind of XDMF sidecar in ParaView and renders an image. Returns non-zero
# when they cannot be installed (the test then skips with a notice).
ensure_paraview() {
    if command -v pvpython >/dev/null && { [ -n "${DISPLAY:-}" ] || command -v xvfb-run >/dev/null; }; then
        return 0
    fi
    if command -v apt-get >/dev/null; then
        echo "installing ParaView and xvfb (paraview python3-paraview xvfb xauth) for tests/paraview.rs ..." >&2
        as_root apt-get update -qq && as_root env DEBIAN_FRONTEND=noninteractive \
            apt-get install -y -qq paraview python3-paraview xvfb xauth >/dev/null
    else
        echo "ParaView not found: install pvpython and xvfb-run for tests/paraview.rs" >&2
        return 1
    fi
}
