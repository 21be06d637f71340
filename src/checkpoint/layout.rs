//! Names of the groups, datasets and attributes of the file layout, shared by the
//! writer, the reader and the summary. `docs/CHECKPOINT.md` documents each one.

/// Root attribute identifying the file as ours.
pub const FORMAT_ATTR: &str = "format";
/// Value of [`FORMAT_ATTR`].
pub const FORMAT: &str = "sparge-pipe checkpoint";

pub const SCHEMA_VERSION: &str = "schema_version";
pub const STAGE: &str = "stage";
pub const STATUS: &str = "status";
pub const PROGRAM_VERSION: &str = "program_version";
/// Provenance attribute: one line per resume ("version: command line").
pub const RESUMED_BY: &str = "resumed_by";
pub const STEP: &str = "step";
pub const TIME_S: &str = "time_s";
pub const DT_S: &str = "dt_s";
pub const SEED: &str = "seed";
pub const CONFIG_YAML: &str = "config_yaml";
/// The contact model's name (`contacts.model`).
pub const CONTACT_MODEL: &str = "contact_model";
/// The drag model's name (`water.drag`).
pub const DRAG_MODEL: &str = "drag_model";

pub const PARTICLES: &str = "particles";
pub const ID: &str = "id";
pub const KIND: &str = "kind";
pub const RADIUS_M: &str = "radius_m";
pub const MASS_KG: &str = "mass_kg";
pub const POSITION_M: &str = "position_m";
pub const VELOCITY_M_S: &str = "velocity_m_s";
pub const ANGULAR_VELOCITY_RAD_S: &str = "angular_velocity_rad_s";
pub const FIXED: &str = "fixed";

pub const CONTACTS: &str = "contacts";
pub const PAIR_IDS: &str = "pair_ids";
/// Prefix of the particle–particle history datasets: one per field of the
/// contact model's history ([`history_dataset`]).
pub const PAIR_HISTORY: &str = "pair_";
pub const WALL_PARTICLE_IDS: &str = "wall_particle_ids";
pub const WALL_INDEX: &str = "wall_index";
/// Prefix of the particle–wall history datasets.
pub const WALL_HISTORY: &str = "wall_";

/// The dataset of `/contacts` holding history field `field` of the contact model
/// (`ContactLaw::HISTORY`) for the contacts of `prefix` ([`PAIR_HISTORY`] or
/// [`WALL_HISTORY`]): `pair_shear_force_n`, … (docs/CHECKPOINT.md).
pub fn history_dataset(prefix: &str, field: &crate::physics::contact_law::HistoryField) -> String {
    format!("{prefix}{}", field.name)
}

pub const WALLS: &str = "walls";
pub const NAME: &str = "name";
pub const POINT_M: &str = "point_m";
pub const NORMAL: &str = "normal";
/// Per wall: [`SHAPE_PLANE`] (`point_m` a point of it, `normal` into the domain)
/// or [`SHAPE_BOX`] (`point_m` the lower corner of a solid box, `box_max_m` the
/// upper). Absent in files written before boxes existed: all planes.
pub const SHAPE: &str = "shape";
pub const SHAPE_PLANE: u8 = 0;
pub const SHAPE_BOX: u8 = 1;
pub const BOX_MAX_M: &str = "box_max_m";

pub const RNG: &str = "rng";
pub const ALGORITHM: &str = "algorithm";
/// Value of [`ALGORITHM`].
pub const CHACHA8: &str = "ChaCha8Rng";
pub const STREAM: &str = "stream";
pub const WORD_POS_HI: &str = "word_pos_hi";
pub const WORD_POS_LO: &str = "word_pos_lo";

pub const PROVENANCE: &str = "provenance";
pub const PARENT_PATH: &str = "parent_path";
pub const PARENT_SHA256: &str = "parent_sha256";
pub const PARENT_STAGE: &str = "parent_stage";
pub const COMMAND_LINE: &str = "command_line";
pub const RUN_STARTED_UTC: &str = "run_started_utc";
pub const HOST: &str = "host";
pub const THREADS: &str = "threads";
pub const WALL_TIME_S: &str = "wall_time_s";

pub const MEASUREMENTS: &str = "measurements";
/// One string attribute per measurement: its unit (`crate::checkpoint::measurement_unit`).
pub const MEASUREMENT_UNITS: &str = "measurement_units";

/// Attribute giving the unit of a dataset.
pub const UNITS: &str = "units";

/// Groups written by this module; anything else at the root is a stage's extra.
pub const CORE_GROUPS: [&str; 7] = [
    PARTICLES,
    CONTACTS,
    WALLS,
    RNG,
    PROVENANCE,
    MEASUREMENTS,
    MEASUREMENT_UNITS,
];
