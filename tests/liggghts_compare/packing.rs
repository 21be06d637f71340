//! Scene 3: a small packing settled under gravity (`tests/liggghts/packing.in`).

use super::*;

const PACK_SMALL_M: f64 = 8e-4;
const PACK_LARGE_M: f64 = 1e-3;
const PACK_DENSITY: f64 = 1650.0;
/// Soft grains keep the run short (the time step scales with sqrt(m / k_n)); the
/// overlaps stay below 1e-3 R under the weight of the bed.
const PACK_MODULUS_PA: f64 = 1e6;
const PACK_FRICTION: f64 = 0.4;
const PACK_DAMPING: f64 = 0.1;
/// Box side, m: 5 × 5 lattice sites per layer, spacing 2.4 mm.
const PACK_BOX_M: f64 = 0.012;
const PACK_LAYERS: usize = 16;
const PACK_SPACING_M: f64 = 2.4e-3;
const PACK_JITTER_M: f64 = 1.5e-4;
/// Time-step safety factor of both runs (twice the default: a statistical scene).
const PACK_SAFETY: f64 = 0.1;
/// Simulated time, s: the bed is at rest after about 0.11 s (kinetic energy below
/// 1e-8 of the potential energy drop).
const PACK_TIME_S: f64 = 0.15;

/// Seed of the lattice jitter and of the grain sizes: 7, or `SPARGE_LIGGGHTS_PACK_SEED`
/// (to see how much two realizations of the same code differ).
fn packing_seed() -> u64 {
    std::env::var("SPARGE_LIGGGHTS_PACK_SEED")
        .map_or(7, |s| s.parse().expect("SPARGE_LIGGGHTS_PACK_SEED: an integer"))
}

/// The grains on a jittered lattice, half small and half large at random (seeded).
fn packing_grains() -> Vec<(f64, Vec3)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(packing_seed());
    let sites = (PACK_BOX_M / PACK_SPACING_M).round() as usize;
    let mut grains = vec![];
    for k in 0..PACK_LAYERS {
        for j in 0..sites {
            for i in 0..sites {
                let radius = if rng.random::<bool>() {
                    PACK_LARGE_M
                } else {
                    PACK_SMALL_M
                };
                let mut jitter = || PACK_JITTER_M * (2.0 * rng.random::<f64>() - 1.0);
                let site = |n: usize| PACK_SPACING_M * (n as f64 + 0.5);
                let position = Vec3::new(site(i) + jitter(), site(j) + jitter(), site(k) + jitter());
                grains.push((radius, position));
            }
        }
    }
    grains
}

/// LAMMPS data file of the grains (atom_style granular), types 1 small, 2 large.
fn packing_data(grains: &[(f64, Vec3)]) -> String {
    let top = PACK_SPACING_M * (PACK_LAYERS as f64 + 1.0);
    let mut s = format!(
        "sparge-pipe packing scene (tests/liggghts_compare/packing.rs)\n\n{} atoms\n3 atom types\n\n\
         -0.001 {b} xlo xhi\n-0.001 {b} ylo yhi\n-0.001 {top} zlo zhi\n\nAtoms\n\n",
        grains.len(),
        b = PACK_BOX_M + 0.001,
    );
    for (i, (r, x)) in grains.iter().enumerate() {
        let t = if *r == PACK_SMALL_M { 1 } else { 2 };
        s += &format!(
            "{} {t} {:.17e} {PACK_DENSITY} {:.17e} {:.17e} {:.17e}\n",
            i + 1,
            2.0 * r,
            x.x,
            x.y,
            x.z
        );
    }
    s
}

/// Bed statistics of a settled packing.
#[derive(Debug)]
struct Bed {
    /// Mean height of the centres, m.
    mean_z_m: f64,
    /// Porosity of the bed taken as the box up to twice the mean centre height.
    bulk_porosity: f64,
    /// Porosity of the slab between 0.5 and 1.5 mean centre heights (solid volume
    /// cut exactly from each sphere).
    slab_porosity: f64,
    /// Mean grain–grain contacts per grain.
    coordination: f64,
    /// Highest grain top, m.
    top_m: f64,
}

