//! The Manchester Contact Benchmark wheelset (S1002 on UIC60, `data/manchester_benchmark.toml`),
//! shared by the contact tests and benches.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use fmu_wagons::contact::creep::WheelsetMotion;
use fmu_wagons::contact::geometry::{
    ContactTable, SearchSettings, Side, StripAtPose, TrackWheelset, WheelStrips, WheelsetGeometry,
};
use fmu_wagons::contact::kik_piotrowski::Strips;
use fmu_wagons::contact::profile::{read_profile, Profile};
use fmu_wagons::contact::wheelset::{
    ContactSettings, WheelForces, WheelsetContactModel, WheelsetPose,
};

/// A global allocator that counts allocations, for the no-allocation tests: each such test
/// binary installs it (`#[global_allocator] static GLOBAL: common::CountingAllocator =
/// common::CountingAllocator;`) and reads [`allocations`] before and after the calls. Counted
/// per thread: the test harness's own thread allocates while a test runs (its bookkeeping
/// after spawning the test's thread; 2-4 allocations seen in debug builds), and tests of one
/// binary run side by side.
pub struct CountingAllocator;

thread_local! {
    // const-initialised, no destructor: safe to touch from inside the allocator
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

unsafe impl std::alloc::GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        // `try_with`: a thread being torn down may still allocate
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

/// Allocations counted so far on this thread by [`CountingAllocator`] (0 where it is not
/// installed).
pub fn allocations() -> usize {
    ALLOCATIONS.with(|n| n.get())
}

pub fn crate_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// The benchmark's track and wheelset dimensions, read from the data file.
pub fn manchester_dims() -> TrackWheelset {
    let path = crate_dir().join("data/manchester_benchmark.toml");
    let text = std::fs::read_to_string(&path).expect("data/manchester_benchmark.toml");
    toml::from_str(&text).expect("a complete TrackWheelset")
}

/// The S1002 / UIC60 wheelset geometry on the benchmark's track.
pub fn manchester(settings: SearchSettings) -> WheelsetGeometry {
    let dir = crate_dir().join("profiles");
    let w = read_profile(&dir.join("MBench_S1002_v3.prw")).unwrap();
    let r = read_profile(&dir.join("MBench_UIC60_v3.prr")).unwrap();
    WheelsetGeometry::new(&w, &r, manchester_dims(), settings).unwrap()
}

/// The wagon's wheelset (`tests/data/contact.toml`: its search settings, dy = 0.1 mm) with the
/// table of the loaded-pose measurements and the push-back test (y_max 8 mm, yaw +-20 mrad in 5
/// nodes 10 mrad apart), and the profiles it reads (wheel, rail).
pub fn wagon_loaded_pose_settings() -> (ContactSettings, Profile, Profile) {
    let dir = crate_dir();
    let text = std::fs::read_to_string(dir.join("tests/data/contact.toml")).unwrap();
    let mut s = ContactSettings::from_toml_section(&text, "tests/data/contact.toml").unwrap();
    s.table.y_max = 0.008;
    s.table.yaw_max = 0.02;
    s.table.yaw_nodes = 5;
    let w = read_profile(&dir.join(&s.wheel_profile)).unwrap();
    let r = read_profile(&dir.join(&s.rail_profile)).unwrap();
    (s, w, r)
}

/// `s` with the flange band's hand-over ([contact.band]) moved beyond any table (|y| 1-2 m):
/// the table's Hertz points on every wheel everywhere, for the tests that measure the table.
pub fn table_only(mut s: ContactSettings) -> ContactSettings {
    s.band.handover_start = 1.0;
    s.band.handover_end = 2.0;
    s
}

/// `table`'s interpolated rigid pose at (y, yaw) lowered by `depth` (m), same roll.
pub fn lowered(table: &ContactTable, y: f64, yaw: f64, depth: f64) -> WheelsetPose {
    let c = table.lookup_lean(y, yaw).unwrap();
    WheelsetPose {
        y,
        yaw,
        z: c.z - depth,
        roll: c.roll,
    }
}

/// The table model's forces on the `side` wheel at `pose`, rolling at 20 m/s with no motion
/// across the rails (so no normal damping: N is the normal contact law's alone).
pub fn table_wheel(model: &WheelsetContactModel, side: Side, pose: &WheelsetPose) -> WheelForces {
    let motion = WheelsetMotion {
        forward_speed: 20.0,
        ..Default::default()
    };
    let f = model.evaluate(pose, &motion, 0.0, f64::NAN).unwrap();
    f.wheels[match side {
        Side::Left => 0,
        Side::Right => 1,
    }]
}

/// The strips of the `side` wheel's overlap regions at `pose` (at most `capacity`), seeded by
/// `table`'s points of that wheel at (y, yaw).
pub fn overlap_strips(
    strips: &WheelStrips,
    geometry: &WheelsetGeometry,
    table: &ContactTable,
    side: Side,
    pose: &WheelsetPose,
    capacity: usize,
) -> Vec<StripAtPose> {
    let c = table.lookup_lean(pose.y, pose.yaw).unwrap();
    let seeds: Vec<f64> = c.wheel(side).points().iter().map(|q| q.s_wheel).collect();
    let mut out = vec![StripAtPose::default(); capacity];
    let n = strips
        .overlap_regions(
            geometry, side, pose.y, pose.yaw, pose.z, pose.roll, &seeds, &mut out,
        )
        .unwrap();
    out.truncate(n);
    out
}

/// Strips as the normal-contact models' input columns (`kik_piotrowski::Strips`).
pub struct StripColumns {
    pub centre: Vec<f64>,
    pub width: Vec<f64>,
    pub overlap: Vec<f64>,
    pub curvature: Vec<f64>,
}

impl StripColumns {
    pub fn new(v: &[StripAtPose]) -> Self {
        Self {
            centre: v.iter().map(|q| q.arc).collect(),
            width: v.iter().map(|q| q.width).collect(),
            overlap: v.iter().map(|q| q.overlap).collect(),
            curvature: v.iter().map(|q| q.rolling_curvature).collect(),
        }
    }

    /// The strips `r` of these.
    pub fn part(&self, r: std::ops::Range<usize>) -> StripColumns {
        StripColumns {
            centre: self.centre[r.clone()].to_vec(),
            width: self.width[r.clone()].to_vec(),
            overlap: self.overlap[r.clone()].to_vec(),
            curvature: self.curvature[r].to_vec(),
        }
    }

    pub fn strips(&self) -> Strips<'_> {
        Strips {
            centre: &self.centre,
            width: &self.width,
            overlap: &self.overlap,
            rolling_curvature: &self.curvature,
        }
    }
}

