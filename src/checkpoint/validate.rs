//! Contents of a checkpoint checked on read, beyond the shapes the reader checks:
//! every value finite, radii and masses positive, the time step positive, centres
//! inside the box (within one radius of each plane wall, see docs/CHECKPOINT.md),
//! ids unique and strictly increasing, contacts naming particles that exist (an
//! unknown stage name is refused by the reader already). The first violation is
//! named by dataset, row and value, so that a tampered or damaged file is refused
//! before any stage runs on it.
//!
//! Also [`expect_stage`]: the check a stage makes that its input is what it
//! continues from. To add a rule: one check in [`contents`], in dataset order.

use super::layout as l;
use super::{Checkpoint, Status};
use crate::math::Vec3;
use crate::scene::WallShape;

fn row3(v: Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

fn at(dataset: &str, row: usize, id: Option<u64>) -> String {
    match id {
        Some(id) => format!("/{}/{dataset} row {row} (particle id {id})", l::PARTICLES),
        None => format!("{dataset} row {row}"),
    }
}

/// The first violation of the rules of the module doc, as a message naming the
/// dataset, the row and the value.
pub(super) fn contents(c: &Checkpoint) -> Result<(), String> {
    let s = &c.state;
    if c.config_yaml.trim().is_empty() && !s.particles.is_empty() {
        return Err(
            "root attribute `config_yaml` is empty: a checkpoint with particles carries its configuration"
                .into(),
        );
    }
    // A time step once steps were taken (a pack has taken none: its `dt_s` is 0).
    let dt_ok = s.dt_s.is_finite() && (s.dt_s > 0.0 || (s.dt_s == 0.0 && s.step == 0));
    if !dt_ok {
        return Err(format!(
            "root attribute `dt_s` = {}: expected a finite time step > 0 s (0 only before the first step)",
            s.dt_s
        ));
    }
    if !(s.time_s.is_finite() && s.time_s >= 0.0) {
        return Err(format!(
            "root attribute `time_s` = {}: expected a finite time >= 0 s",
            s.time_s
        ));
    }
    let p = &s.particles;
    if let Some(k) = p.id.windows(2).position(|w| w[0] >= w[1]) {
        return Err(format!(
            "/{}/{} row {}: id {} after {}; ids must be unique and strictly increasing",
            l::PARTICLES,
            l::ID,
            k + 1,
            p.id[k + 1],
            p.id[k]
        ));
    }
    for k in 0..p.len() {
        let id = Some(p.id[k]);
        let r = p.radius_m[k];
        if !(r.is_finite() && r > 0.0) {
            return Err(format!(
                "{} = {r}: expected a finite radius > 0 m",
                at(l::RADIUS_M, k, id)
            ));
        }
        let m = p.mass_kg[k];
        if !(m.is_finite() && m > 0.0) {
            return Err(format!(
                "{} = {m}: expected a finite mass > 0 kg",
                at(l::MASS_KG, k, id)
            ));
        }
        for (name, v) in [
            (l::POSITION_M, p.position_m[k]),
            (l::VELOCITY_M_S, p.velocity_m_s[k]),
            (l::ANGULAR_VELOCITY_RAD_S, p.angular_velocity_rad_s[k]),
        ] {
            if !v.is_finite() {
                return Err(format!("{} = {}: not finite", at(name, k, id), row3(v)));
            }
        }
    }
    for (w, wall) in c.walls.iter().enumerate() {
        match wall.shape {
            WallShape::Plane { point_m, normal } => {
                let len = normal.norm();
                if !(point_m.is_finite() && normal.is_finite() && (len - 1.0).abs() < 1e-9) {
                    return Err(format!(
                        "/{}/{} row {w} ({}): point {} normal {}: expected a finite point and a unit normal",
                        l::WALLS,
                        l::NORMAL,
                        wall.name,
                        row3(point_m),
                        row3(normal)
                    ));
                }
            }
            WallShape::Box(b) => {
                if !(b.min_m.is_finite()
                    && b.max_m.is_finite()
                    && b.min_m.x <= b.max_m.x
                    && b.min_m.y <= b.max_m.y
                    && b.min_m.z <= b.max_m.z)
                {
                    return Err(format!(
                        "/{}/{} row {w} ({}): box {} to {}: expected finite corners, lower below upper",
                        l::WALLS,
                        l::BOX_MAX_M,
                        wall.name,
                        row3(b.min_m),
                        row3(b.max_m)
                    ));
                }
            }
        }
    }
    // A centre may lie at most one radius beyond a plane wall.
    if let Some(why) = outside_walls(p, &c.walls, 1.0) {
        return Err(why);
    }
    let known = |id: u64| p.id.binary_search(&id).is_ok();
    // The datasets of the contact model's history, one per field it declares.
    let fields = c.models.contact.history();
    let finite = |prefix: &str, row: usize, h: &crate::physics::contact_law::ContactHistory| {
        for (v, field) in h.vectors().into_iter().zip(fields) {
            if !v.is_finite() {
                return Err(format!(
                    "/{}/{} row {row} = {}: not finite",
                    l::CONTACTS,
                    l::history_dataset(prefix, field),
                    row3(v)
                ));
            }
        }
        Ok(())
    };
    for (row, ([a, b], h)) in c.contacts.pairs.iter().enumerate() {
        if let Some(id) = [*a, *b].into_iter().find(|&id| !known(id)) {
            return Err(format!(
                "/{}/{} row {row} = ({a}, {b}): particle {id} does not exist",
                l::CONTACTS,
                l::PAIR_IDS
            ));
        }
        finite(l::PAIR_HISTORY, row, h)?;
    }
    for (row, ((id, _), h)) in c.contacts.walls.iter().enumerate() {
        if !known(*id) {
            return Err(format!(
                "/{}/{} row {row} = {id}: particle {id} does not exist",
                l::CONTACTS,
                l::WALL_PARTICLE_IDS
            ));
        }
        finite(l::WALL_HISTORY, row, h)?;
    }
    for (name, &v) in &c.measurements {
        if !v.is_finite() {
            return Err(format!("/{}/@{name} = {v}: not finite", l::MEASUREMENTS));
        }
    }
    Ok(())
}

/// The first particle whose centre lies more than `tolerance_radii` of its radius
/// beyond a plane wall of `walls`, described (dataset, row, value, wall).
pub fn outside_walls(
    p: &crate::particles::Particles,
    walls: &[crate::scene::Wall],
    tolerance_radii: f64,
) -> Option<String> {
    // The box's own planes only: a scene's other walls (the nozzle box, planes a test
    // builds) may have particles on either side.
    const BOX_WALLS: [&str; 5] = ["floor", "x_min", "x_max", "y_min", "y_max"];
    for wall in walls.iter().filter(|w| BOX_WALLS.contains(&w.name.as_str())) {
        let WallShape::Plane { point_m, normal } = wall.shape else {
            continue;
        };
        for k in 0..p.len() {
            let d = (p.position_m[k] - point_m).dot(normal);
            let allowed = tolerance_radii * p.radius_m[k];
            if d < -allowed {
                return Some(format!(
                    "{} = {}: centre {:.4e} m beyond wall {} (at most {} m is allowed)",
                    at(l::POSITION_M, k, Some(p.id[k])),
                    row3(p.position_m[k]),
                    -d,
                    wall.name,
                    allowed
                ));
            }
        }
    }
    None
}

/// Refuses to start a stage whose walls (from its configuration's `box`) would
/// cut the bed read from `source`: every grain centre must lie inside them.
pub fn check_bed_in_box(
    p: &crate::particles::Particles,
    walls: &[crate::scene::Wall],
    b: &crate::config::BoxConfig,
    source: &str,
) -> anyhow::Result<()> {
    if let Some(why) = outside_walls(p, walls, 0.0) {
        anyhow::bail!(
            "box: the walls of this configuration (box.x_m = {}, box.y_m = {}) cut the bed of {source}: {why}; \
             run it in a box at least as large as the one it was made in",
            b.x_m,
            b.y_m
        );
    }
    Ok(())
}

/// Refuses an input that `consumer` does not start from: `stages` lists the
/// stages whose final result it reads (a periodic checkpoint is continued with
/// `--resume`, never started from).
pub fn expect_stage(
    c: &Checkpoint,
    path: &std::path::Path,
    consumer: &str,
    stages: &[&str],
) -> anyhow::Result<()> {
    if !stages.contains(&c.stage.as_str()) {
        anyhow::bail!(
            "{}: a {} checkpoint, but {consumer} starts from the result of {}",
            path.display(),
            c.stage,
            stages.join(" or ")
        );
    }
    if c.status == Status::Periodic {
        anyhow::bail!(
            "{}: a periodic checkpoint of a {} run still going (not its result); continue it with \
             sparge-pipe {} --resume {}",
            path.display(),
            c.stage,
            c.stage,
            path.display()
        );
    }
    Ok(())
}