/// Volume of a sphere (centre height `zc`, radius `r`) between the planes z = a and z = b.
fn sphere_slab_volume(zc: f64, r: f64, a: f64, b: f64) -> f64 {
    let (u1, u2) = ((a - zc).max(-r), (b - zc).min(r));
    if u2 <= u1 {
        return 0.0;
    }
    PI * ((r * r * u2 - u2.powi(3) / 3.0) - (r * r * u1 - u1.powi(3) / 3.0))
}

fn bed(grains: &[(f64, f64)], contacts: &[f64]) -> Bed {
    let n = grains.len() as f64;
    let mean_z_m = grains.iter().map(|g| g.1).sum::<f64>() / n;
    let area = PACK_BOX_M * PACK_BOX_M;
    let solid: f64 = grains.iter().map(|g| 4.0 / 3.0 * PI * g.0.powi(3)).sum();
    let (a, b) = (0.5 * mean_z_m, 1.5 * mean_z_m);
    let slab_solid: f64 = grains.iter().map(|&(r, z)| sphere_slab_volume(z, r, a, b)).sum();
    Bed {
        mean_z_m,
        bulk_porosity: 1.0 - solid / (area * 2.0 * mean_z_m),
        slab_porosity: 1.0 - slab_solid / (area * (b - a)),
        coordination: contacts.iter().sum::<f64>() / n,
        top_m: grains.iter().map(|g| g.1 + g.0).fold(f64::MIN, f64::max),
    }
}

fn box_walls() -> Vec<Wall> {
    let l = PACK_BOX_M;
    vec![
        floor(),
        Wall::new("x_min", Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0)),
        Wall::new("x_max", Vec3::new(l, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0)),
        Wall::new("y_min", Vec3::ZERO, Vec3::new(0.0, 1.0, 0.0)),
        Wall::new("y_max", Vec3::new(0.0, l, 0.0), Vec3::new(0.0, -1.0, 0.0)),
    ]
}

fn packing_config(rolling_friction: f64) -> Config {
    let mut c = config(G, None);
    set_all_contacts(&mut c, |p| {
        p.effective_modulus_pa = PACK_MODULUS_PA;
        p.stiffness_ratio = 1.0;
        p.friction = PACK_FRICTION;
        p.rolling_friction = rolling_friction;
        p.normal_damping_ratio = PACK_DAMPING;
        p.shear_damping_ratio = PACK_DAMPING;
    });
    c
}

/// Scene 3: 400 bidisperse grains (R = 0.8 and 1.0 mm, half each) dropped from a
/// jittered lattice into a 12 mm square box, μ = 0.4, no rolling resistance,
/// settled for 0.15 s: bed porosity, mean centre height and coordination within
/// a few % of LIGGGHTS (the runs diverge grain by grain; only statistics compare).
#[test]
fn settled_packing_matches_liggghts_statistically() {
    if let Some(bin) = liggghts_or_skip("packing") {
        compare_packing(&bin, 0.0);
    }
}

/// Scene 3 with rolling resistance μ_r = 0.3 (the MODEL.md default): ours is PFC's
/// rolling-resistance linear law, LIGGGHTS's `rolling_friction epsd2` has the same
/// stiffness k_t R̄² and limit μ_r R̄ |F_n| (docs/LIGGGHTS.md lists the differences).
#[test]
fn settled_packing_with_rolling_resistance_matches_liggghts_statistically() {
    if let Some(bin) = liggghts_or_skip("packing with rolling resistance") {
        compare_packing(&bin, 0.3);
    }
}

