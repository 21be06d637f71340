//! The `settle` stage's own persistent state as typed values, and how a checkpoint
//! stores each (as measurements, docs/CHECKPOINT.md): the phase a periodic
//! checkpoint was in and when the preparation ended (read back by `--resume`), and
//! the result's `converged`.
//!
//! To persist another value of the stage: a field here with its key and its
//! conversion both ways, and its row in docs/CHECKPOINT.md's measurements table
//! (tests/checkpoint_doc.rs compares the two).

use std::collections::BTreeMap;

/// Measurement key of the phase in periodic checkpoints ([`SettlePhase::code`]).
pub const PHASE_KEY: &str = "settle_phase";

/// Measurement key of the time the preparation phase ended, s.
pub const PREPARATION_END_KEY: &str = "preparation_end_time_s";

/// Measurement key of whether the ratio limit was reached (1) or not (0).
pub const CONVERGED_KEY: &str = "converged";

/// The phase of a settle run: first with the preparation friction
/// (`settle.preparation`), then with the contact table's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SettlePhase {
    /// Settling with the preparation friction.
    Preparation,
    /// Settling with the contact table's friction (the only phase without a
    /// preparation).
    Final,
}

impl SettlePhase {
    /// Its value in the measurement `settle_phase`: 0 preparation, 1 final.
    pub fn code(self) -> f64 {
        match self {
            SettlePhase::Preparation => 0.0,
            SettlePhase::Final => 1.0,
        }
    }

    /// Inverse of [`SettlePhase::code`]; `None` for any other value.
    pub fn from_code(code: f64) -> Option<Self> {
        if code == 0.0 {
            Some(SettlePhase::Preparation)
        } else if code == 1.0 {
            Some(SettlePhase::Final)
        } else {
            None
        }
    }
}

/// Where a settle run is, as its periodic checkpoints hold it: what `--resume`
/// continues from besides the engine's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleProgress {
    /// The current phase.
    pub phase: SettlePhase,
    /// When the preparation phase ended, s (`None` while in it, or without one).
    pub preparation_end_s: Option<f64>,
}

impl SettleProgress {
    /// The measurements of a periodic checkpoint holding it.
    pub fn to_measurements(&self) -> BTreeMap<String, f64> {
        let mut m = BTreeMap::from([(PHASE_KEY.to_string(), self.phase.code())]);
        if let Some(t) = self.preparation_end_s {
            m.insert(PREPARATION_END_KEY.to_string(), t);
        }
        m
    }

    /// Read back from a periodic checkpoint's measurements. A file without
    /// `settle_phase` was written before phases were recorded, when the final
    /// phase was the only one.
    pub fn from_measurements(m: &BTreeMap<String, f64>) -> Result<Self, String> {
        let phase = match m.get(PHASE_KEY) {
            None => SettlePhase::Final,
            Some(&code) => SettlePhase::from_code(code).ok_or_else(|| {
                format!("measurement {PHASE_KEY} is {code}; expected 0 (preparation) or 1 (final)")
            })?,
        };
        Ok(SettleProgress {
            phase,
            preparation_end_s: m.get(PREPARATION_END_KEY).copied(),
        })
    }
}

/// The value of the measurement `converged`.
pub fn converged_code(converged: bool) -> f64 {
    if converged {
        1.0
    } else {
        0.0
    }
}

/// Whether a settle result's measurements say the ratio limit was reached (only
/// a stored 1 does).
pub fn converged(m: &BTreeMap<String, f64>) -> bool {
    m.get(CONVERGED_KEY) == Some(&1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_reads_back_what_it_writes_and_refuses_unknown_phases() {
        for progress in [
            SettleProgress {
                phase: SettlePhase::Preparation,
                preparation_end_s: None,
            },
            SettleProgress {
                phase: SettlePhase::Final,
                preparation_end_s: Some(1.25),
            },
        ] {
            assert_eq!(
                SettleProgress::from_measurements(&progress.to_measurements()),
                Ok(progress)
            );
        }
        let old = SettleProgress::from_measurements(&BTreeMap::new()).unwrap();
        assert_eq!(old.phase, SettlePhase::Final, "files before phases were recorded");
        let bad = BTreeMap::from([(PHASE_KEY.to_string(), 0.5)]);
        assert!(SettleProgress::from_measurements(&bad)
            .unwrap_err()
            .contains("0.5"));
        assert!(converged(&BTreeMap::from([(
            CONVERGED_KEY.to_string(),
            converged_code(true)
        )])));
        assert!(!converged(&BTreeMap::from([(
            CONVERGED_KEY.to_string(),
            converged_code(false)
        )])));
    }
}