/// The `k`-th of `n` varied wheelset cases of the `contact_wheelset` bench and the lean
/// evaluation's test: tread and flange (y within +-8 mm), yawed +-10 mrad, pressed 120-200 um
/// below `table`'s interpolated rigid pose, moving laterally and in yaw at 20 m/s.
pub fn varied_wheelset_case(
    table: &ContactTable,
    k: usize,
    n: usize,
) -> (WheelsetPose, WheelsetMotion) {
    varied_case(table, k, n, |u| -0.008 + 0.016 * u)
}

/// [`varied_wheelset_case`] with |y| in `[lo, hi]` (m), left and right alternately.
pub fn varied_wheelset_case_between(
    table: &ContactTable,
    k: usize,
    n: usize,
    lo: f64,
    hi: f64,
) -> (WheelsetPose, WheelsetMotion) {
    let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
    varied_case(table, k, n, |u| sign * (lo + (hi - lo) * u))
}

/// The varied cases with the lateral shift `shift(u)` of the case's first spread `u` in [0, 1).
fn varied_case(
    table: &ContactTable,
    k: usize,
    n: usize,
    shift: impl Fn(f64) -> f64,
) -> (WheelsetPose, WheelsetMotion) {
    let u = (k * 37 % n) as f64 / n as f64;
    let v = (k * 101 % n) as f64 / n as f64;
    let y = shift(u);
    let yaw = -0.01 + 0.02 * v;
    let rigid = table.lookup(y, yaw).unwrap();
    let pose = WheelsetPose {
        y,
        z: rigid.z - 120e-6 - 80e-6 * v,
        roll: rigid.roll + 1e-5 * (u - 0.5),
        yaw,
    };
    let motion = WheelsetMotion {
        forward_speed: 20.0,
        lateral_velocity: 0.02 * (u - 0.5),
        yaw_rate: 0.04 * (v - 0.5),
        ..Default::default()
    };
    (pose, motion)
}
