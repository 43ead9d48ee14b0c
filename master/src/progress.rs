//! Progress across runs: a [`Clock`] the step loop sets at every communication point (through
//! a [`Clocked`] observer) and a progress display reads from its own thread. Used by
//! [`crate::strategy`] and [`crate::study`] (its own module, so that neither depends on the
//! other for it).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use anyhow::Result;
use model_description::ModelDescription;

use crate::engine::Observer;
use crate::output::Summary;

/// The simulated time (s) of the run under way, shared between the step loop (an observer
/// stores it at every communication point) and a progress thread.
#[derive(Debug, Clone, Default)]
pub struct Clock(Arc<AtomicU64>);

impl Clock {
    pub fn new() -> Clock {
        Clock::default()
    }
    #[inline]
    pub fn set(&self, t: f64) {
        self.0.store(t.to_bits(), Ordering::Relaxed);
    }
    pub fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

/// An observer that also tells a [`Clock`] the time of every communication point.
pub struct Clocked {
    inner: Box<dyn Observer>,
    clock: Clock,
}

impl Clocked {
    pub fn new(inner: Box<dyn Observer>, clock: Clock) -> Clocked {
        Clocked { inner, clock }
    }
}

impl Observer for Clocked {
    fn watch(&mut self, components: &[(&str, &ModelDescription)]) -> Result<Vec<(usize, String)>> {
        self.inner.watch(components)
    }
    #[inline]
    fn observe(&mut self, t: f64, values: &[f64]) {
        self.clock.set(t);
        self.inner.observe(t, values);
    }
    fn finish(&mut self, summary: &mut Summary) {
        self.inner.finish(summary)
    }
}
