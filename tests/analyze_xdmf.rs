//! The ParaView sidecar: well-formed XML whose data items name datasets that exist in
//! the HDF5 file with the stated dimensions; snapshots make a temporal collection.

use sparge_pipe::xdmf::write_xdmf_sidecar;
use std::path::Path;

/// Writes the `time_s` attribute of a checkpoint or a snapshot group.
fn write_time_s(g: &hdf5::Group, time_s: f64) {
    g.new_attr::<f64>()
        .shape(())
        .create("time_s")
        .unwrap()
        .write_scalar(&time_s)
        .unwrap();
}

/// A new HDF5 file at `path` with the checkpoint's `time_s` attribute.
fn checkpoint_file(path: &Path, time_s: f64) -> hdf5::File {
    let f = hdf5::File::create(path).unwrap();
    write_time_s(&f, time_s);
    f
}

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

/// Checks every DataItem against the HDF5 file (a heavy item names an existing
/// dataset, whole or a row range of it through the `|start:stride:count:dims`
/// suffix, with the stated dimensions; an inline item holds as many values as it
/// says) and every Polyvertex grid's connectivity (0..N for N points); returns the
/// number of point grids.
fn check(xdmf: &Path, h5: &Path) -> usize {
    let text = std::fs::read_to_string(xdmf).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let file = hdf5::File::open(h5).unwrap();
    let dims_of = |s: &str| -> Vec<usize> { s.split_whitespace().map(|d| d.parse().unwrap()).collect() };
    let mut items = 0;
    for node in doc.descendants().filter(|n| n.has_tag_name("DataItem")) {
        let dims = dims_of(node.attribute("Dimensions").unwrap());
        let t = node.text().unwrap_or("").trim();
        if node.attribute("Format") == Some("XML") {
            assert_eq!(
                t.split_whitespace().count(),
                dims.iter().product::<usize>(),
                "{t}"
            );
            continue;
        }
        let (fname, path) = t.split_once(':').unwrap();
        assert_eq!(fname, h5.file_name().unwrap().to_str().unwrap());
        let (path, slab) = path.split_once('|').map_or((path, None), |(p, s)| (p, Some(s)));
        let ds = file
            .dataset(path)
            .unwrap_or_else(|_| panic!("{path} not in the file"));
        match slab {
            None => assert_eq!(dims, ds.shape(), "{path}"),
            Some(slab) => {
                let parts: Vec<Vec<usize>> = slab.split(':').map(dims_of).collect();
                assert_eq!(parts.len(), 4, "{slab}");
                assert_eq!(parts[3], ds.shape(), "{path}: dataspace");
                assert_eq!(parts[2], dims, "{path}: count");
                assert!(parts[1].iter().all(|&s| s == 1));
                assert!(parts[0][0] + dims[0] <= ds.shape()[0], "{path}: rows");
            }
        }
        items += 1;
    }
    assert!(items > 0);
    let mut grids = 0;
    for topo in doc
        .descendants()
        .filter(|n| n.attribute("TopologyType") == Some("Polyvertex"))
    {
        let n: usize = topo.attribute("NumberOfElements").unwrap().parse().unwrap();
        assert!(n > 0, "ParaView's Xdmf3 reader crashes on empty grids");
        let conn = topo
            .children()
            .find(|c| c.has_tag_name("DataItem"))
            .expect("connectivity");
        let v: Vec<usize> = conn
            .text()
            .unwrap()
            .split_whitespace()
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(v, (0..n).collect::<Vec<_>>());
        let grid = topo.parent().unwrap();
        let geo = grid.children().find(|c| c.has_tag_name("Geometry")).unwrap();
        let item = geo.children().find(|c| c.has_tag_name("DataItem")).unwrap();
        assert_eq!(dims_of(item.attribute("Dimensions").unwrap()), vec![n, 3]);
        let names: Vec<&str> = grid
            .children()
            .filter(|n| n.has_tag_name("Attribute"))
            .map(|n| n.attribute("Name").unwrap())
            .collect();
        for want in ["radius_m", "kind", "velocity_m_s"] {
            assert!(names.contains(&want), "{names:?}");
        }
        grids += 1;
    }
    grids
}

