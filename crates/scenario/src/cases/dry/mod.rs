//! The dry cases: particles and walls with the linear spring-dashpot contact and nothing else
//! (`restitution-dry`, `collision-pair`, `gravity-packing`, `rough-wall-slide`), each built
//! with [`crate::cases::dry()`].

pub mod collision_pair;
pub mod gravity_packing;
pub mod restitution_dry;
pub mod rough_wall_slide;

use crate::format::TopLevel;

/// What a dry case does instead of the top-level block it does not use.
pub(crate) fn unused_note(block: TopLevel) -> String {
    match block {
        TopLevel::Seed => "(the case draws no random numbers); remove it".into(),
        TopLevel::Gravity => "(the pair collides without gravity); remove it".into(),
        _ => "(the case does not read it); remove it".into(),
    }
}
