//! The `sparge` stage: bubbles injected at the nozzle rise through the fixed soil
//! skeleton and vent at the water surface (MODEL.md §5).
//!
//! Owns the injection policy, venting, what is recorded (module `record`) and what
//! the stage's checkpoints hold; the loop, pauses and periodic checkpoints are the
//! driver's (`stages::driver`). The soil is fixed: never integrated, its pairs never
//! searched, its grid built once (see `engine::neighbour`). The settled input is
//! only read.
//!
//! Injection policy (MODEL.md §7): one injection is due every interval from t = 0;
//! a due bubble is placed at a random position inside the nozzle box where it
//! overlaps no body (nor a bubble placed earlier in the step) by more than
//! `max_injection_overlap_fraction` of its radius, trying `injection_attempts`
//! positions; a step places as many as came due in it (several when the step is
//! longer than the interval). While the nozzle is full, one due injection waits and
//! further ones are dropped (`full_nozzle: wait_one`, the default; with `drop` each
//! due bubble that finds no room is dropped), so the rate falls instead of bursting
//! later. Requested, injected and dropped are all reported.

pub mod record;

use super::driver::{self, DynamicStage, Flow, Limits, MadeWith};
pub use super::periodic_path;
use super::{child_provenance, refuse_overwrite_run, StageEnd, StageOptions};
use crate::checkpoint::{self, Checkpoint, RngState, Stage, Status};
use crate::config::{self, Config, FullNozzle, NozzleMode, SizeDistribution, SoilMotion, TimeStepConfig};
use crate::engine::{ContactState, Engine, ForceBalance, PhaseTimers, State};
use crate::math::{Aabb, Vec3};
use crate::particles::{ParticleKind, Particles};
use crate::physics::fluid::sphere_volume_m3;
use crate::scene::{Scene, Wall};
use anyhow::{bail, Context};
use indicatif::ProgressBar;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use record::{Counts, Exit, Record, Snapshot, TrackPoint};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Random stream used by `sparge` (pack uses stream 0).
pub const SPARGE_STREAM: u64 = 1;

/// What to sparge and where to write it: `input` is a settled checkpoint (only
/// read), or with `resume` a periodic sparge checkpoint.
pub type SpargeOptions = StageOptions;

/// How a sparge run ended.
pub type SpargeEnd = StageEnd<SpargeReport>;

/// Outcome of a finished run.
#[derive(Clone, Debug)]
pub struct SpargeReport {
    /// The result file.
    pub output: PathBuf,
    /// Final counters.
    pub counts: Counts,
    /// Injections due.
    pub requested: u64,
    /// Injections dropped while the nozzle was full.
    pub dropped: u64,
    /// Soil grains removed from the nozzle box.
    pub removed_soil: u64,
    /// Nozzle mode used.
    pub nozzle_mode: NozzleMode,
    /// Steps in total.
    pub steps: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Wall time of this invocation.
    pub wall_time: Duration,
    /// Per-phase time of this invocation (output = recording and checkpoints).
    pub timers: PhaseTimers,
    /// Time spent recording and writing checkpoints.
    pub output_time: Duration,
    /// Bubble-steps of this invocation (bubbles in the box summed over steps).
    pub bubble_steps: u64,
}

pub use crate::scene::nozzle_box;

fn nozzle_mode_name(mode: NozzleMode) -> &'static str {
    match mode {
        NozzleMode::RemoveSoil => "remove_soil",
        NozzleMode::FreeSpaceOnly => "free_space_only",
        NozzleMode::KeptFree => "kept_free",
    }
}

/// The fixed soil skeleton of a settled sample, with the nozzle cavity cut out
/// when the mode says so. Returns the particles and the number removed.
fn soil_skeleton(settled: &Particles, config: &Config) -> (Particles, u64) {
    let mut p = settled.clone();
    for i in 0..p.len() {
        p.fixed[i] = config.sparge.soil == SoilMotion::Fixed;
        p.velocity_m_s[i] = Vec3::ZERO;
        p.angular_velocity_rad_s[i] = Vec3::ZERO;
    }
    // A cavity kept free is empty: the grains that touch its box wall rest on it
    // (elastic overlaps of micrometres) and stay as its roof and sides.
    if config.nozzle.mode != NozzleMode::RemoveSoil {
        return (p, 0);
    }
    let nozzle = nozzle_box(&config.nozzle);
    let keep: Vec<bool> = (0..p.len())
        .map(|i| nozzle.distance_m(p.position_m[i]) >= p.radius_m[i])
        .collect();
    let removed = keep.iter().filter(|k| !**k).count() as u64;
    p.retain_mask(&keep);
    (p, removed)
}

