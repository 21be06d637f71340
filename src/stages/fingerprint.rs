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
        // A nozzle kept free shapes the bed: its keys then belong to pack and settle.
        let kept_free = (c.sparge.nozzle_mode == NozzleMode::KeptFree).then(|| c.sparge.clone());
        c.sparge = defaults.sparge.clone();
        if let Some(s) = kept_free {
            (
                c.sparge.nozzle_mode,
                c.sparge.nozzle_size_m,
                c.sparge.nozzle_center_xy_m,
            ) = (s.nozzle_mode, s.nozzle_size_m, s.nozzle_center_xy_m);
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
    fn nozzle_keys_belong_to_pack_and_settle_only_when_the_nozzle_is_kept_free() {
        let resized = |mode: NozzleMode, size: f64| {
            let mut c = Config::default();
            c.sparge.nozzle_mode = mode;
            c.sparge.nozzle_size_m = [size; 3];
            c
        };
        for stage in [StageName::Pack, StageName::Settle] {
            let (a, b) = (
                resized(NozzleMode::RemoveSoil, 0.01),
                resized(NozzleMode::RemoveSoil, 0.02),
            );
            assert_eq!(
                fingerprint(&a, stage),
                fingerprint(&b, stage),
                "{stage:?}: remove_soil nozzle is a sparge key"
            );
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
                "{stage:?}: other sparge keys stay sparge's"
            );
        }
    }
}
