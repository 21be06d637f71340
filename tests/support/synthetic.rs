//! Synthetic sparge result files for the `analyze` tests: writes the schema of
//! `docs/ANALYZE.md` with the `hdf5` crate, from data the tests draw themselves.

use hdf5::types::VarLenUnicode;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// The content of a synthetic result.
#[derive(Clone, Debug)]
pub struct Synthetic {
    pub box_m: [f64; 3],
    pub surface_z_m: f64,
    pub nozzle_center_m: [f64; 3],
    pub time_s: f64,
    /// Extra YAML appended to the config text.
    pub extra_yaml: String,
    pub exit_id: Vec<u64>,
    pub exit_x: Vec<f64>,
    pub exit_y: Vec<f64>,
    pub exit_t: Vec<f64>,
    pub exit_t_inj: Vec<f64>,
    pub traj_id: Vec<u64>,
    pub traj_t: Vec<f64>,
    pub traj_pos: Vec<[f64; 3]>,
    pub counter_t: Vec<f64>,
    pub counter_injected: Vec<u64>,
    pub counter_vented: Vec<u64>,
    pub counter_in_box: Vec<u64>,
}

impl Default for Synthetic {
    fn default() -> Self {
        Synthetic {
            box_m: [0.6, 0.12, 0.8],
            surface_z_m: 0.8,
            nozzle_center_m: [0.0, 0.0, 0.005],
            time_s: 1.0,
            extra_yaml: String::new(),
            exit_id: vec![],
            exit_x: vec![],
            exit_y: vec![],
            exit_t: vec![],
            exit_t_inj: vec![],
            traj_id: vec![],
            traj_t: vec![],
            traj_pos: vec![],
            counter_t: vec![],
            counter_injected: vec![],
            counter_vented: vec![],
            counter_in_box: vec![],
        }
    }
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A standard normal draw (Box–Muller).
pub fn gauss(r: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - r.random::<f64>();
    let u2: f64 = r.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

impl Synthetic {
    /// Adds an exit.
    pub fn exit(&mut self, id: u64, x: f64, y: f64, t: f64, t_inj: f64) {
        self.exit_id.push(id);
        self.exit_x.push(x);
        self.exit_y.push(y);
        self.exit_t.push(t);
        self.exit_t_inj.push(t_inj);
    }

    /// Counters consistent with the exits: injected at `rate` from 0, sampled at
    /// `n + 1` times over the run.
    pub fn counters_from_exits(&mut self, injection_rate: f64, n: usize) {
        self.counter_t.clear();
        self.counter_injected.clear();
        self.counter_vented.clear();
        self.counter_in_box.clear();
        for i in 0..=n {
            let t = self.time_s * i as f64 / n as f64;
            let inj = (injection_rate * t).round() as u64;
            let vented = self.exit_t.iter().filter(|&&te| te <= t).count() as u64;
            self.counter_t.push(t);
            self.counter_injected.push(inj);
            self.counter_vented.push(vented);
            self.counter_in_box.push(inj.saturating_sub(vented));
        }
    }

    /// Straight rising bubbles: bubble `i` starts at `(x0[i], y0[i], nozzle z)` at
    /// time `t0[i]`, rises at `v` m/s with lateral slope `slope[i]` (dx/dz), sampled
    /// every `dt`; it vents at the surface (exit recorded, trajectory rows up to the
    /// last sample below it).
    pub fn rising_bubbles(&mut self, x0: &[f64], slope: &[f64], t0: &[f64], v: f64, dt: f64) {
        let z0 = self.nozzle_center_m[2];
        let zs = self.surface_z_m;
        let first_id = self.exit_id.len() as u64 + 1000;
        // Interleave bubbles: collect rows then sort by time.
        let mut rows: Vec<(f64, u64, [f64; 3])> = Vec::new();
        for i in 0..x0.len() {
            let id = first_id + i as u64;
            let mut k = 0;
            loop {
                let t = k as f64 * dt;
                let z = z0 + v * t;
                if z >= zs {
                    break;
                }
                rows.push((t0[i] + t, id, [x0[i] + slope[i] * (z - z0), 0.0, z]));
                k += 1;
            }
            let t_exit = (zs - z0) / v;
            self.exit(id, x0[i] + slope[i] * (zs - z0), 0.0, t0[i] + t_exit, t0[i]);
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (t, id, p) in rows {
            self.traj_id.push(id);
            self.traj_t.push(t);
            self.traj_pos.push(p);
        }
    }

    /// Writes the file.
    pub fn write(&self, path: &Path) {
        let f = hdf5::File::create(path).unwrap();
        let s = |name: &str, v: &str| {
            let v: VarLenUnicode = v.parse().unwrap();
            f.new_attr::<VarLenUnicode>()
                .shape(())
                .create(name)
                .unwrap()
                .write_scalar(&v)
                .unwrap();
        };
        s("stage", "sparge");
        let cfg = format!(
            "version: 1\nseed: 42\nbox:\n  x_m: {}\n  y_m: {}\n  z_m: {}\nwater:\n  surface_z_m: {}\n{}",
            self.box_m[0], self.box_m[1], self.box_m[2], self.surface_z_m, self.extra_yaml
        );
        s("config_yaml", &cfg);
        f.new_attr::<f64>()
            .shape(())
            .create("time_s")
            .unwrap()
            .write_scalar(&self.time_s)
            .unwrap();
        f.new_attr::<f64>()
            .shape(3)
            .create("nozzle_center_m")
            .unwrap()
            .write_raw(&self.nozzle_center_m)
            .unwrap();
        f.new_attr::<f64>()
            .shape(3)
            .create("nozzle_size_m")
            .unwrap()
            .write_raw(&[0.01, 0.01, 0.01])
            .unwrap();

        // A few particles, so that the file is a normal checkpoint too.
        let p = f.create_group("particles").unwrap();
        let pos = ndarray::arr2(&[[0.0, 0.0, 0.1], [0.01, 0.0, 0.2]]);
        p.new_dataset_builder()
            .with_data(&pos)
            .create("position_m")
            .unwrap();
        p.new_dataset_builder()
            .with_data(&[0.01, 0.001][..])
            .create("radius_m")
            .unwrap();
        p.new_dataset_builder()
            .with_data(&[0u8, 1][..])
            .create("kind")
            .unwrap();
        let vel = ndarray::arr2(&[[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
        p.new_dataset_builder()
            .with_data(&vel)
            .create("velocity_m_s")
            .unwrap();

        let g = f.create_group("exits").unwrap();
        g.new_dataset_builder()
            .with_data(&self.exit_id[..])
            .create("id")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&self.exit_x[..])
            .create("x_m")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&self.exit_y[..])
            .create("y_m")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&self.exit_t[..])
            .create("time_s")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&self.exit_t_inj[..])
            .create("injection_time_s")
            .unwrap();

        let g = f.create_group("trajectories").unwrap();
        g.new_dataset_builder()
            .with_data(&self.traj_id[..])
            .create("id")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&self.traj_t[..])
            .create("time_s")
            .unwrap();
        let flat: Vec<f64> = self.traj_pos.iter().flatten().copied().collect();
        let arr = ndarray::Array2::from_shape_vec((self.traj_pos.len(), 3), flat).unwrap();
        g.new_dataset_builder()
            .with_data(&arr)
            .create("position_m")
            .unwrap();

        let g = f.create_group("counters").unwrap();
        g.new_dataset_builder()
            .with_data(&self.counter_t[..])
            .create("time_s")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&self.counter_injected[..])
            .create("injected")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&self.counter_vented[..])
            .create("vented")
            .unwrap();
        g.new_dataset_builder()
            .with_data(&self.counter_in_box[..])
            .create("in_box")
            .unwrap();
    }
}

