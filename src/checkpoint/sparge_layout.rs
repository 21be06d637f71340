//! The layout of a sparge result beyond the core checkpoint (`layout`): the nozzle
//! attributes at the root and the groups `/exits`, `/trajectories`, `/counters`,
//! `/snapshots` and `/injection`, each a module of its dataset and attribute names.
//!
//! One description shared by the writer (`stages::sparge::record`), the reader of
//! `analyze` (`analyze::input`) and the ParaView sidecar (`xdmf`);
//! `docs/CHECKPOINT.md` documents each name with its shape and unit. To add a
//! column, add its name here and write, read and document it.

/// Root attribute: centre of the nozzle box, m (3).
pub const NOZZLE_CENTER_M: &str = "nozzle_center_m";
/// Root attribute: edge lengths of the nozzle box, m (3).
pub const NOZZLE_SIZE_M: &str = "nozzle_size_m";
/// Root attribute: `nozzle.mode` as text.
pub const NOZZLE_MODE: &str = "nozzle_mode";

/// `/exits`: every vented bubble, once, in order of exit.
pub mod exits {
    /// The group.
    pub const GROUP: &str = "exits";
    /// Bubble id.
    pub const ID: &str = "id";
    /// Exit position x, m.
    pub const X_M: &str = "x_m";
    /// Exit position y, m.
    pub const Y_M: &str = "y_m";
    /// Exit time, s.
    pub const TIME_S: &str = "time_s";
    /// Injection time, s.
    pub const INJECTION_TIME_S: &str = "injection_time_s";
}

/// `/trajectories`: sampled bubble positions.
pub mod trajectories {
    /// The group.
    pub const GROUP: &str = "trajectories";
    /// Bubble id.
    pub const ID: &str = "id";
    /// Sample time, s.
    pub const TIME_S: &str = "time_s";
    /// Position, m (T, 3).
    pub const POSITION_M: &str = "position_m";
}

/// `/counters`: running counts.
pub mod counters {
    /// The group.
    pub const GROUP: &str = "counters";
    /// Time of the row, s.
    pub const TIME_S: &str = "time_s";
    /// Bubbles injected so far.
    pub const INJECTED: &str = "injected";
    /// Bubbles vented so far.
    pub const VENTED: &str = "vented";
    /// Bubbles in the box.
    pub const IN_BOX: &str = "in_box";
    /// Bubbles lost (left the box other than through the surface).
    pub const LOST: &str = "lost";
}

/// `/snapshots/NNNN`: the bubbles at each checkpoint (names as in `/particles`).
pub mod snapshots {
    /// The group holding one subgroup per snapshot.
    pub const GROUP: &str = "snapshots";
    /// Attribute of a snapshot: its time, s.
    pub const TIME_S: &str = "time_s";
    /// Bubble id.
    pub const ID: &str = "id";
    /// Particle kind (1, bubble).
    pub const KIND: &str = "kind";
    /// Radius, m.
    pub const RADIUS_M: &str = "radius_m";
    /// Position, m (N, 3).
    pub const POSITION_M: &str = "position_m";
    /// Velocity, m/s (N, 3).
    pub const VELOCITY_M_S: &str = "velocity_m_s";

    /// The name of snapshot `k` in [`GROUP`] (`0000`, `0001`, …: they sort by time).
    pub fn name(k: usize) -> String {
        format!("{k:04}")
    }
}

/// `/injection`: the injection bookkeeping a resume continues.
pub mod injection {
    /// The group.
    pub const GROUP: &str = "injection";
    /// Attribute: injections due so far.
    pub const REQUESTED: &str = "requested";
    /// Attribute: due injections waiting for room (at most 1).
    pub const PENDING: &str = "pending";
    /// Attribute: due injections dropped.
    pub const DROPPED: &str = "dropped";
    /// Attribute: the id of the first bubble.
    pub const FIRST_BUBBLE_ID: &str = "first_bubble_id";
    /// Attribute: soil grains cut out of the nozzle box.
    pub const REMOVED_SOIL: &str = "removed_soil";
    /// Attribute: bubbles lost so far.
    pub const LOST: &str = "lost";
    /// Dataset: ids of the bubbles in the box.
    pub const BUBBLE_ID: &str = "bubble_id";
    /// Dataset: their injection times, s.
    pub const BUBBLE_INJECTION_TIME_S: &str = "bubble_injection_time_s";
}
