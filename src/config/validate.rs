//! Validation of a deserialized `Config`: every range and cross-key rule that the
//! types alone do not enforce, checked once at the edge (STYLE.md habit 6).
//!
//! Owns the rules and their messages. Each failure names the key by its dotted path,
//! the value, what is allowed and the unit; `load.rs` adds the file and line (or the
//! `--set` argument). To add a rule: one line in the section's `check_*` function
//! using the helpers below (`positive`, `non_negative`, `in_range`, …).

use super::error::{ConfigError, ErrorOrigin};
use super::schema::*;

/// One broken rule: the key, its value as text and what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Violation {
    pub key: String,
    pub value: String,
    pub message: String,
}

type Check = Result<(), Violation>;

/// Checks every rule of `config` (ranges, consistency between keys).
///
/// The error names the key and what is allowed but no file; use
/// [`load`](super::load) or [`load_str`](super::load_str) to get the line.
pub fn validate(config: &Config) -> Result<(), ConfigError> {
    check(config).map_err(|v| ConfigError {
        origin: ErrorOrigin::Unknown,
        key: Some(v.key),
        value: Some(v.value),
        message: v.message,
    })
}

/// Warns (stderr) when a configuration file has no content (empty, blank or
/// only comments): it means every default, which is allowed (`tests/config/good/
/// empty.yaml`) but more often a mistake (a wrong or truncated file) than a wish.
/// Writing `{}` asks for the defaults without the warning.
pub(crate) fn warn_if_empty(source_name: &str, text: &str) {
    let content = text
        .lines()
        .map(str::trim)
        .any(|l| !l.is_empty() && !l.starts_with('#') && l != "---" && l != "...");
    if !content {
        eprintln!(
            "warning: {source_name}: the configuration is empty (no keys): running with every default \
             (write `{{}}` to ask for that without this warning)"
        );
    }
}

