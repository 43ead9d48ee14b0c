//! Wheel-rail contact: profiles and geometry (`profile`, `geometry`), normal and tangential
//! forces (`hertz`, `kik_piotrowski`, `creep`; `halfspace` a reference for tests), and the wheelset-level evaluation the multibody model calls
//! (`wheelset`).

pub mod creep;
pub mod geometry;
pub mod halfspace;
pub mod hertz;
pub mod kik_piotrowski;
pub mod profile;
pub mod wheelset;

/// The C1 blend weight `3 t² - 2 t³` of `t` clamped to [0, 1] (the smoothstep): 0 and 1 with
/// zero slope at the ends, so that a blend adds no kink of its own. The hand-over between the
/// table's points and the strips and Kik-Piotrowski's two blends use it.
pub(crate) fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}
