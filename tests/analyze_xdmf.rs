//! The ParaView sidecar: well-formed XML whose data items name datasets that exist in
//! the HDF5 file with the stated dimensions; snapshots make a temporal collection.

use sparge_pipe::xdmf::write_xdmf_sidecar;
use std::path::Path;

fn write_particles(g: &hdf5::Group, n: usize, z: f64) {
    let pos = ndarray::Array2::from_shape_fn((n, 3), |(i, j)| if j == 2 { z } else { i as f64 * 0.01 });
    g.new_dataset_builder()
        .with_data(&pos)
        .create("position_m")
        .unwrap();
    g.new_dataset_builder()
        .with_data(&vec![0.001; n][..])
        .create("radius_m")
        .unwrap();
    let kind: Vec<u8> = (0..n).map(|i| (i % 2) as u8).collect();
    g.new_dataset_builder()
        .with_data(&kind[..])
        .create("kind")
        .unwrap();
    let vel = ndarray::Array2::<f64>::zeros((n, 3));
    g.new_dataset_builder()
        .with_data(&vel)
        .create("velocity_m_s")
        .unwrap();
}

/// Checks every DataItem against the HDF5 file; returns the number of grids.
fn check(xdmf: &Path, h5: &Path) -> usize {
    let text = std::fs::read_to_string(xdmf).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let file = hdf5::File::open(h5).unwrap();
    let mut items = 0;
    for node in doc.descendants().filter(|n| n.has_tag_name("DataItem")) {
        let t = node.text().unwrap().trim();
        let (fname, path) = t.split_once(':').unwrap();
        assert_eq!(fname, h5.file_name().unwrap().to_str().unwrap());
        let ds = file
            .dataset(path)
            .unwrap_or_else(|_| panic!("{path} not in the file"));
        let dims: Vec<usize> = node
            .attribute("Dimensions")
            .unwrap()
            .split_whitespace()
            .map(|d| d.parse().unwrap())
            .collect();
        assert_eq!(dims, ds.shape(), "{path}");
        items += 1;
    }
    assert!(items > 0);
    let names: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Attribute"))
        .map(|n| n.attribute("Name").unwrap())
        .collect();
    for want in ["radius_m", "kind", "velocity_m_s"] {
        assert!(names.contains(&want), "{names:?}");
    }
    let topo = doc.descendants().find(|n| n.has_tag_name("Topology")).unwrap();
    assert_eq!(topo.attribute("TopologyType"), Some("Polyvertex"));
    doc.descendants()
        .filter(|n| n.has_tag_name("Grid") && n.attribute("GridType") == Some("Uniform"))
        .count()
}

#[test]
fn sidecar_names_existing_datasets() {
    let tmp = tempfile::tempdir().unwrap();
    let h5 = tmp.path().join("settled.h5");
    {
        let f = hdf5::File::create(&h5).unwrap();
        f.new_attr::<f64>()
            .shape(())
            .create("time_s")
            .unwrap()
            .write_scalar(&1.5)
            .unwrap();
        write_particles(&f.create_group("particles").unwrap(), 7, 0.1);
    }
    let x = write_xdmf_sidecar(&h5).unwrap();
    assert_eq!(x, tmp.path().join("settled.xdmf"));
    assert_eq!(check(&x, &h5), 1);
    let text = std::fs::read_to_string(&x).unwrap();
    assert!(
        text.contains("NumberType=\"UChar\" Precision=\"1\""),
        "kind is u8"
    );
}

#[test]
fn snapshots_make_a_temporal_collection() {
    let tmp = tempfile::tempdir().unwrap();
    let h5 = tmp.path().join("sparge.h5");
    {
        let f = hdf5::File::create(&h5).unwrap();
        f.new_attr::<f64>()
            .shape(())
            .create("time_s")
            .unwrap()
            .write_scalar(&0.3)
            .unwrap();
        write_particles(&f.create_group("particles").unwrap(), 5, 0.3);
        let s = f.create_group("snapshots").unwrap();
        for (i, t) in [0.0, 0.1, 0.2].iter().enumerate() {
            let g = s.create_group(&format!("{i:04}")).unwrap();
            g.new_attr::<f64>()
                .shape(())
                .create("time_s")
                .unwrap()
                .write_scalar(t)
                .unwrap();
            write_particles(&g, 3 + i, *t);
        }
    }
    let x = write_xdmf_sidecar(&h5).unwrap();
    assert_eq!(check(&x, &h5), 4);
    let text = std::fs::read_to_string(&x).unwrap();
    assert!(text.contains("CollectionType=\"Temporal\""));
}

#[test]
fn no_particles_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let h5 = tmp.path().join("empty.h5");
    hdf5::File::create(&h5).unwrap();
    let e = format!("{:#}", write_xdmf_sidecar(&h5).unwrap_err());
    assert!(e.contains("/particles"), "{e}");
}