/// The first broken rule, in file order.
pub(crate) fn check(c: &Config) -> Check {
    if c.version != CONFIG_VERSION {
        return fail(
            "version",
            c.version.to_string(),
            format!("must be {CONFIG_VERSION} (the configuration version this build reads)"),
        );
    }
    check_box(&c.r#box)?;
    check_water(&c.water, &c.r#box)?;
    non_negative("gravity_m_s2", c.gravity_m_s2, "m/s²")?;
    positive("soil.density_kg_m3", c.soil.density_kg_m3, "kg/m³")?;
    check_size("soil.size", &c.soil.size)?;
    positive("bubble.density_kg_m3", c.bubble.density_kg_m3, "kg/m³")?;
    check_size("bubble.size", &c.bubble.size)?;
    let t = &c.contacts;
    for (name, p) in [
        ("soil_soil", &t.soil_soil),
        ("soil_wall", &t.soil_wall),
        ("soil_bubble", &t.soil_bubble),
        ("bubble_bubble", &t.bubble_bubble),
        ("bubble_wall", &t.bubble_wall),
    ] {
        check_contact(&format!("contacts.{name}"), p)?;
    }
    check_numerics(&c.numerics)?;
    check_pack(&c.pack, &c.r#box, &c.soil.size)?;
    check_settle(&c.settle)?;
    check_nozzle(&c.nozzle, &c.r#box)?;
    check_sparge(&c.sparge)?;
    check_bubble_fits_nozzle(&c.bubble.size, &c.nozzle)?;
    check_output(&c.output)
}

fn check_box(b: &BoxConfig) -> Check {
    positive("box.x_m", b.x_m, "m")?;
    positive("box.y_m", b.y_m, "m")?;
    positive("box.z_m", b.z_m, "m")
}

fn check_water(w: &WaterConfig, b: &BoxConfig) -> Check {
    if let Some(z) = w.surface_z_m {
        if !(z > 0.0 && z <= b.z_m) {
            return fail(
                "water.surface_z_m",
                num(z),
                format!(
                    "must be in (0, box.z_m = {}] (m), or null for the box top",
                    num(b.z_m)
                ),
            );
        }
    }
    non_negative("water.density_kg_m3", w.density_kg_m3, "kg/m³")?;
    non_negative("water.viscosity_pa_s", w.viscosity_pa_s, "Pa s")
}

fn check_size(key: &str, s: &SizeDistribution) -> Check {
    match *s {
        SizeDistribution::Monosize { radius_m } => positive(&format!("{key}.radius_m"), radius_m, "m"),
        SizeDistribution::Uniform {
            min_radius_m,
            max_radius_m,
        } => {
            positive(&format!("{key}.min_radius_m"), min_radius_m, "m")?;
            positive(&format!("{key}.max_radius_m"), max_radius_m, "m")?;
            if min_radius_m > max_radius_m {
                return fail(
                    &format!("{key}.min_radius_m"),
                    num(min_radius_m),
                    format!("must be <= {key}.max_radius_m = {} (m)", num(max_radius_m)),
                );
            }
            Ok(())
        }
    }
}

fn check_contact(key: &str, p: &ContactParams) -> Check {
    positive(
        &format!("{key}.effective_modulus_pa"),
        p.effective_modulus_pa,
        "Pa",
    )?;
    positive(
        &format!("{key}.stiffness_ratio"),
        p.stiffness_ratio,
        "dimensionless",
    )?;
    non_negative(&format!("{key}.friction"), p.friction, "dimensionless")?;
    non_negative(
        &format!("{key}.rolling_friction"),
        p.rolling_friction,
        "dimensionless",
    )?;
    damping(&format!("{key}.normal_damping_ratio"), p.normal_damping_ratio)?;
    damping(&format!("{key}.shear_damping_ratio"), p.shear_damping_ratio)
}

/// A time step choice at `key` (`numerics.time_step`, `sparge.time_step`).
fn check_time_step(key: &str, t: &TimeStepConfig) -> Check {
    match *t {
        TimeStepConfig::Auto { safety } => {
            if !(safety > 0.0 && safety <= 1.0) {
                return fail(
                    &format!("{key}.safety"),
                    num(safety),
                    "must be in (0, 1] (dimensionless, a fraction of the critical step max(sqrt(m_c/k_n), c_c/k_n))",
                );
            }
            Ok(())
        }
        TimeStepConfig::Fixed { dt_s, .. } => positive(&format!("{key}.dt_s"), dt_s, "s"),
    }
}

fn check_numerics(n: &NumericsConfig) -> Check {
    check_time_step("numerics.time_step", &n.time_step)?;
    positive(
        "numerics.skin_fraction",
        n.skin_fraction,
        "dimensionless, a fraction of the smallest radius",
    )?;
    let f = n.max_step_displacement_fraction;
    if !(f > 0.0 && f <= 1.0) {
        return fail(
            "numerics.max_step_displacement_fraction",
            num(f),
            "must be in (0, 1] (dimensionless, a fraction of the radius)",
        );
    }
    Ok(())
}

fn check_pack(p: &PackConfig, b: &BoxConfig, size: &SizeDistribution) -> Check {
    match p.amount {
        PackAmount::Count(n) => {
            if n == 0 {
                return fail("pack.amount.count", n.to_string(), "must be > 0 (particles)");
            }
        }
        PackAmount::Porosity(phi) => {
            if !(phi > 0.0 && phi < 1.0) {
                return fail(
                    "pack.amount.porosity",
                    num(phi),
                    "must be in (0, 1), exclusive (dimensionless, void volume / region volume)",
                );
            }
        }
    }
    let r = &p.region;
    let diameter = 2.0 * size.max_radius_m();
    let axes = [
        ("x", r.x_min_m, r.x_max_m, -b.x_m / 2.0, b.x_m / 2.0, "box.x_m"),
        ("y", r.y_min_m, r.y_max_m, -b.y_m / 2.0, b.y_m / 2.0, "box.y_m"),
        ("z", r.z_min_m, r.z_max_m, 0.0, b.z_m, "box.z_m"),
    ];
    for (axis, min, max, box_min, box_max, box_key) in axes {
        let min_key = format!("pack.region.{axis}_min_m");
        let max_key = format!("pack.region.{axis}_max_m");
        if let Some(v) = min {
            if !(v >= box_min && v < box_max) {
                return fail(
                    &min_key,
                    num(v),
                    format!(
                        "must lie inside the box, in [{}, {}) (m, from {box_key})",
                        num(box_min),
                        num(box_max)
                    ),
                );
            }
        }
        if let Some(v) = max {
            // Soil sees no top wall, so the region may reach above the box top.
            let inside = if axis == "z" {
                v > box_min && v.is_finite()
            } else {
                v > box_min && v <= box_max
            };
            if !inside {
                let allowed = if axis == "z" {
                    format!("must be > {} (m; it may exceed the box top)", num(box_min))
                } else {
                    format!(
                        "must lie inside the box, in ({}, {}] (m, from {box_key})",
                        num(box_min),
                        num(box_max)
                    )
                };
                return fail(&max_key, num(v), allowed);
            }
        }
        let lo = min.unwrap_or(box_min);
        let hi = max.unwrap_or(box_max);
        // A bound left out is the box's: say so, the file does not show it.
        let shown = |v: f64, given: Option<f64>| match given {
            Some(_) => num(v),
            None => format!("{} (the box's)", num(v)),
        };
        if lo >= hi {
            return fail(
                &min_key,
                shown(lo, min),
                format!("must be < {max_key} = {} (m)", shown(hi, max)),
            );
        }
        if hi - lo <= diameter {
            return fail(
                &max_key,
                shown(hi, max),
                format!(
                    "the region is {} m along {axis} ({min_key} = {}): must be wider than the largest grain diameter {} (m)",
                    num(hi - lo),
                    num(lo),
                    num(diameter)
                ),
            );
        }
    }
    if p.max_attempts_per_particle == 0 {
        return fail(
            "pack.max_attempts_per_particle",
            "0".into(),
            "must be > 0 (attempts)",
        );
    }
    Ok(())
}

fn check_settle(s: &SettleConfig) -> Check {
    positive("settle.ratio_limit", s.ratio_limit, "dimensionless")?;
    positive("settle.max_time_s", s.max_time_s, "s")?;
    non_negative("settle.min_time_s", s.min_time_s, "s")?;
    if s.min_time_s > s.max_time_s {
        return fail(
            "settle.min_time_s",
            num(s.min_time_s),
            format!("must be <= settle.max_time_s = {} (s)", num(s.max_time_s)),
        );
    }
    damping("settle.local_damping", s.local_damping)?;
    if s.ratio_interval_steps == 0 {
        return fail("settle.ratio_interval_steps", "0".into(), "must be > 0 (steps)");
    }
    positive("settle.checkpoint_interval_s", s.checkpoint_interval_s, "s")?;
    if let Some(p) = &s.preparation {
        non_negative("settle.preparation.friction", p.friction, "dimensionless")?;
        non_negative(
            "settle.preparation.rolling_friction",
            p.rolling_friction,
            "dimensionless",
        )?;
        positive("settle.preparation.ratio_limit", p.ratio_limit, "dimensionless")?;
    }
    if let Some(t) = &s.target_porosity {
        let (lo, hi) = (super::TARGET_POROSITY_MIN, super::TARGET_POROSITY_MAX);
        if !(t.porosity >= lo && t.porosity <= hi) {
            return fail(
                "settle.target_porosity.porosity",
                num(t.porosity),
                format!(
                    "must be in the reachable range [{lo}, {hi}] of monosize spheres settled in water \
                     (frictionless to the table's friction, docs/STUDIES.md)"
                ),
            );
        }
        positive("settle.target_porosity.tolerance", t.tolerance, "dimensionless")?;
        if t.max_trials == 0 {
            return fail(
                "settle.target_porosity.max_trials",
                "0".into(),
                "must be > 0 (settle runs)",
            );
        }
        if s.preparation.is_some() {
            return fail(
                "settle.target_porosity",
                format!("{{porosity: {}}}", num(t.porosity)),
                "the target's method chooses the preparation friction: drop settle.preparation",
            );
        }
    }
    non_negative(
        "settle.sampling_margin_radii",
        s.sampling_margin_radii,
        "largest soil radii",
    )
}

/// The largest bubble must fit the nozzle box: it is injected wholly inside it
/// (a larger one would never find room and every injection would be dropped).
fn check_bubble_fits_nozzle(size: &SizeDistribution, n: &NozzleConfig) -> Check {
    let diameter = 2.0 * size.max_radius_m();
    let edge = n.size_m.iter().copied().fold(f64::INFINITY, f64::min);
    if diameter > edge {
        let (key, r) = match *size {
            SizeDistribution::Monosize { radius_m } => ("bubble.size.radius_m", radius_m),
            SizeDistribution::Uniform { max_radius_m, .. } => ("bubble.size.max_radius_m", max_radius_m),
        };
        return fail(
            key,
            num(r),
            format!(
                "a bubble of this radius does not fit the nozzle box (nozzle.size_m, smallest edge {} m): \
                 must be <= {} (m, half the smallest edge)",
                num(edge),
                num(edge / 2.0)
            ),
        );
    }
    Ok(())
}

fn check_nozzle(n: &NozzleConfig, b: &BoxConfig) -> Check {
    let [sx, sy, sz] = n.size_m;
    let [cx, cy] = n.center_xy_m;
    let size_text = format!("[{}, {}, {}]", num(sx), num(sy), num(sz));
    if !(sx > 0.0 && sy > 0.0 && sz > 0.0 && sx.is_finite() && sy.is_finite() && sz.is_finite()) {
        return fail("nozzle.size_m", size_text, "each edge must be > 0 (m)");
    }
    if sz > b.z_m {
        return fail(
            "nozzle.size_m",
            size_text,
            format!("height must be <= box.z_m = {} (m)", num(b.z_m)),
        );
    }
    // The nozzle sits on the floor: it must lie inside the box in x and y.
    let inside = |c: f64, size: f64, width: f64| c.is_finite() && c.abs() + size / 2.0 <= width / 2.0;
    if !(inside(cx, sx, b.x_m) && inside(cy, sy, b.y_m)) {
        return fail(
            "nozzle.center_xy_m",
            format!("[{}, {}]", num(cx), num(cy)),
            format!(
                "the nozzle must lie inside the box: |x| <= {} and |y| <= {} (m, half the box width less half the nozzle)",
                num((b.x_m - sx) / 2.0),
                num((b.y_m - sy) / 2.0)
            ),
        );
    }
    Ok(())
}

fn check_sparge(s: &SpargeConfig) -> Check {
    positive("sparge.injection_interval_s", s.injection_interval_s, "s")?;
    non_negative(
        "sparge.injection_velocity_m_s",
        s.injection_velocity_m_s,
        "m/s, upward",
    )?;
    non_negative(
        "sparge.max_injection_overlap_fraction",
        s.max_injection_overlap_fraction,
        "dimensionless, a fraction of the bubble radius",
    )?;
    if s.injection_attempts == 0 {
        return fail("sparge.injection_attempts", "0".into(), "must be > 0 (attempts)");
    }
    damping("sparge.local_damping", s.local_damping)?;
    positive("sparge.max_time_s", s.max_time_s, "s")?;
    if s.max_vented == Some(0) {
        return fail(
            "sparge.max_vented",
            "0".into(),
            "must be > 0 (bubbles), or null for no limit",
        );
    }
    for (key, v, unit) in [
        (
            "sparge.trajectory_every_bubble",
            s.trajectory_every_bubble,
            "bubbles",
        ),
        ("sparge.trajectory_every_steps", s.trajectory_every_steps, "steps"),
        ("sparge.counters_every_steps", s.counters_every_steps, "steps"),
    ] {
        if v == 0 {
            return fail(key, "0".into(), format!("must be > 0 ({unit})"));
        }
    }
    positive("sparge.checkpoint_interval_s", s.checkpoint_interval_s, "s")?;
    match &s.time_step {
        Some(t) => check_time_step("sparge.time_step", t),
        None => Ok(()),
    }
}

fn check_output(o: &OutputConfig) -> Check {
    if o.dir.trim().is_empty() {
        return fail(
            "output.dir",
            format!("{:?}", o.dir),
            "must be a non-empty directory path",
        );
    }
    if o.stages.is_empty() {
        return fail(
            "output.stages",
            "[]".into(),
            "must list at least one stage (pack, settle)",
        );
    }
    Ok(())
}

/// A float as written in messages (shortest text that reads back the same value).
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// "finite and " for infinities, so that `inf: must be > 0` does not puzzle.
fn finite_word(v: f64) -> &'static str {
    if v.is_infinite() {
        "finite and "
    } else {
        ""
    }
}

fn fail(key: &str, value: String, message: impl Into<String>) -> Check {
    Err(Violation {
        key: key.to_string(),
        value,
        message: message.into(),
    })
}

fn positive(key: &str, v: f64, unit: &str) -> Check {
    // Written so that NaN fails too.
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        fail(key, num(v), format!("must be {}> 0 ({unit})", finite_word(v)))
    }
}

fn non_negative(key: &str, v: f64, unit: &str) -> Check {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        fail(key, num(v), format!("must be {}>= 0 ({unit})", finite_word(v)))
    }
}

/// A damping ratio or coefficient in [0, 1): 1 would remove all motion (critical
/// damping of a contact, or Cundall damping that cancels every force).
fn damping(key: &str, v: f64) -> Check {
    if (0.0..1.0).contains(&v) {
        Ok(())
    } else {
        fail(key, num(v), "must be in [0, 1) (dimensionless)")
    }
}

#[cfg(test)]
#[allow(
    clippy::field_reassign_with_default,
    reason = "one field changed per case reads clearer than a struct literal per case"
)]
mod tests {
    use super::*;