/// `kept_free` needs a sample settled around the same nozzle.
fn check_kept_free(config: &Config, settled: &Checkpoint, source: &str) -> anyhow::Result<()> {
    let made = config::load_str(&settled.config_yaml, source, &[])?.nozzle;
    if made != config.nozzle {
        bail!(
            "nozzle.mode: kept_free needs a sample packed and settled with it and the same nozzle.size_m and \
             nozzle.center_xy_m; {source} was settled with nozzle mode {}, size {:?}, centre {:?} (use remove_soil or \
             free_space_only with it, or pack and settle again with kept_free)",
            nozzle_mode_name(made.mode),
            made.size_m,
            made.center_xy_m
        );
    }
    Ok(())
}

fn draw_radius(size: &SizeDistribution, rng: &mut ChaCha8Rng) -> f64 {
    match *size {
        SizeDistribution::Monosize { radius_m } => radius_m,
        SizeDistribution::Uniform {
            min_radius_m,
            max_radius_m,
        } => min_radius_m + (max_radius_m - min_radius_m) * rng.random::<f64>(),
    }
}

/// Largest overlap of a sphere at `c` with any listed particle or wall, m.
fn largest_overlap_m(c: Vec3, r: f64, p: &Particles, near: &[usize], walls: &[Wall]) -> f64 {
    let mut worst: f64 = 0.0;
    for &i in near {
        worst = worst.max(r + p.radius_m[i] - (p.position_m[i] - c).norm());
    }
    for w in walls {
        worst = worst.max(r - w.signed_distance_m(c));
    }
    worst
}

/// A random position inside `nozzle` for a bubble of radius `r` where it overlaps
/// the `near` particles and the walls by at most `cap_m`, in at most `attempts` tries.
#[allow(
    clippy::too_many_arguments,
    reason = "the nozzle's geometry and what is near it"
)]
fn find_room(
    rng: &mut ChaCha8Rng,
    nozzle: &Aabb,
    r: f64,
    cap_m: f64,
    attempts: u32,
    p: &Particles,
    near: &[usize],
    walls: &[Wall],
) -> Option<Vec3> {
    let (lo, hi) = (
        nozzle.min_m + Vec3::new(r, r, r),
        nozzle.max_m - Vec3::new(r, r, r),
    );
    for _ in 0..attempts {
        let u = Vec3::new(rng.random(), rng.random(), rng.random());
        let axis = |k: usize| {
            let (a, b) = (lo.axis(k), hi.axis(k));
            if b > a {
                a + (b - a) * u.axis(k)
            } else {
                0.5 * (nozzle.min_m.axis(k) + nozzle.max_m.axis(k))
            }
        };
        let c = Vec3::new(axis(0), axis(1), axis(2));
        if largest_overlap_m(c, r, p, near, walls) <= cap_m {
            return Some(c);
        }
    }
    None
}

/// Everything of the run that is not the engine: config, record, generator.
struct Run {
    config: Config,
    scratch: Scratch,
    record: Record,
    rng: ChaCha8Rng,
    nozzle: Aabb,
    /// Centre of the nozzle box, m (recorded in checkpoints).
    nozzle_center_m: Vec3,
    /// Edge lengths of the nozzle box, m.
    nozzle_size_m: Vec3,
    surface_z_m: f64,
    interior: Aabb,
    made_with: MadeWith,
    /// Bubble-steps of this invocation (bubbles in the box summed over steps).
    bubble_steps: u64,
}

/// Buffers reused every step (no allocation in the step loop).
#[derive(Default)]
struct Scratch {
    /// (length of the fixed prefix it was made for, fixed particles near the nozzle).
    fixed_near_nozzle: (usize, Vec<usize>),
    near: Vec<usize>,
    keep: Vec<bool>,
    leaving_ids: Vec<u64>,
}

