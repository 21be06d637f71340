//! What a stage's result depends on: the configuration with the keys the stage does
//! not read reset to their defaults. Pipelines reuse an existing stage output only
//! when its fingerprint matches; a study keys its shared settled samples by the
//! settle fingerprint; the target-porosity trials compare theirs.

use crate::config::{self, Config, NozzleMode, StageName};

/// The parts of a configuration a stage's result depends on, as YAML: the keys a
/// stage does not read are reset to their defaults before comparing. (A study keys
/// its shared settled samples by the settle fingerprint.)
pub fn fingerprint(config: &Config, stage: StageName) -> String {
    let mut c = config.clone();
    let defaults = Config::default();
    c.output = defaults.output.clone();
    if matches!(stage, StageName::Pack | StageName::Settle) {
        c.bubble = defaults.bubble.clone();
        c.sparge = defaults.sparge.clone();
        // A nozzle kept free shapes the bed; one that cuts the soil out, or injects
        // only where there is room, is sparge's alone.
        if c.nozzle.mode != NozzleMode::KeptFree {
            c.nozzle = defaults.nozzle.clone();
        }
        c.contacts.soil_bubble = defaults.contacts.soil_bubble.clone();
        c.contacts.bubble_bubble = defaults.contacts.bubble_bubble.clone();
        c.contacts.bubble_wall = defaults.contacts.bubble_wall.clone();
    }
    if stage == StageName::Pack {
        c.water = defaults.water;
        c.gravity_m_s2 = defaults.gravity_m_s2;
        c.contacts = defaults.contacts;
        c.numerics = defaults.numerics;
        c.settle = defaults.settle;
    }
    config::to_yaml(&c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nozzle_belongs_to_pack_and_settle_only_when_it_is_kept_free() {
        let resized = |mode: NozzleMode, size: f64| {
            let mut c = Config::default();
            c.nozzle.mode = mode;
            c.nozzle.size_m = [size; 3];
            c
        };
        for stage in [StageName::Pack, StageName::Settle] {
            for mode in [NozzleMode::RemoveSoil, NozzleMode::FreeSpaceOnly] {
                assert_eq!(
                    fingerprint(&resized(mode, 0.01), stage),
                    fingerprint(&resized(mode, 0.02), stage),
                    "{stage:?}: a {mode:?} nozzle is a sparge key"
                );
            }
            let (a, b) = (
                resized(NozzleMode::KeptFree, 0.01),
                resized(NozzleMode::KeptFree, 0.02),
            );
            assert_ne!(
                fingerprint(&a, stage),
                fingerprint(&b, stage),
                "{stage:?}: a nozzle kept free shapes the bed"
            );
            let mut c = resized(NozzleMode::KeptFree, 0.01);
            let before = fingerprint(&c, stage);
            c.sparge.injection_interval_s *= 2.0;
            assert_eq!(
                before,
                fingerprint(&c, stage),
                "{stage:?}: the sparge keys stay sparge's"
            );
        }
        let (a, b) = (
            resized(NozzleMode::RemoveSoil, 0.01),
            resized(NozzleMode::RemoveSoil, 0.02),
        );
        assert_ne!(
            fingerprint(&a, StageName::Sparge),
            fingerprint(&b, StageName::Sparge),
            "sparge reads the nozzle"
        );
    }
}
