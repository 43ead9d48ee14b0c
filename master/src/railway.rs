//! The railway summary: the peak derailment ratio of each wagon in each curve (DESIGN.md, the
//! summary's `peak_yq`), as an [`Observer`] of the recorded outputs outside the generic engine.
//!
//! A wagon is a group of outputs `wagon[K].axle[1].curvature`, `wagon[K].axle[1].left.YQ2m`
//! and `wagon[K].axle[1].right.YQ2m` (axle 1 is the wagon's leading wheelset, WagonGroup's
//! table). A curve of that wagon is a run of communication points where the leading
//! wheelset's track curvature is nonzero (transitions included, so the window follows the
//! wheelset, not the route's data); a change of sign with no tangent point between starts a
//! new curve (a reverse curve is two curves). Curves are numbered `curve1`, `curve2`, ... in
//! the order the wheelset enters them. The peak is the maximum of `YQ2m` of the outer wheel:
//! the right wheel where the curvature is positive (a left-hand curve, the route's sign), the
//! left wheel where it is negative.

use std::collections::BTreeMap;

use anyhow::{bail, Result};
use model_description::{BaseType, Causality, ModelDescription};

use crate::engine::Observer;
use crate::output::Summary;

/// Curves per wagon allocated before the run: a wagon entering more allocates once more at
/// that entry (an event, not a step).
const CURVES_RESERVED: usize = 16;

/// One wagon's curve windows and peaks.
#[derive(Debug, Clone)]
struct Wagon {
    /// Its key in `peak_yq`: `wagon120` (prefixed with the component when several have wagons).
    key: String,
    /// Sign of the curvature at the last point (0: on tangent).
    sign: i8,
    /// The peak `YQ2m` of the outer wheel per curve, in the order entered.
    peaks: Vec<f64>,
}

/// Peak `YQ2m` per wagon and curve.
#[derive(Debug, Clone, Default)]
pub struct RailwaySummary {
    wagons: Vec<Wagon>,
}

impl RailwaySummary {
    pub fn new() -> RailwaySummary {
        RailwaySummary::default()
    }

    /// A summary of wagons with these keys, watching values in the order of
    /// [`Observer::observe`]: per wagon its leading wheelset's curvature (1/m), then the
    /// left and the right wheel's `YQ2m`.
    pub fn with_wagons<S: Into<String>>(keys: impl IntoIterator<Item = S>) -> RailwaySummary {
        RailwaySummary {
            wagons: keys
                .into_iter()
                .map(|k| Wagon {
                    key: k.into(),
                    sign: 0,
                    peaks: Vec::with_capacity(CURVES_RESERVED),
                })
                .collect(),
        }
    }

    /// `peak_yq` of the summary: wagon -> `curveN` -> peak; `None` without wagons.
    pub fn peak_yq(&self) -> Option<BTreeMap<String, BTreeMap<String, f64>>> {
        if self.wagons.is_empty() {
            return None;
        }
        Some(
            self.wagons
                .iter()
                .map(|w| {
                    let curves = w
                        .peaks
                        .iter()
                        .enumerate()
                        .map(|(i, &p)| (format!("curve{}", i + 1), p))
                        .collect();
                    (w.key.clone(), curves)
                })
                .collect(),
        )
    }
}