impl Run {
    fn counts(&self, engine: &Engine) -> Counts {
        // Counted from the particles, not the ledger, so that the balance
        // injected = vented + in_box + lost checks one against the other.
        let in_box = engine.state.particles.count_of(ParticleKind::Bubble) as u64;
        Counts {
            injected: self.record.injection.injection_time_s.len() as u64
                + self.record.exits.len() as u64
                + self.record.lost,
            vented: self.record.exits.len() as u64,
            in_box,
            lost: self.record.lost,
        }
    }

    /// Schedules due injections and places this step's. `wait_one`: the one left
    /// waiting (at most one), then those newly due, at most as many as came due in the
    /// step (at least one); the first that finds no room waits, the rest are dropped.
    /// `drop`: each newly due one, dropped when it finds no room. So the rate keeps
    /// the source's interval when the step is longer than it, and a full nozzle
    /// lowers the rate instead of bursting later.
    fn inject(&mut self, engine: &mut Engine) {
        let s = &self.config.sparge;
        let inj = &mut self.record.injection;
        // Injection k is due at k × interval; count those due by now.
        let due = (engine.state.time_s / s.injection_interval_s).floor() as u64 + 1;
        let newly_due = due.saturating_sub(inj.requested);
        inj.requested += newly_due;
        let wait_one = s.full_nozzle == FullNozzle::WaitOne;
        let queued = if wait_one {
            (inj.pending + newly_due).min(newly_due.max(1))
        } else {
            newly_due
        };
        inj.dropped += inj.pending + newly_due - queued;
        inj.pending = 0;
        if queued == 0 {
            return;
        }
        // The fixed soil near the nozzle is listed once; only what moves is scanned.
        let reach = self.config.bubble.size.max_radius_m();
        let p = &engine.state.particles;
        let fixed = p.fixed_prefix_len();
        if self.scratch.fixed_near_nozzle.0 != fixed {
            let near =
                (0..fixed).filter(|&i| self.nozzle.distance_m(p.position_m[i]) < p.radius_m[i] + reach);
            self.scratch.fixed_near_nozzle = (fixed, near.collect());
        }
        let near = &mut self.scratch.near;
        near.clear();
        near.extend_from_slice(&self.scratch.fixed_near_nozzle.1);
        engine.moving_near(&self.nozzle, reach, near);
        for placed in 0..queued {
            let r = draw_radius(&self.config.bubble.size, &mut self.rng);
            let room = find_room(
                &mut self.rng,
                &self.nozzle,
                r,
                s.max_injection_overlap_fraction * r,
                s.injection_attempts,
                &engine.state.particles,
                near,
                &engine.scene.walls,
            );
            let Some(c) = room else {
                if wait_one {
                    inj.pending = 1;
                    inj.dropped += queued - placed - 1;
                    return;
                }
                inj.dropped += 1;
                continue;
            };
            let p = &engine.state.particles;
            let id = p.next_id().max(inj.first_bubble_id);
            let mass = self.config.bubble.density_kg_m3 * sphere_volume_m3(r);
            let v0 = Vec3::new(0.0, 0.0, s.injection_velocity_m_s);
            engine.push_particle(id, ParticleKind::Bubble, r, mass, c, v0, false);
            inj.injection_time_s.push((id, engine.state.time_s));
            // The next bubble of this step must not land on this one.
            near.push(engine.state.particles.len() - 1);
        }
    }