/// Reads a PNG's signature and IHDR size; panics with a message when not a PNG.
pub fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(b.len() > 33, "{}: too short for a PNG", path.display());
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{}: no PNG signature",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR", "{}: first chunk is not IHDR", path.display());
    let w = u32::from_be_bytes([b[16], b[17], b[18], b[19]]);
    let h = u32::from_be_bytes([b[20], b[21], b[22], b[23]]);
    (w, h)
}

/// A small plume: 300 straight rising bubbles with normally distributed lateral
/// slopes (standard deviation `spread`), each vented at the surface.
pub fn plume(seed: u64, spread: f64, extra_yaml: &str) -> Synthetic {
    let mut r = rng(seed);
    let n = 300;
    let mut s = Synthetic {
        time_s: 2.0,
        extra_yaml: extra_yaml.into(),
        ..Default::default()
    };
    let slopes: Vec<f64> = (0..n).map(|_| spread * gauss(&mut r)).collect();
    let x0: Vec<f64> = (0..n).map(|_| 0.005 * (2.0 * r.random::<f64>() - 1.0)).collect();
    let t0: Vec<f64> = (0..n).map(|i| 1.5 * i as f64 / n as f64).collect();
    s.rising_bubbles(&x0, &slopes, &t0, 1.7, 0.02);
    s.counters_from_exits(n as f64 / 1.5, 20);
    s
}

pub fn check_figures(dir: &Path, names: &[&str]) {
    for name in names {
        let p = dir.join(format!("{name}.png"));
        assert_eq!(
            png_size(&p),
            sparge_pipe::analyze::plot::FIGURE_SIZE,
            "{}",
            p.display()
        );
    }
}
