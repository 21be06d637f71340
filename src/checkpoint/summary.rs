//! The human-readable summary printed by `sparge-pipe inspect`: what a checkpoint
//! holds and where it came from, following the provenance chain through the
//! parents' files and checking each one's SHA-256 against the recorded value.

use super::layout as l;
use super::read::{open, read, read_provenance, Reader};
use super::{file_sha256, Checkpoint, CheckpointError, Provenance};
use crate::particles::ParticleKind;
use crate::scene::WallShape;
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Longest provenance chain followed (a guard against pathological files).
const MAX_CHAIN: usize = 64;

/// A multi-line summary of the checkpoint at `path`: stage and status, particle
/// counts per kind (and fixed), contacts, step, simulated time, time step,
/// measurements, groups added by the stage, and the provenance chain. Each parent
/// is looked up (relative paths against the directory of the file that names it)
/// and reported with its stage and whether its SHA-256 still matches the recorded
/// one, or as "missing".
pub fn summary(path: &Path) -> Result<String, CheckpointError> {
    let ckpt = read(path)?;
    let extra_groups = {
        let file = open(path)?;
        let members = file
            .member_names()
            .map_err(|e| Reader::new(path).hdf5("root members", e))?;
        members
            .into_iter()
            .filter(|m| !l::CORE_GROUPS.contains(&m.as_str()))
            .collect::<Vec<_>>()
    };
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = describe(&mut out, path, &ckpt, &extra_groups);
    Ok(out)
}

fn describe(out: &mut String, path: &Path, c: &Checkpoint, extra_groups: &[String]) -> std::fmt::Result {
    let p = &c.state.particles;
    writeln!(out, "file:         {}", path.display())?;
    writeln!(out, "stage:        {} ({})", c.stage, c.status.as_str())?;
    writeln!(
        out,
        "written by:   {} (schema {})",
        c.provenance.program_version,
        super::SCHEMA_VERSION
    )?;
    let per_kind: Vec<String> = [ParticleKind::Soil, ParticleKind::Bubble]
        .iter()
        .map(|&kind| {
            let count = p.count_of(kind);
            let fixed = (0..p.len()).filter(|&k| p.kind[k] == kind && p.fixed[k]).count();
            format!("{count} {} ({fixed} fixed)", kind.name())
        })
        .collect();
    writeln!(out, "particles:    {} = {}", p.len(), per_kind.join(", "))?;
    writeln!(
        out,
        "contacts:     {} particle–particle, {} particle–wall",
        c.contacts.pairs.len(),
        c.contacts.walls.len()
    )?;
    let walls: Vec<String> = c
        .walls
        .iter()
        .map(|w| match w.shape {
            WallShape::Plane { .. } => w.name.clone(),
            WallShape::Box(_) => format!("{} (solid box)", w.name),
        })
        .collect();
    writeln!(out, "walls:        {}", walls.join(", "))?;
    writeln!(out, "step:         {}", c.state.step)?;
    writeln!(
        out,
        "time:         {:.6} s (dt = {:.4e} s)",
        c.state.time_s, c.state.dt_s
    )?;
    writeln!(out, "seed:         {}", c.provenance.seed)?;
    match &c.rng {
        Some(r) => writeln!(
            out,
            "rng:          ChaCha8Rng seed {} stream {} word_pos {}",
            r.seed, r.stream, r.word_pos
        )?,
        None => writeln!(out, "rng:          (none)")?,
    }
    if c.measurements.is_empty() {
        writeln!(out, "measurements: (none)")?;
    } else {
        writeln!(out, "measurements:")?;
        let width = c.measurements.keys().map(|k| k.len()).max().unwrap_or(0);
        for (name, value) in &c.measurements {
            writeln!(out, "  {name:<width$} = {value}")?;
        }
    }
    if !extra_groups.is_empty() {
        writeln!(out, "stage groups: {}", extra_groups.join(", "))?;
    }
    writeln!(out, "command:      {}", c.provenance.command_line)?;
    for resume in &c.provenance.resumed_by {
        writeln!(out, "resumed by:   {resume}")?;
    }
    let p = &c.provenance;
    if let (Some(date), Some(host)) = (&p.run_started_utc, &p.host) {
        let threads = p.threads.map_or(String::new(), |t| format!(", {t} threads"));
        let wall = p
            .wall_time_s
            .map_or(String::new(), |w| format!(", wall time {w:.1} s"));
        writeln!(out, "run:          started {date} on {host}{threads}{wall}")?;
    }
    writeln!(out, "provenance:")?;
    chain(out, path, &c.provenance)
}

/// One line per ancestor, from the parent up.
fn chain(out: &mut String, path: &Path, provenance: &Provenance) -> std::fmt::Result {
    let mut child = path.to_path_buf();
    let mut prov = provenance.clone();
    let mut seen: HashSet<PathBuf> = HashSet::new();
    seen.insert(child.canonicalize().unwrap_or_else(|_| child.clone()));
    for depth in 1..=MAX_CHAIN {
        let Some(recorded) = prov.parent_path.clone() else {
            if depth == 1 {
                writeln!(out, "  (no parent: a first stage)")?;
            }
            return Ok(());
        };
        let resolved = prov.parent_from(&child).expect("a parent path was recorded");
        let shown = if resolved == Path::new(&recorded) {
            recorded.clone()
        } else {
            format!("{recorded} (= {})", resolved.display())
        };
        write!(out, "  {depth}. {shown}: ")?;
        if !resolved.is_file() {
            let stage = prov
                .parent_stage
                .as_deref()
                .map(|s| format!(" (recorded stage {s})"))
                .unwrap_or_default();
            return writeln!(out, "missing{stage}");
        }
        let (stage, status, parent_prov) = match header(&resolved) {
            Ok(h) => h,
            Err(e) => return writeln!(out, "unreadable: {e}"),
        };
        write!(out, "stage {stage} ({status})")?;
        if let Some(s) = prov.parent_stage.as_deref().filter(|s| *s != stage) {
            write!(out, ", but the child recorded stage {s}")?;
        }
        match (file_sha256(&resolved), prov.parent_sha256.as_deref()) {
            (Ok(actual), Some(expected)) if actual == expected => writeln!(out, ", SHA-256 matches")?,
            (Ok(actual), Some(expected)) => {
                writeln!(out, ", SHA-256 MISMATCH (recorded {expected}, file now {actual})")?
            }
            (Ok(_), None) => writeln!(out, ", no SHA-256 recorded")?,
            (Err(e), _) => writeln!(out, ", SHA-256 not computed: {e}")?,
        }
        if !seen.insert(resolved.canonicalize().unwrap_or_else(|_| resolved.clone())) {
            return writeln!(out, "  (cycle: this file was already listed; stopping)");
        }
        child = resolved;
        prov = parent_prov;
    }
    writeln!(out, "  (chain longer than {MAX_CHAIN}; stopping)")
}

/// Stage, status and provenance of a parent, without reading its arrays.
fn header(path: &Path) -> Result<(String, String, Provenance), CheckpointError> {
    super::probe::probe(path, || header_unprobed(path))?;
    header_unprobed(path)
}

fn header_unprobed(path: &Path) -> Result<(String, String, Provenance), CheckpointError> {
    let file = open(path)?;
    let r = Reader::new(path);
    let stage = r.str_attr(&file, "", l::STAGE)?;
    let status = r.str_attr(&file, "", l::STATUS)?;
    Ok((stage, status, read_provenance(&r, &file)?))
}