    /// Removes the bubbles that reached the surface (recording their exits) and any
    /// that left the box otherwise (counted as lost).
    fn vent(&mut self, engine: &mut Engine) {
        let p = &engine.state.particles;
        let t = engine.state.time_s;
        let (surface_z, interior) = (self.surface_z_m, &self.interior);
        // At the surface or out of the box, whatever the kind: the comparisons without
        // branches (`|`), so that the first pass below streams.
        let at_boundary = |x: Vec3, r: f64| (x.z + r >= surface_z) | !interior.contains(x);
        let leaving =
            |i: usize| p.kind[i] == ParticleKind::Bubble && at_boundary(p.position_m[i], p.radius_m[i]);
        // Bubbles follow the fixed soil: only they are scanned, first by position alone
        // (one pass without kinds or early exit: most steps vent nothing).
        let fixed = p.fixed_prefix_len();
        let outside = p.position_m[fixed..]
            .iter()
            .zip(&p.radius_m[fixed..])
            .fold(false, |any, (&x, &r)| any | at_boundary(x, r));
        if !outside || !(fixed..p.len()).any(leaving) {
            return;
        }
        let keep = &mut self.scratch.keep;
        keep.clear();
        keep.extend((0..p.len()).map(|i| i < fixed || !leaving(i)));
        let every = self.config.sparge.trajectory_every_bubble;
        let first = self.record.injection.first_bubble_id;
        let leaving_ids = &mut self.scratch.leaving_ids;
        leaving_ids.clear();
        for i in (fixed..p.len()).filter(|&i| !keep[i]) {
            let id = p.id[i];
            leaving_ids.push(id);
            let pos = p.position_m[i];
            if pos.z + p.radius_m[i] >= surface_z {
                let injected_at = self
                    .record
                    .injection
                    .injected_at_s(id)
                    .expect("every bubble has an injection time");
                self.record.exits.push(Exit {
                    id,
                    x_m: pos.x,
                    y_m: pos.y,
                    time_s: t,
                    injection_time_s: injected_at,
                });
                if (id - first).is_multiple_of(every) {
                    self.record.track.push(TrackPoint {
                        id,
                        time_s: t,
                        position_m: pos,
                    });
                }
            } else {
                self.record.lost += 1;
            }
        }
        // Ids increase along the arrays, so one merge pass drops the leavers' entries.
        let mut leaving = leaving_ids.iter().peekable();
        self.record.injection.injection_time_s.retain(|&(id, _)| {
            if leaving.peek() == Some(&&id) {
                leaving.next();
                false
            } else {
                true
            }
        });
        engine.remove_particles(keep);
    }

    fn track(&mut self, engine: &Engine) {
        let p = &engine.state.particles;
        let (every, first) = (
            self.config.sparge.trajectory_every_bubble,
            self.record.injection.first_bubble_id,
        );
        for i in 0..p.len() {
            if p.kind[i] == ParticleKind::Bubble && (p.id[i] - first).is_multiple_of(every) {
                self.record.track.push(TrackPoint {
                    id: p.id[i],
                    time_s: engine.state.time_s,
                    position_m: p.position_m[i],
                });
            }
        }
    }

    fn snapshot(&mut self, engine: &Engine) {
        let p = &engine.state.particles;
        let b: Vec<usize> = (0..p.len())
            .filter(|&i| p.kind[i] == ParticleKind::Bubble)
            .collect();
        self.record.snapshots.push(Snapshot {
            time_s: engine.state.time_s,
            id: b.iter().map(|&i| p.id[i]).collect(),
            radius_m: b.iter().map(|&i| p.radius_m[i]).collect(),
            position_m: b.iter().map(|&i| p.position_m[i]).collect(),
            velocity_m_s: b.iter().map(|&i| p.velocity_m_s[i]).collect(),
        });
    }
}

/// The time step for the soil skeleton and the bubbles of `config`, from
/// `sparge.time_step` if given, else `numerics.time_step` (probing the lightest and
/// the largest bubble, since none is in the box yet).
fn sparge_time_step_s(config: &Config, soil: &Particles, scene: &Scene) -> anyhow::Result<f64> {
    let mut probe = soil.clone();
    let id = probe.next_id();
    let size = &config.bubble.size;
    for (k, r) in [size.min_radius_m(), size.max_radius_m()].into_iter().enumerate() {
        let mass = config.bubble.density_kg_m3 * sphere_volume_m3(r);
        probe.push(
            id + k as u64,
            ParticleKind::Bubble,
            r,
            mass,
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::ZERO,
            false,
        );
    }
    let (key, choice) = time_step_choice(config);
    super::time_step_of_s(key, choice, &probe, scene)
}

/// The sparge stage's time-step choice and the key that configures it:
/// `sparge.time_step` when given, else the pipeline's `numerics.time_step`.
fn time_step_choice(config: &Config) -> (&'static str, &TimeStepConfig) {
    match &config.sparge.time_step {
        Some(choice) => ("sparge.time_step", choice),
        None => ("numerics.time_step", &config.numerics.time_step),
    }
}

