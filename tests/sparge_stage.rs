//! The `sparge` stage run for real on a small settled sample made by `pack` and
//! `settle` (`tests/support/sparge.rs`): venting and the exits table, walls and
//! counters, the untouched input and its provenance, injection accounting, and the
//! three nozzle modes (MODEL.md §5, §7; issue 3).
//!
//! Reference: the stage's contract in issue 3 and `docs/ANALYZE.md` §1 (result
//! layout). These are bookkeeping checks, so the tolerance is exact equality
//! (counts, ids, bits), except where a position is reconstructed from a trajectory
//! sample (stated at the test).
//!
//! One sparge run (default nozzle, `remove_soil`, 0.018 s: about 900 injections
//! due, the first exits after about 0.012 s) is shared by the tests that only read
//! its result; it lives in `CARGO_TARGET_TMPDIR/sparge_stage/` (cleared first, left
//! for inspection).

mod support;

use sparge_pipe::checkpoint::{self, Checkpoint};
use sparge_pipe::config::{Config, NozzleMode};
use sparge_pipe::particles::ParticleKind;
use sparge_pipe::stages::sparge::{nozzle_box, periodic_path, sparge, SpargeEnd, SpargeReport};
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::OnceLock;
use support::binary::*;
use support::sparge::*;

/// The shared run: its inputs and outputs.
struct Shared {
    config: Config,
    settled: PathBuf,
    settled_sha_before: String,
    settled_ckpt: Checkpoint,
    output: PathBuf,
    report: SpargeReport,
    result: SpargeFile,
}

fn shared() -> &'static Shared {
    static SHARED: OnceLock<Shared> = OnceLock::new();
    SHARED.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sparge_stage");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut config = scene_config();
        config.sparge.max_time_s = 0.018;
        let config = checked(config);
        let settled = timed("pack + settle", || make_settled(&dir, &config));
        let settled_sha_before = checkpoint::file_sha256(&settled).unwrap();
        let settled_ckpt = checkpoint::read(&settled).unwrap();
        let output = dir.join("sparge.h5");
        let report = timed("shared sparge run", || {
            run_to_end(&options(&settled, &output, None))
        });
        println!("{}", sparge_pipe::stages::sparge::describe(&report));
        let result = read_sparge(&output);
        Shared {
            config,
            settled,
            settled_sha_before,
            settled_ckpt,
            output,
            report,
            result,
        }
    })
}

