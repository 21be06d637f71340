//! The physical laws of MODEL.md as pure functions: contact law (§2) and body
//! forces from gravity and still water (§3).

pub mod contact_law;
pub mod fluid;