    fn key_of(c: &Config) -> String {
        check(c).unwrap_err().key
    }

    #[test]
    fn defaults_are_valid() {
        assert_eq!(check(&Config::default()), Ok(()));
    }

    #[test]
    fn each_rule_names_its_key() {
        let mut c = Config::default();
        c.version = 2;
        assert_eq!(key_of(&c), "version");

        let mut c = Config::default();
        c.water.surface_z_m = Some(0.9);
        assert_eq!(key_of(&c), "water.surface_z_m");

        let mut c = Config::default();
        c.soil.size = SizeDistribution::Uniform {
            min_radius_m: 2e-3,
            max_radius_m: 1e-3,
        };
        let v = check(&c).unwrap_err();
        assert_eq!(v.key, "soil.size.min_radius_m");
        assert_eq!(v.message, "must be <= soil.size.max_radius_m = 0.001 (m)");

        let mut c = Config::default();
        c.contacts.bubble_wall.normal_damping_ratio = 1.0;
        assert_eq!(key_of(&c), "contacts.bubble_wall.normal_damping_ratio");

        let mut c = Config::default();
        c.contacts.soil_soil.friction = f64::NAN;
        assert_eq!(key_of(&c), "contacts.soil_soil.friction");

        let mut c = Config::default();
        c.numerics.time_step = TimeStepConfig::Auto { safety: 1.5 };
        assert_eq!(key_of(&c), "numerics.time_step.safety");

        let mut c = Config::default();
        c.sparge.time_step = Some(TimeStepConfig::Auto { safety: 0.0 });
        assert_eq!(key_of(&c), "sparge.time_step.safety");
        c.sparge.time_step = Some(TimeStepConfig::Fixed {
            dt_s: -1e-6,
            unchecked: false,
        });
        assert_eq!(key_of(&c), "sparge.time_step.dt_s");

        let mut c = Config::default();
        c.pack.amount = PackAmount::Porosity(1.0);
        assert_eq!(key_of(&c), "pack.amount.porosity");

        let mut c = Config::default();
        c.settle.min_time_s = 20.0;
        assert_eq!(key_of(&c), "settle.min_time_s");

        let mut c = Config::default();
        c.nozzle.center_xy_m = [0.296, 0.0];
        assert_eq!(key_of(&c), "nozzle.center_xy_m");

        let mut c = Config::default();
        c.sparge.max_vented = Some(0);
        assert_eq!(key_of(&c), "sparge.max_vented");

        let mut c = Config::default();
        c.output.stages.clear();
        assert_eq!(key_of(&c), "output.stages");
    }

    #[test]
    fn pack_region_must_fit_the_box_except_above() {
        let mut c = Config::default();
        c.pack.region.z_max_m = Some(1.6);
        assert_eq!(check(&c), Ok(()));
        c.pack.region.x_max_m = Some(0.31);
        assert_eq!(key_of(&c), "pack.region.x_max_m");
        c.pack.region.x_max_m = None;
        c.pack.region.y_min_m = Some(0.06);
        assert_eq!(key_of(&c), "pack.region.y_min_m");
        c.pack.region.y_min_m = Some(0.0);
        c.pack.region.y_max_m = Some(0.001);
        assert_eq!(key_of(&c), "pack.region.y_max_m"); // narrower than a grain
        c.pack.region.y_max_m = Some(0.0);
        assert_eq!(key_of(&c), "pack.region.y_min_m"); // min >= max
    }
}