/// A bubble is removed exactly once at the surface and its exit is recorded: the
/// exit ids are unique bubble ids, none of them is still among the final
/// particles, each exit lies inside the box in x and y, was injected before it
/// exited, and the rows of `/exits` equal the vented count (report, measurements,
/// last counter row). Needs at least one exit to mean anything.
#[test]
fn a_bubble_is_removed_once_at_the_surface_and_its_exit_recorded() {
    let s = shared();
    let exits = &s.result.record.exits;
    assert!(
        !exits.is_empty(),
        "the shared run must vent bubbles (raise its max_time_s)"
    );
    let ids: BTreeSet<u64> = exits.iter().map(|e| e.id).collect();
    assert_eq!(ids.len(), exits.len(), "an exit id appears twice");
    let first_bubble = s.result.record.injection.first_bubble_id;
    assert!(
        ids.iter().all(|&id| id >= first_bubble),
        "an exit id is not a bubble id"
    );
    let p = &s.result.ckpt.state.particles;
    let remaining: BTreeSet<u64> = p.id.iter().copied().collect();
    assert!(ids.is_disjoint(&remaining), "a vented bubble is still in the box");
    let (hx, hy) = (s.config.r#box.x_m / 2.0, s.config.r#box.y_m / 2.0);
    for e in exits {
        assert!(
            e.x_m.abs() <= hx && e.y_m.abs() <= hy,
            "exit outside the box: {e:?}"
        );
        assert!(e.injection_time_s < e.time_s, "exit before injection: {e:?}");
        assert!(e.time_s <= s.report.time_s);
    }
    assert!(
        exits.windows(2).all(|w| w[0].time_s <= w[1].time_s),
        "exits are not in time order"
    );
    let vented = exits.len() as u64;
    assert_eq!(s.report.counts.vented, vented);
    assert_eq!(s.result.ckpt.measurements["vented"], vented as f64);
    assert_eq!(s.result.record.counters.last().unwrap().1.vented, vented);
    // Nothing is both vented and still waiting for its exit.
    assert!(s
        .result
        .record
        .injection
        .injection_time_s
        .iter()
        .all(|b| !ids.contains(&b.0)));
    println!(
        "{} exits, rise time {:.4}..{:.4} s",
        exits.len(),
        exits
            .iter()
            .map(|e| e.time_s - e.injection_time_s)
            .fold(f64::MAX, f64::min),
        exits
            .iter()
            .map(|e| e.time_s - e.injection_time_s)
            .fold(0.0, f64::max)
    );
}

/// Walls keep every bubble inside the box: the centre of every bubble of the final
/// state and of every snapshot lies inside the box, and no bubble was lost
/// (`lost` = 0 in the report, the measurements, `/injection@lost` and every
/// counter row). The counters balance at every row: injected = vented + in_box +
/// lost; injected and vented never decrease; the final row matches the particles.
#[test]
fn walls_keep_every_bubble_inside_and_the_counters_balance() {
    let s = shared();
    let b = interior(&s.config);
    let p = &s.result.ckpt.state.particles;
    let bubbles = of_kind(p, ParticleKind::Bubble);
    assert!(!bubbles.is_empty());
    let mut deepest = 0.0f64;
    for &i in &bubbles {
        assert!(
            b.contains(p.position_m[i]),
            "bubble {} outside the box at {:?}",
            p.id[i],
            p.position_m[i]
        );
        let x = p.position_m[i];
        let gap = [
            x.x - b.min_m.x,
            b.max_m.x - x.x,
            x.y - b.min_m.y,
            b.max_m.y - x.y,
            x.z,
        ]
        .into_iter()
        .fold(f64::MAX, f64::min);
        deepest = deepest.max(p.radius_m[i] - gap);
    }
    let snapshots = &s.result.record.snapshots;
    assert!(
        snapshots.len() >= 3,
        "expected several snapshots, got {}",
        snapshots.len()
    );
    for snap in snapshots {
        for (k, x) in snap.position_m.iter().enumerate() {
            assert!(
                b.contains(*x),
                "snapshot t = {} s: bubble {} outside the box at {x:?}",
                snap.time_s,
                snap.id[k]
            );
        }
    }
    assert_eq!(s.report.counts.lost, 0);
    assert_eq!(s.result.record.lost, 0);
    assert_eq!(s.result.ckpt.measurements["lost"], 0.0);
    let rows = &s.result.record.counters;
    assert!(rows.len() > 10);
    for (t, c) in rows {
        assert_eq!(
            c.injected,
            c.vented + c.in_box + c.lost,
            "counters do not balance at t = {t} s: {c:?}"
        );
        assert_eq!(c.lost, 0, "a bubble was lost by t = {t} s");
    }
    assert!(rows
        .windows(2)
        .all(|w| w[0].0 < w[1].0 && w[0].1.injected <= w[1].1.injected && w[0].1.vented <= w[1].1.vented));
    let last = rows.last().unwrap().1;
    assert_eq!(last.in_box, bubbles.len() as u64);
    assert_eq!(last.injected, s.result.ckpt.measurements["injected"] as u64);
    assert_eq!(
        s.result.record.injection.injection_time_s.len(),
        bubbles.len(),
        "one injection time per bubble in the box"
    );
    println!(
        "{} bubbles in the box, deepest wall overlap {deepest:.3e} m",
        bubbles.len()
    );
}

/// The settled input is only read (SHA-256 before the run = after), and the
/// result's provenance names it: parent stage `settle`, parent checksum equal to
/// the file's, and a parent path that, taken relative to the result's directory,
/// is the settled file.
#[test]
fn the_settled_input_is_untouched_and_named_in_the_provenance() {
    let s = shared();
    let after = checkpoint::file_sha256(&s.settled).unwrap();
    assert_eq!(after, s.settled_sha_before, "the settled file changed");
    let prov = &s.result.ckpt.provenance;
    assert_eq!(prov.parent_stage.as_deref(), Some("settle"));
    assert_eq!(prov.parent_sha256.as_deref(), Some(s.settled_sha_before.as_str()));
    let parent = s
        .output
        .parent()
        .unwrap()
        .join(prov.parent_path.as_ref().expect("parent path"));
    assert_eq!(
        std::fs::canonicalize(parent).unwrap(),
        std::fs::canonicalize(&s.settled).unwrap()
    );
    assert_eq!(
        checkpoint::read(&s.settled).unwrap(),
        s.settled_ckpt,
        "the settled checkpoint reads differently"
    );
}

/// Injection accounting: injected ≤ requested and requested − injected − pending =
/// dropped, read from the `/injection` attributes and `/measurements`; requested is
/// the number of injections due by the last step (one every interval from t = 0);
/// every bubble ever in the box has a distinct id and was injected at a due time
/// (a multiple of the interval or later, never before t = 0).
#[test]
fn injection_accounting_adds_up() {
    let s = shared();
    let file = hdf5::File::open(&s.output).unwrap();
    let g = file.group("injection").unwrap();
    let attr = |name: &str| -> u64 { g.attr(name).unwrap().read_scalar().unwrap() };
    let (requested, pending, dropped) = (attr("requested"), attr("pending"), attr("dropped"));
    let m = &s.result.ckpt.measurements;
    let injected = m["injected"] as u64;
    println!("requested {requested}, injected {injected}, pending {pending}, dropped {dropped}");
    assert_eq!(m["requested"] as u64, requested);
    assert_eq!(m["dropped"] as u64, dropped);
    assert!(injected <= requested);
    assert!(pending <= 1);
    assert_eq!(requested - injected - pending, dropped);
    assert_eq!(
        (s.report.requested, s.report.dropped, s.report.counts.injected),
        (requested, dropped, injected)
    );
    let interval = s.config.sparge.injection_interval_s;
    let last_step_start = (s.report.steps - 1) as f64 * s.report.dt_s;
    assert_eq!(requested, (last_step_start / interval).floor() as u64 + 1);
    assert!(
        injected > 300,
        "the run should inject hundreds of bubbles, got {injected}"
    );
    let rec = &s.result.record;
    let mut all: Vec<(u64, f64)> = rec.exits.iter().map(|e| (e.id, e.injection_time_s)).collect();
    all.extend(rec.injection.injection_time_s.iter().copied());
    assert_eq!(all.len() as u64, injected);
    let ids: BTreeSet<u64> = all.iter().map(|b| b.0).collect();
    assert_eq!(ids.len(), all.len(), "two bubbles share an id");
    assert!(all.iter().all(|b| b.1 >= 0.0 && b.1 <= s.report.time_s));
}

/// `remove_soil` (the default): the grains of the settled sample that intersect the
/// nozzle box (distance from centre to box < radius) are exactly the ones removed,
/// their count (> 0 in this bed) is reported in the report, `/measurements` and
/// `/injection@removed_soil`, and every other grain is kept with its position and
/// radius bit for bit, fixed and at rest.
#[test]
fn remove_soil_removes_exactly_the_grains_in_the_nozzle_box() {
    let s = shared();
    assert_eq!(s.report.nozzle_mode, NozzleMode::RemoveSoil);
    let nozzle = nozzle_box(&s.config.nozzle);
    let before = &s.settled_ckpt.state.particles;
    let cut: BTreeSet<u64> = (0..before.len())
        .filter(|&i| nozzle.distance_m(before.position_m[i]) < before.radius_m[i])
        .map(|i| before.id[i])
        .collect();
    assert!(!cut.is_empty(), "the test bed must have grains in the nozzle box");
    assert_eq!(s.report.removed_soil, cut.len() as u64);
    assert_eq!(s.result.ckpt.measurements["removed_soil"], cut.len() as f64);
    assert_eq!(s.result.record.injection.removed_soil, cut.len() as u64);
    let after = &s.result.ckpt.state.particles;
    let soil = of_kind(after, ParticleKind::Soil);
    assert_eq!(soil.len(), before.len() - cut.len());
    for &i in &soil {
        assert!(
            !cut.contains(&after.id[i]),
            "grain {} in the nozzle box was kept",
            after.id[i]
        );
        let j = before
            .id
            .binary_search(&after.id[i])
            .expect("a kept grain comes from the settled sample");
        assert_eq!(
            after.position_m[i].to_array().map(f64::to_bits),
            before.position_m[j].to_array().map(f64::to_bits)
        );
        assert_eq!(after.radius_m[i].to_bits(), before.radius_m[j].to_bits());
        assert!(
            after.fixed[i]
                && after.velocity_m_s[i].norm() == 0.0
                && after.angular_velocity_rad_s[i].norm() == 0.0
        );
    }
    let file = hdf5::File::open(&s.output).unwrap();
    let mode: hdf5::types::VarLenUnicode = file.attr("nozzle_mode").unwrap().read_scalar().unwrap();
    assert_eq!(mode.as_str(), "remove_soil");
    println!(
        "{} of {} grains removed from the nozzle box",
        cut.len(),
        before.len()
    );
}

/// `free_space_only`: no grain is removed (the soil of the result is the settled
/// sample's, bit for bit), and every bubble is injected where it overlaps no grain
/// and no wall by more than the cap (`max_injection_overlap_fraction` × R). The
/// injection position is reconstructed from the bubble's first trajectory sample
/// (every bubble tracked at every step): one step after injection, at the injection
/// speed, so `x0 = x1 − v0 dt` to within a dt² · acceleration term (≈ 1e-6 m at the
/// default step for a bubble pressed at the cap); tolerance 2e-5 m (8 % of the cap
/// of 2.5e-4 m).
#[test]
fn free_space_only_removes_nothing_and_injects_only_into_free_space() {
    let dir = tempfile::tempdir().unwrap();
    let mut c = scene_config();
    c.nozzle.mode = NozzleMode::FreeSpaceOnly;
    // The default step (safety 0.05), so that a dt² term is far below the cap.
    c.numerics.time_step = sparge_pipe::config::TimeStepConfig::default();
    c.sparge.max_time_s = 0.0015;
    c.sparge.trajectory_every_bubble = 1;
    c.sparge.trajectory_every_steps = 1;
    let c = checked(c);
    let settled = make_settled(dir.path(), &c);
    let before = checkpoint::read(&settled).unwrap().state.particles;
    let nozzle = nozzle_box(&c.nozzle);
    let in_nozzle = (0..before.len())
        .filter(|&i| nozzle.distance_m(before.position_m[i]) < before.radius_m[i])
        .count();
    assert!(in_nozzle > 0, "the test needs grains in the nozzle box");
    let out = dir.path().join("sparge.h5");
    let report = timed("free_space_only sparge", || {
        run_to_end(&options(&settled, &out, None))
    });
    let f = read_sparge(&out);
    assert_eq!(report.removed_soil, 0);
    assert_eq!(f.ckpt.measurements["removed_soil"], 0.0);
    let after = &f.ckpt.state.particles;
    let soil = of_kind(after, ParticleKind::Soil);
    assert_eq!(soil.len(), before.len());
    for (k, &i) in soil.iter().enumerate() {
        assert_eq!(after.id[i], before.id[k]);
        assert_eq!(
            after.position_m[i].to_array().map(f64::to_bits),
            before.position_m[k].to_array().map(f64::to_bits)
        );
    }
    let file = hdf5::File::open(&out).unwrap();
    let mode: hdf5::types::VarLenUnicode = file.attr("nozzle_mode").unwrap().read_scalar().unwrap();
    assert_eq!(mode.as_str(), "free_space_only");

    // First sample of every bubble.
    let mut first = std::collections::BTreeMap::new();
    for t in &f.record.track {
        first.entry(t.id).or_insert(*t);
    }
    assert_eq!(
        first.len() as u64,
        report.counts.injected,
        "every injected bubble is tracked"
    );
    let cap = c.sparge.max_injection_overlap_fraction * support::sparge::bubble_radius_m(&c);
    let walls = sparge_pipe::scene::box_walls(&c);
    let v0 = sparge_pipe::math::Vec3::new(0.0, 0.0, c.sparge.injection_velocity_m_s);
    let (mut worst, mut near_cap) = (f64::MIN, 0usize);
    for t in first.values() {
        let x0 = t.position_m - v0 * report.dt_s;
        assert!(
            nozzle.distance_m(x0) < 1e-5,
            "bubble {} injected outside the nozzle at {x0:?}",
            t.id
        );
        let r = support::sparge::bubble_radius_m(&c);
        let mut overlap = walls
            .iter()
            .map(|w| r - w.signed_distance_m(x0))
            .fold(f64::MIN, f64::max);
        for i in 0..before.len() {
            overlap = overlap.max(r + before.radius_m[i] - (before.position_m[i] - x0).norm());
        }
        worst = worst.max(overlap);
        if overlap > 0.5 * cap {
            near_cap += 1;
        }
        assert!(
            overlap <= cap + 2e-5,
            "bubble {} injected overlapping a grain or wall by {overlap:.3e} m > cap {cap:.3e} m",
            t.id
        );
    }
    println!(
        "{in_nozzle} grains cut the nozzle box, none removed; {} bubbles injected ({} requested), worst overlap with soil/walls \
         {worst:.3e} m (cap {cap:.3e} m), {near_cap} above half the cap",
        report.counts.injected, report.requested
    );
    assert!(report.counts.injected > 30);
}

/// Regression: when the last step of a run was also a counter step (and a
/// checkpoint step), the final counter row and the final snapshot were recorded
/// twice, at the same time (seen in a run of 16100 steps with counters every 100
/// steps: the last two rows of `/counters` were identical). A run whose last step is
/// a multiple of both intervals (fixed dt = 2⁻²⁰ s, exact in binary, 2000 steps,
/// counters every 100, checkpoints every 1000 steps) must record strictly
/// increasing times in `/counters` and `/snapshots`, the last at the end time.
#[test]
fn final_counter_row_and_snapshot_are_not_duplicated_when_the_last_step_records_them() {
    let dir = tempfile::tempdir().unwrap();
    let dt = 2f64.powi(-20);
    let mut c = scene_config();
    c.numerics.time_step = sparge_pipe::config::TimeStepConfig::Fixed {
        dt_s: dt,
        unchecked: false,
    };
    c.sparge.max_time_s = 2000.0 * dt;
    c.sparge.checkpoint_interval_s = 1000.0 * dt;
    c.sparge.counters_every_steps = 100;
    let c = checked(c);
    let settled = make_settled(dir.path(), &c);
    let out = dir.path().join("sparge.h5");
    let report = run_to_end(&options(&settled, &out, None));
    assert_eq!(
        report.steps, 2000,
        "precondition: the last step is a multiple of both intervals"
    );
    let f = read_sparge(&out);
    let times: Vec<f64> = f.record.counters.iter().map(|r| r.0).collect();
    assert_eq!(times.len(), 20, "one counter row every 100 steps: {times:?}");
    assert!(
        times.windows(2).all(|w| w[0] < w[1]),
        "counter times repeat: {:?}",
        &times[times.len() - 3..]
    );
    assert_eq!(*times.last().unwrap(), report.time_s);
    let snaps: Vec<f64> = f.record.snapshots.iter().map(|s| s.time_s).collect();
    assert_eq!(
        snaps,
        vec![1000.0 * dt, 2000.0 * dt],
        "one snapshot per checkpoint step"
    );
}

/// `kept_free` (MODEL.md §5, the nozzle as a solid box while the bed is made):
/// `pack` places no grain in the nozzle box, `settle` holds the bed off it (grains
/// rest on its roof and sides with elastic overlaps below 1e-3 R, and some do rest
/// on it), the settled file lists the box wall, and `sparge` removes nothing and
/// injects into the empty cavity. A sample settled without it is refused with a
/// message naming the key. Tolerances: exact, except the elastic overlap.
#[test]
fn kept_free_nozzle_stays_empty_through_pack_and_settle_and_takes_the_bubbles() {
    let dir = tempfile::tempdir().unwrap();
    let mut c = scene_config();
    c.nozzle.mode = NozzleMode::KeptFree;
    c.sparge.max_time_s = 0.002;
    // The shared bed's 200 grains are near jamming for RSA once the nozzle is out.
    c.pack.amount = sparge_pipe::config::PackAmount::Count(180);
    // Long enough for the bed to fall onto the nozzle box (the shared bed barely moves).
    c.settle.max_time_s = 0.15;
    c.settle.min_time_s = 0.1;
    let c = checked(c);
    let settled = timed("kept_free pack + settle", || make_settled(dir.path(), &c));
    let nozzle = nozzle_box(&c.nozzle);
    let packed = checkpoint::read(&dir.path().join("packed.h5"))
        .unwrap()
        .state
        .particles;
    for i in 0..packed.len() {
        assert!(
            nozzle.distance_m(packed.position_m[i]) >= packed.radius_m[i],
            "grain {} packed into the nozzle",
            packed.id[i]
        );
    }
    let ckpt = checkpoint::read(&settled).unwrap();
    assert!(
        ckpt.walls.iter().any(|w| w.name == "nozzle"),
        "the settled file lists the nozzle wall"
    );
    let before = &ckpt.state.particles;
    let (mut deepest, mut resting) = (f64::MIN, 0);
    for i in 0..before.len() {
        let penetration = before.radius_m[i] - nozzle.distance_m(before.position_m[i]);
        deepest = deepest.max(penetration / before.radius_m[i]);
        resting += (penetration > -1e-2 * before.radius_m[i]) as usize;
    }
    println!("kept_free: deepest grain penetration {deepest:.3e} R, {resting} grains within 0.01 R of the nozzle box");
    assert!(
        deepest < 1e-3,
        "a grain entered the kept-free nozzle by {deepest:.3e} R"
    );
    assert!(
        resting > 0,
        "no grain rests on the nozzle box: the test would not show it holds the bed"
    );

    let out = dir.path().join("sparge.h5");
    let report = run_to_end(&options(&settled, &out, None));
    assert_eq!(report.nozzle_mode, NozzleMode::KeptFree);
    assert_eq!(report.removed_soil, 0);
    assert!(report.counts.injected > 0);
    let f = read_sparge(&out);
    assert_eq!(
        of_kind(&f.ckpt.state.particles, ParticleKind::Soil).len(),
        before.len()
    );
    let file = hdf5::File::open(&out).unwrap();
    let mode: hdf5::types::VarLenUnicode = file.attr("nozzle_mode").unwrap().read_scalar().unwrap();
    assert_eq!(mode.as_str(), "kept_free");

    let s = shared();
    let mut wanting = s.config.clone();
    wanting.nozzle.mode = NozzleMode::KeptFree;
    let refused = sparge_pipe::stages::sparge::sparge(&options(
        &s.settled,
        &dir.path().join("refused.h5"),
        Some(wanting),
    ));
    let Err(refusal) = refused else {
        panic!("a sample settled with remove_soil must be refused")
    };
    let message = format!("{refusal:#}");
    assert!(
        message.contains("kept_free") && message.contains("remove_soil"),
        "message: {message}"
    );
    assert!(!dir.path().join("refused.h5").exists());
}

/// A run of the shared settled sample with `c` (checked), into its own directory
/// `name` beside the shared run's result; returns its report and result path.
fn variant_run(name: &str, c: Config) -> (SpargeReport, PathBuf) {
    let s = shared();
    let dir = s.output.parent().unwrap().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let output = dir.join("sparge.h5");
    let _ = std::fs::remove_file(&output);
    (
        run_to_end(&options(&s.settled, &output, Some(checked(c)))),
        output,
    )
}

/// A step longer than the injection interval places every bubble due in it while
/// the nozzle has room (issue 11: the overdamped reading's long step must keep the
/// source's rate), each clear of those placed before it in the same step; the
/// accounting still adds up.
#[test]
fn a_step_longer_than_the_interval_places_every_bubble_due_in_it() {
    let mut c = shared().config.clone();
    let dt = 2e-6;
    c.numerics.time_step = sparge_pipe::config::TimeStepConfig::Fixed {
        dt_s: dt,
        unchecked: false,
    };
    c.sparge.injection_interval_s = dt / 4.0;
    c.sparge.max_time_s = 6.0 * dt;
    c.sparge.counters_every_steps = 1;
    let (report, output) = variant_run("several_per_step", c.clone());
    let result = read_sparge(&output);
    // Due at the starts of steps 0..=5: 1 + 4 per later step.
    assert_eq!(report.requested, 1 + 4 * (report.steps - 1));
    assert_eq!(
        report.counts.injected, report.requested,
        "the emptied nozzle has room for all"
    );
    assert_eq!(report.dropped, 0);
    // New bubbles of one step do not overlap one another by more than the cap, up to
    // the distance they moved since (one step at most at the injection speed).
    let p = &result.ckpt.state.particles;
    let bubbles = of_kind(p, ParticleKind::Bubble);
    let r = bubble_radius_m(&c);
    let moved = 2.0 * c.sparge.injection_velocity_m_s * dt * report.steps as f64;
    for (n, &i) in bubbles.iter().enumerate() {
        for &j in &bubbles[n + 1..] {
            let overlap = 2.0 * r - (p.position_m[i] - p.position_m[j]).norm();
            assert!(
                overlap <= c.sparge.max_injection_overlap_fraction * r + moved,
                "bubbles {} and {} overlap by {overlap:e} m",
                p.id[i],
                p.id[j]
            );
        }
    }
}

/// `full_nozzle: drop`: no bubble ever waits; each due bubble is either injected or
/// dropped, and a crowded nozzle (here a rate ten times the shared run's) drops some.
#[test]
fn the_drop_policy_tries_each_due_bubble_once_and_keeps_none_waiting() {
    let mut c = shared().config.clone();
    c.sparge.full_nozzle = sparge_pipe::config::FullNozzle::Drop;
    c.sparge.injection_interval_s /= 10.0;
    c.sparge.max_time_s = 0.004;
    let (report, output) = variant_run("drop_policy", c);
    let file = hdf5::File::open(&output).unwrap();
    let pending: u64 = file
        .group("injection")
        .unwrap()
        .attr("pending")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!(pending, 0);
    assert_eq!(report.requested, report.counts.injected + report.dropped);
    assert!(report.dropped > 0 && report.counts.injected > 0, "{report:?}");
}

/// Regression (issue 15, found while calibrating): starting a sparge run afresh onto
/// the output of a paused one replaced its periodic checkpoint with a new step-0 one,
/// losing the paused run's progress. It is refused, naming `--resume`, and the paused
/// checkpoint is left as it was; `--force` starts over.
#[test]
fn a_fresh_run_does_not_replace_a_paused_runs_checkpoint_without_force() {
    let s = shared();
    let dir = s.output.parent().unwrap().join("paused_then_fresh");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let output = dir.join("sparge.h5");
    let mut paused = options(&s.settled, &output, None);
    paused.stop_at_step = Some(20);
    assert!(matches!(sparge(&paused), Ok(SpargeEnd::Paused { .. })));
    let periodic = periodic_path(&output);
    let before = checkpoint::file_sha256(&periodic).unwrap();
    let err = sparge(&options(&s.settled, &output, None)).expect_err("a fresh start over a paused run");
    let message = format!("{err:#}");
    assert!(
        message.contains("--resume") && message.contains("--force"),
        "{message}"
    );
    assert_eq!(
        checkpoint::file_sha256(&periodic).unwrap(),
        before,
        "the paused run was touched"
    );
    let mut forced = options(&s.settled, &output, None);
    (forced.force, forced.stop_at_step) = (true, Some(5));
    assert!(matches!(sparge(&forced), Ok(SpargeEnd::Paused { step: 5, .. })));
}

/// `sparge.time_step` is the sparge's own step over the pipeline's
/// `numerics.time_step`: a run of the shared sample takes the step it gives (auto at
/// twice the safety: twice the shared run's step; fixed: that step), and the sample
/// it starts from serves it unchanged (the settle fingerprint ignores the key, so a
/// study with the sparge's step as an axis settles its samples once).
#[test]
fn the_sparge_takes_its_own_time_step_and_keeps_the_sample() {
    use sparge_pipe::config::{StageName, TimeStepConfig};
    use sparge_pipe::stages::fingerprint::fingerprint;
    let s = shared();
    let shared_dt = s.result.ckpt.state.dt_s;
    let TimeStepConfig::Auto { safety } = s.config.numerics.time_step else {
        panic!("the shared run takes an automatic step");
    };
    for (name, choice, dt) in [
        (
            "own_step_auto",
            TimeStepConfig::Auto { safety: 2.0 * safety },
            2.0 * shared_dt,
        ),
        (
            "own_step_fixed",
            TimeStepConfig::Fixed {
                dt_s: 0.75 * shared_dt,
                unchecked: false,
            },
            0.75 * shared_dt,
        ),
    ] {
        let mut c = s.config.clone();
        c.sparge.time_step = Some(choice);
        c.sparge.max_time_s = 5.0 * shared_dt;
        let (report, output) = variant_run(name, c.clone());
        let result = read_sparge(&output);
        assert_eq!(result.ckpt.state.dt_s, dt, "{name}");
        let steps = report.steps as f64;
        assert!(
            steps * dt >= c.sparge.max_time_s * (1.0 - 1e-12) && (steps - 1.0) * dt < c.sparge.max_time_s,
            "{name}: {steps} steps of {dt:e} s to {} s",
            c.sparge.max_time_s
        );
        assert_eq!(
            fingerprint(&c, StageName::Settle),
            fingerprint(&s.config, StageName::Settle),
            "{name}: the sample is the shared run's"
        );
        assert_ne!(
            fingerprint(&c, StageName::Sparge),
            fingerprint(&s.config, StageName::Sparge),
            "{name}: a sparge result of another step is another result"
        );
    }
    // Unset, the key is not written: a sparge fingerprint stays what it was before
    // the key existed, and results made then are still found.
    let unset = fingerprint(&s.config, StageName::Sparge);
    let sparge_section: Vec<&str> = unset
        .lines()
        .skip_while(|l| *l != "sparge:")
        .skip(1)
        .take_while(|l| l.starts_with(' '))
        .collect();
    assert!(sparge_section.len() > 5, "{unset}");
    assert!(
        !sparge_section.iter().any(|l| l.contains("time_step")),
        "{sparge_section:?}"
    );
}