/// Runs `sparge`.
pub fn sparge(options: &SpargeOptions) -> anyhow::Result<SpargeEnd> {
    let _lock = refuse_overwrite_run(options)?;
    let (mut input, input_sums) = checkpoint::read_with_digests(&options.input)
        .with_context(|| format!("reading {}", options.input.display()))?;
    super::warn_if_parent_changed(&options.input, &input, options.resume);
    let source = options.input.display().to_string();
    if options.resume {
        if input.stage != Stage::Sparge {
            bail!(
                "{source} is not a sparge checkpoint (stage {}), so it cannot be resumed",
                input.stage
            );
        }
    } else if input.stage != Stage::Settle || input.status != Status::Final {
        bail!(
            "{source} is not a settled sample (stage {}, {}): sparge starts from the result of settle",
            input.stage,
            input.status.as_str()
        );
    }
    let config = super::input_config(&input, options, &source)?;
    let (state, contacts, record, rng_state, provenance) = if options.resume {
        // A finished run resumed is extended: it continues as a longer run would have.
        let extending = input.status == Status::Final;
        let file = hdf5::File::open(&options.input).with_context(|| format!("opening {source}"))?;
        let record = if extending {
            let new = &config.sparge;
            let vented = input.measurements.get("vented").copied().unwrap_or(0.0) as u64;
            if !(new.max_time_s > input.state.time_s || new.max_vented.is_some_and(|n| n > vented)) {
                // The configuration it was made with (read again only for this message).
                let made_with_max_time_s = config::load_str(&input.config_yaml, &source, &[])?.sparge.max_time_s;
                bail!(
                    "{source} is a finished run (t = {} s, {vented} vented, made with sparge.max_time_s = {}): \
                     to extend it, set a later sparge.max_time_s or a larger sparge.max_vented",
                    input.state.time_s,
                    made_with_max_time_s
                );
            }
            let step = input.state.step;
            let every = Limits::new(new.max_time_s, new.checkpoint_interval_s, input.state.dt_s).checkpoint_every;
            record::read_record_to_extend(
                &file,
                &options.input,
                &input_sums,
                step % new.counters_every_steps != 0,
                step % every != 0,
            )
        } else {
            record::read_record_to_resume(&file, &options.input, &input_sums)
        }
        .with_context(|| format!("reading the sparge record of {source}"))?;
        let rng = input
            .rng
            .with_context(|| format!("{source} has no generator state"))?;
        // Taken, not copied: the input's particles would otherwise stay alive beside
        // the engine's for the whole run.
        (
            std::mem::take(&mut input.state),
            std::mem::take(&mut input.contacts),
            record,
            rng,
            super::resumed_provenance(&input.provenance, &options.input, &options.output),
        )
    } else {
        if config.nozzle.mode == NozzleMode::KeptFree {
            check_kept_free(&config, &input, &source)?;
        }
        let (soil, removed) = soil_skeleton(&std::mem::take(&mut input.state).particles, &config);
        let mut record = Record::default();
        record.injection.first_bubble_id = soil.next_id();
        record.injection.removed_soil = removed;
        let state = State {
            particles: soil,
            step: 0,
            time_s: 0.0,
            dt_s: 0.0,
        };
        let rng = RngState {
            seed: config.seed,
            stream: SPARGE_STREAM,
            word_pos: 0,
        };
        let provenance = child_provenance(config.seed, &options.output, &options.input, &input)?;
        (state, ContactState::default(), record, rng, provenance)
    };
    super::check_sparge_memory(&config, state.particles.count_of(ParticleKind::Soil))?;
    let size = &config.bubble.size;
    let r_min = size.min_radius_m().min(config.soil.size.min_radius_m());
    let scene = Scene::from_config(&config, config.sparge.local_damping, r_min);
    let (mut engine, made_with) = driver::start(
        options,
        &config,
        scene,
        state,
        contacts,
        provenance,
        sparge_time_step_s,
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(rng_state.seed);
    rng.set_stream(rng_state.stream);
    rng.set_word_pos(rng_state.word_pos);
    let b = &config.r#box;
    let nozzle_center_m = Vec3::new(
        config.nozzle.center_xy_m[0],
        config.nozzle.center_xy_m[1],
        config.nozzle.size_m[2] / 2.0,
    );
    let mut run = Run {
        nozzle: nozzle_box(&config.nozzle),
        nozzle_center_m,
        nozzle_size_m: Vec3::from_array(config.nozzle.size_m),
        surface_z_m: engine.scene.water.surface_z_m,
        interior: Aabb {
            min_m: Vec3::new(-b.x_m / 2.0, -b.y_m / 2.0, 0.0),
            max_m: Vec3::new(b.x_m / 2.0, b.y_m / 2.0, b.z_m),
        },
        config,
        scratch: Scratch {
            fixed_near_nozzle: (usize::MAX, Vec::new()),
            ..Default::default()
        },
        record,
        rng,
        made_with,
        bubble_steps: 0,
    };
    if !options.resume {
        // A last good checkpoint exists from the first step on.
        let periodic = periodic_path(&options.output);
        run.write(&mut engine, &periodic, Status::Periodic, true)?;
    }
    let s = &run.config.sparge;
    let limits = Limits::new(s.max_time_s, s.checkpoint_interval_s, engine.state.dt_s);
    let driven = driver::drive(&mut run, &mut engine, options, limits)?;
    let report = report(
        &engine,
        &run,
        driven.written.clone(),
        driven.wall_time,
        driven.output_time,
        run.bubble_steps,
    );
    Ok(match driven.paused_at {
        Some(step) => SpargeEnd::Paused {
            step,
            periodic: driven.periodic,
            report,
        },
        None => SpargeEnd::Finished(report),
    })
}

impl DynamicStage for Run {
    const NAME: &'static str = "sparge";

    /// A bubble that goes unstable within a few steps of its injection was most likely
    /// fired out of an injection overlap: say so, and what bounds it.
    fn instability_context(&self, engine: &Engine, particle_id: u64) -> Option<String> {
        /// Steps after its injection within which a bubble's blow-up is blamed on it.
        const RECENT_STEPS: f64 = 100.0;
        let fraction = self.config.sparge.max_injection_overlap_fraction;
        let injected_at_s = self.record.injection.injected_at_s(particle_id)?;
        let steps_ago = ((engine.state.time_s - injected_at_s) / engine.state.dt_s).round();
        let steps = if steps_ago == 1.0 { "step" } else { "steps" };
        (fraction > 0.0 && steps_ago <= RECENT_STEPS).then(|| {
            format!(
                "bubble {particle_id} was injected {steps_ago:.0} {steps} before, where it may overlap its \
                 neighbours by up to {fraction} of its radius (sparge.max_injection_overlap_fraction): released \
                 from an overlap δ a bubble leaves at about δ·sqrt(k_n/m), and the distance it moves in a step \
                 grows with the step: lower {}.safety (docs/MODEL.md, \"Time step\") or the overlap \
                 fraction",
                time_step_choice(&self.config).0
            )
        })
    }

    fn before_step(&mut self, engine: &mut Engine) {
        self.inject(engine);
        // The ledger holds one entry per bubble in the box: no scan of the particles.
        self.bubble_steps += self.record.injection.injection_time_s.len() as u64;
    }

    fn after_step(&mut self, engine: &mut Engine, _: Option<ForceBalance>, _: &ProgressBar) -> Flow {
        self.vent(engine);
        Flow::Continue
    }

    fn done(&self) -> bool {
        let vented = self.record.exits.len() as u64;
        self.config.sparge.max_vented.is_some_and(|n| vented >= n)
    }

    fn record(&mut self, engine: &Engine, bar: &ProgressBar) {
        let step = engine.state.step;
        let s = &self.config.sparge;
        if step.is_multiple_of(s.trajectory_every_steps) {
            self.track(engine);
        }
        if step.is_multiple_of(self.config.sparge.counters_every_steps) {
            let c = self.counts(engine);
            self.record.counters.push((engine.state.time_s, c));
            bar.set_message(format!(
                "injected {} vented {} in box {}",
                c.injected, c.vented, c.in_box
            ));
        }
    }

    fn details(&self) -> String {
        match self.record.counters.last() {
            Some((_, c)) => format!(
                "injected {}, in the box {}, vented {}",
                c.injected, c.in_box, c.vented
            ),
            None => "no counters yet".to_string(),
        }
    }

    /// Snapshots at the checkpoint interval only: a pause must not add one, or a
    /// split run's result would differ from an uninterrupted one.
    fn on_interval(&mut self, engine: &Engine) {
        self.snapshot(engine);
    }

    /// The last step may already have recorded its counters and snapshot: one row
    /// per time.
    fn finish(&mut self, engine: &Engine) {
        let c = self.counts(engine);
        let now = engine.state.time_s;
        if self.record.counters.last().is_none_or(|row| row.0 != now) {
            self.record.counters.push((now, c));
        }
        if self.record.last_snapshot_time_s().is_none_or(|t| t != now) {
            self.snapshot(engine);
        }
    }

    fn write(&mut self, engine: &mut Engine, path: &Path, status: Status, force: bool) -> anyhow::Result<()> {
        let counts = self.counts(engine);
        let i = &self.record.injection;
        let measurements = BTreeMap::from([
            ("requested".to_string(), i.requested as f64),
            ("injected".to_string(), counts.injected as f64),
            ("dropped".to_string(), i.dropped as f64),
            ("vented".to_string(), counts.vented as f64),
            ("in_box".to_string(), counts.in_box as f64),
            ("lost".to_string(), counts.lost as f64),
            ("removed_soil".to_string(), i.removed_soil as f64),
        ]);
        let rng = RngState {
            seed: self.config.seed,
            stream: SPARGE_STREAM,
            word_pos: self.rng.get_word_pos(),
        };
        let (center, size) = (self.nozzle_center_m, self.nozzle_size_m);
        let mode = nozzle_mode_name(self.config.nozzle.mode);
        if let Some(earlier) = &self.record.earlier_snapshots {
            earlier.check_unchanged()?;
        }
        let record = &self.record;
        let (written, stamp, sums) = self
            .made_with
            .with_checkpoint((Stage::Sparge, status), engine, Some(rng), measurements, |ckpt| {
                checkpoint::write_with_held(path, ckpt, force, |file, all| {
                    record::write_record(all, file, record, center, size, mode)
                })
            })
            .with_context(|| format!("writing {}", path.display()))?;
        super::write_sidecar(path, status)?;
        if status == Status::Periodic {
            // Later checkpoints copy the snapshots written so far from this file.
            self.record.snapshots_written_to(path, written, stamp, &sums);
        }
        Ok(())
    }
}

/// The report of a run so far, its result in `output`.
fn report(
    engine: &Engine,
    run: &Run,
    output: PathBuf,
    wall_time: Duration,
    output_time: Duration,
    bubble_steps: u64,
) -> SpargeReport {
    SpargeReport {
        output,
        counts: run.counts(engine),
        requested: run.record.injection.requested,
        dropped: run.record.injection.dropped,
        removed_soil: run.record.injection.removed_soil,
        nozzle_mode: run.config.nozzle.mode,
        steps: engine.state.step,
        time_s: engine.state.time_s,
        dt_s: engine.state.dt_s,
        wall_time,
        timers: engine.profile(),
        output_time,
        bubble_steps,
    }
}

/// The one-paragraph summary of a finished run.
pub fn describe(r: &SpargeReport) -> String {
    let c = &r.counts;
    format!(
        "sparged {:.4} s in {} steps of {:.3e} s ({:.1} s wall, {:.3e} bubble-steps/s): requested {} bubbles, \
         injected {} ({} dropped while the nozzle was full), vented {}, in the box {}, lost {}; nozzle mode {} \
         ({} soil grains removed from the nozzle box). Result: {}",
        r.time_s,
        r.steps,
        r.dt_s,
        r.wall_time.as_secs_f64(),
        r.bubble_steps as f64 / r.wall_time.as_secs_f64().max(1e-9),
        r.requested,
        c.injected,
        r.dropped,
        c.vented,
        c.in_box,
        c.lost,
        nozzle_mode_name(r.nozzle_mode),
        r.removed_soil,
        r.output.display()
    )
}