/// Names of the point grids of each time step, in order.
fn steps(xdmf: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(xdmf).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    doc.descendants()
        .filter(|n| n.attribute("CollectionType") == Some("Spatial"))
        .map(|step| {
            step.children()
                .filter_map(|c| {
                    if c.has_tag_name("Grid") {
                        Some(c.attribute("Name").unwrap().to_string())
                    } else if c.tag_name().name() == "include" {
                        Some(format!("include {}", c.attribute("xpointer").unwrap()))
                    } else {
                        None
                    }
                })
                .collect()
        })
        .collect()
}

#[test]
fn sidecar_names_existing_datasets() {
    let tmp = tempfile::tempdir().unwrap();
    let h5 = tmp.path().join("settled.h5");
    {
        let f = checkpoint_file(&h5, 1.5);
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
        let f = checkpoint_file(&h5, 0.3);
        write_particles(&f.create_group("particles").unwrap(), 5, 0.3);
        let s = f.create_group("snapshots").unwrap();
        for (i, t) in [0.0, 0.1, 0.2].iter().enumerate() {
            let g = s.create_group(&format!("{i:04}")).unwrap();
            write_time_s(&g, *t);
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

/// Soil rows then bubble rows in `/particles` (as every stage writes them), and
/// `n_bubbles` bubble rows.
fn write_soil_and_bubbles(g: &hdf5::Group, n_soil: usize, n_bubbles: usize) {
    write_particles(g, n_soil + n_bubbles, 0.05);
    let kind: Vec<u8> = (0..n_soil + n_bubbles).map(|i| u8::from(i >= n_soil)).collect();
    g.unlink("kind").unwrap();
    g.new_dataset_builder()
        .with_data(&kind[..])
        .create("kind")
        .unwrap();
}

#[test]
fn soil_bubbles_and_outline_in_every_step_without_empty_grids() {
    let tmp = tempfile::tempdir().unwrap();
    let h5 = tmp.path().join("sparge.h5");
    {
        let f = checkpoint_file(&h5, 0.3);
        let yaml: hdf5::types::VarLenUnicode =
            sparge_pipe::config::to_yaml(&sparge_pipe::config::Config::default())
                .parse()
                .unwrap();
        f.new_attr::<hdf5::types::VarLenUnicode>()
            .shape(())
            .create("config_yaml")
            .unwrap()
            .write_scalar(&yaml)
            .unwrap();
        write_soil_and_bubbles(&f.create_group("particles").unwrap(), 6, 4);
        let s = f.create_group("snapshots").unwrap();
        for (i, (t, n)) in [(0.1, 2), (0.2, 0)].iter().enumerate() {
            let g = s.create_group(&format!("{i:04}")).unwrap();
            write_time_s(&g, *t);
            write_particles(&g, *n, *t);
        }
    }
    let x = write_xdmf_sidecar(&h5).unwrap();
    // The soil once (included into later steps), the bubbles of the first snapshot
    // (the second has none) and of the final state.
    assert_eq!(check(&x, &h5), 3);
    let soil = "include element(/1/1/1/1/2)".to_string();
    let outline = "include element(/1/1/1/1/3)".to_string();
    assert_eq!(
        steps(&x),
        vec![
            vec!["soil".to_string(), "outline".into(), "bubbles".into()],
            vec![soil.clone(), outline.clone()],
            vec![soil, outline, "bubbles".into()],
        ]
    );
    let text = std::fs::read_to_string(&x).unwrap();
    assert!(
        text.contains("sparge.h5:/particles/position_m|0 0:1 1:6 3:10 3"),
        "soil rows"
    );
    assert!(
        text.contains("sparge.h5:/particles/radius_m|6:1:4:10"),
        "bubble rows"
    );
    let doc = roxmltree::Document::parse(&text).unwrap();
    let outline = doc
        .descendants()
        .find(|n| n.attribute("Name") == Some("outline"))
        .unwrap();
    let topo = outline.children().find(|c| c.has_tag_name("Topology")).unwrap();
    // Box and nozzle (12 edges each); the default configuration sets no water surface.
    assert_eq!(topo.attribute("NumberOfElements"), Some("24"));
}