/// The wagon number K of `wagon[K].axle[1].curvature`.
fn leading_curvature(name: &str) -> Option<&str> {
    name.strip_prefix("wagon[")?
        .strip_suffix("].axle[1].curvature")
        .filter(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
}

impl Observer for RailwaySummary {
    fn watch(&mut self, components: &[(&str, &ModelDescription)]) -> Result<Vec<(usize, String)>> {
        let mut found: Vec<(usize, &str, &str)> = Vec::new();
        for (ci, (comp, md)) in components.iter().enumerate() {
            for v in &md.model_variables {
                if v.causality != Causality::Output || v.kind.base_type() != BaseType::Real {
                    continue;
                }
                if let Some(k) = leading_curvature(&v.name) {
                    found.push((ci, comp, k));
                }
            }
        }
        let several = {
            let mut comps: Vec<usize> = found.iter().map(|f| f.0).collect();
            comps.dedup();
            comps.len() > 1
        };
        let mut watched = Vec::with_capacity(3 * found.len());
        let mut keys = Vec::with_capacity(found.len());
        for &(ci, comp, k) in &found {
            let md = components[ci].1;
            watched.push((ci, format!("wagon[{k}].axle[1].curvature")));
            for side in ["left", "right"] {
                let name = format!("wagon[{k}].axle[1].{side}.YQ2m");
                let real_output = md.variable(&name).is_some_and(|v| {
                    v.causality == Causality::Output && v.kind.base_type() == BaseType::Real
                });
                if !real_output {
                    bail!(
                        "component {comp}: wagon[{k}].axle[1].curvature is an output but {name} is not a Real output: the railway summary needs both wheels' YQ2m of each wagon's leading wheelset"
                    );
                }
                watched.push((ci, name));
            }
            keys.push(if several {
                format!("{comp}.wagon{k}")
            } else {
                format!("wagon{k}")
            });
        }
        *self = RailwaySummary::with_wagons(keys);
        Ok(watched)
    }

    #[inline]
    fn observe(&mut self, _t: f64, values: &[f64]) {
        for (w, v) in self.wagons.iter_mut().zip(values.chunks_exact(3)) {
            let (curvature, left, right) = (v[0], v[1], v[2]);
            let sign = if curvature > 0.0 {
                1
            } else if curvature < 0.0 {
                -1
            } else {
                0
            };
            if sign != 0 {
                if sign != w.sign {
                    w.peaks.push(f64::NEG_INFINITY);
                }
                let outer = if sign > 0 { right } else { left };
                let last = w.peaks.last_mut().expect("pushed at entry");
                *last = last.max(outer);
            }
            w.sign = sign;
        }
    }

    fn finish(&mut self, summary: &mut Summary) {
        summary.peak_yq = self.peak_yq();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One point of one wagon: curvature (1/m), left and right YQ2m.
    fn feed(s: &mut RailwaySummary, points: &[(f64, f64, f64)]) {
        for (i, &(k, l, r)) in points.iter().enumerate() {
            s.observe(i as f64, &[k, l, r]);
        }
    }

    #[test]
    fn peaks_follow_the_outer_wheel_per_curve_in_order_of_entry() {
        let mut s = RailwaySummary::with_wagons(["wagon120"]);
        feed(
            &mut s,
            &[
                (0.0, 0.9, 0.9), // tangent: ignored however large
                (0.001, 0.7, 0.2),
                (0.005, 0.8, 0.41), // left-hand curve: the right wheel is outer
                (0.002, 0.1, 0.3),
                (0.0, 0.0, 0.95),    // tangent again
                (-0.004, 0.33, 0.9), // right-hand curve: the left wheel is outer
                (-0.004, 0.2, 0.9),
                (0.003, 0.6, 0.25), // reverse curve without a tangent point: a third curve
            ],
        );
        let p = s.peak_yq().unwrap();
        let w = &p["wagon120"];
        assert_eq!(w.len(), 3, "{w:?}");
        assert_eq!(w["curve1"], 0.41);
        assert_eq!(w["curve2"], 0.33);
        assert_eq!(w["curve3"], 0.25);
    }

    #[test]
    fn a_negative_peak_is_kept_and_tangent_only_gives_no_curve() {
        let mut s = RailwaySummary::with_wagons(["wagon117", "wagon118"]);
        // Wagon 117 always on tangent; wagon 118 in one curve with a negative outer ratio.
        for (i, r) in [-0.3, -0.2, -0.25].into_iter().enumerate() {
            s.observe(i as f64, &[0.0, 0.5, 0.5, 0.002, 0.9, r]);
        }
        let p = s.peak_yq().unwrap();
        assert!(p["wagon117"].is_empty());
        assert_eq!(p["wagon118"]["curve1"], -0.2);
        assert_eq!(RailwaySummary::new().peak_yq(), None);
    }

    #[test]
    fn only_the_leading_wheelsets_curvature_names_a_wagon() {
        assert_eq!(
            leading_curvature("wagon[120].axle[1].curvature"),
            Some("120")
        );
        assert_eq!(leading_curvature("wagon[120].axle[2].curvature"), None);
        assert_eq!(leading_curvature("wagon[].axle[1].curvature"), None);
        assert_eq!(leading_curvature("wagon[1x].axle[1].curvature"), None);
    }
}