/// Scene 3 in both codes with rolling friction `mur`, compared and asserted.
fn compare_packing(bin: &Path, mur: f64) {
    let grains = packing_grains();
    let mut particles = Particles::default();
    for (r, x) in &grains {
        push_sphere(
            &mut particles,
            ParticleKind::Soil,
            *r,
            PACK_DENSITY,
            *x,
            Vec3::ZERO,
        );
    }
    let scene = scene(&packing_config(mur), box_walls(), &particles);
    let dt = dt_with_safety(&particles, &scene, PACK_SAFETY);
    let nsteps = (PACK_TIME_S / dt).ceil() as u64;

    // LIGGGHTS runs in its own process while sparge-pipe runs here.
    let mut run = start_with_files(
        bin,
        &format!("packing_mur{mur}"),
        "packing.in",
        &[
            ("rs", num(PACK_SMALL_M)),
            ("rl", num(PACK_LARGE_M)),
            ("rho", num(PACK_DENSITY)),
            ("E", num(PACK_MODULUS_PA)),
            ("kappa", num(1.0)),
            ("beta", num(PACK_DAMPING)),
            ("mu", num(PACK_FRICTION)),
            ("mur", num(mur)),
            ("L", num(PACK_BOX_M)),
            ("g", num(G)),
            ("dt", num(dt)),
            ("nsteps", nsteps.to_string()),
            ("data", "packing.data".to_string()),
            ("out", "packing.dump".to_string()),
            ("energy", "packing_energy.txt".to_string()),
        ],
        &[("packing.data", packing_data(&grains))],
    );
    let clock = std::time::Instant::now();
    let mut e = engine(scene, particles, dt);
    run_steps(&mut e, nsteps);
    let ours_wall_s = clock.elapsed().as_secs_f64();
    let p = &e.state.particles;
    let ours_grains: Vec<(f64, f64)> = (0..p.len()).map(|i| (p.radius_m[i], p.position_m[i].z)).collect();
    let ours_contacts: Vec<f64> = e.contact_counts().iter().map(|&c| c as f64).collect();
    let ours_kinetic = kinetic_energy_j(p);
    let ours = bed(&ours_grains, &ours_contacts);

    let version = run.finish();
    // id type radius x y z vx vy vz contacts
    let dump = run.rows("packing.dump");
    let dump: Vec<&Vec<f64>> = dump.iter().filter(|r| r.len() == 10).collect();
    assert_eq!(dump.len(), grains.len(), "LIGGGHTS kept every grain");
    let theirs_grains: Vec<(f64, f64)> = dump.iter().map(|r| (r[2], r[5])).collect();
    let theirs_contacts: Vec<f64> = dump.iter().map(|r| r[9]).collect();
    let theirs_kinetic = run
        .rows("packing_energy.txt")
        .last()
        .map(|r| r[1] + r[2])
        .expect("energy output");
    let theirs = bed(&theirs_grains, &theirs_contacts);

    println!("(LIGGGHTS: {version}; {nsteps} steps of {dt:.4e} s; sparge-pipe took {ours_wall_s:.1} s)");
    let s = &format!("3 packing, 400 grains, μ_r = {mur}, seed {}", packing_seed());
    let d_bulk = row(
        s,
        "bulk porosity (box up to 2 z̄)",
        ours.bulk_porosity,
        theirs.bulk_porosity,
        None,
    );
    let d_slab = row(
        s,
        "slab porosity (0.5–1.5 z̄)",
        ours.slab_porosity,
        theirs.slab_porosity,
        None,
    );
    let d_z = row(s, "mean centre height z̄, m", ours.mean_z_m, theirs.mean_z_m, None);
    row(s, "highest grain top, m", ours.top_m, theirs.top_m, None);
    let d_cn = row(
        s,
        "grain–grain contacts per grain",
        ours.coordination,
        theirs.coordination,
        None,
    );
    row(
        s,
        "kinetic energy at the end, J",
        ours_kinetic,
        theirs_kinetic,
        None,
    );
    assert!(
        d_bulk < 0.03,
        "bulk porosity differs from LIGGGHTS by {:.2} %",
        100.0 * d_bulk
    );
    assert!(
        d_slab < 0.03,
        "slab porosity differs from LIGGGHTS by {:.2} %",
        100.0 * d_slab
    );
    assert!(
        d_z < 0.03,
        "mean centre height differs from LIGGGHTS by {:.2} %",
        100.0 * d_z
    );
    assert!(
        d_cn < 0.10,
        "coordination differs from LIGGGHTS by {:.2} %",
        100.0 * d_cn
    );
    // settled: kinetic energy below 1 % of lifting every grain by one small diameter
    // (a few rattlers keep rolling: there is no rolling resistance)
    let scale = grains.len() as f64 * sphere_mass_kg(PACK_SMALL_M, PACK_DENSITY) * G * 2.0 * PACK_SMALL_M;
    assert!(
        ours_kinetic < 1e-2 * scale && theirs_kinetic < 1e-2 * scale,
        "the bed has not settled"
    );
}
