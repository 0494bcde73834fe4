//! A LiDAR's beams in wedges, each covered by a parry triangle from the scan's origin: a beam
//! then tries only the neighbours whose boxes meet its wedge's triangle
//! ([`World::cast_fan`](super::World::cast_fan)), instead of every neighbour nearer than its hit.

use rapier2d::parry::shape::Triangle;

use super::pose::Vector;
use crate::Real;

/// A wedge's width, degrees, about: narrower wedges keep fewer neighbours each, and each wedge
/// costs a box-triangle test per neighbour a step (for 180 beams, 15 beams a wedge; 10, 12 or
/// 18 count more instructions a step, docs/BENCHMARKS.md).
const WEDGE_DEG: Real = 30.0;

/// How far behind the origin a wedge's apex lies, metres, and how much farther than the reach its
/// far edge: either way the triangle holds its beams with room to spare for rounding, near the
/// origin as at the range.
const APEX_BACK: Real = 1e-2;
const FAR_SLACK: Real = 1e-3;

/// A scan's evenly spread beams grouped in consecutive wedges, in the body frame; each wedge's
/// sides lie half a beam step outside its outer beams, so that every beam is strictly inside
/// its wedge.
#[derive(Clone, Debug)]
pub struct Fan {
    /// Where each wedge's beams end (exclusive), the first wedge starting at beam 0.
    ends: Vec<usize>,
    /// Each wedge's clockwise side, counter-clockwise side and apex offset, in the body frame.
    corners: Vec<[[Real; 2]; 3]>,
    /// The same turned to the world frame by [`Fan::turn`] and scaled: offsets from the origin.
    turned: Vec<[[Real; 2]; 3]>,
}

impl Fan {
    /// The fan of beams at `angles_deg` (ascending, evenly spread, from the heading) reaching
    /// `reach` metres from the origin, as [`SensorConfig::reading_angles_deg`] gives a LiDAR's;
    /// `None` for fewer than two beams, or beams more than 90 degrees apart.
    ///
    /// [`SensorConfig::reading_angles_deg`]: crate::sensors::SensorConfig::reading_angles_deg
    pub fn new(angles_deg: &[Real], reach: Real) -> Option<Fan> {
        let [first, second, ..] = angles_deg else {
            return None;
        };
        let step = second - first;
        // Wider steps would make a wedge's far corners run off: its far edge is a chord.
        if step.is_nan() || step <= 0.0 || step > 90.0 {
            return None;
        }
        let per = ((WEDGE_DEG / step).round() as usize).max(1);
        let unit = |deg: Real| {
            let (s, c) = deg.to_radians().sin_cos();
            [c, s]
        };
        let mut ends = Vec::new();
        let mut corners = Vec::new();
        let mut start = 0;
        while start < angles_deg.len() {
            let end = (start + per).min(angles_deg.len());
            let lo = angles_deg[start] - step / 2.0;
            let hi = angles_deg[end - 1] + step / 2.0;
            // The far edge is a chord: at `reach / cos(half width)` it passes beyond the range
            // in every direction of the wedge.
            let half = ((hi - lo) / 2.0).to_radians();
            let far = reach / half.cos() * (1.0 + FAR_SLACK) + APEX_BACK;
            let [a, b] = [unit(lo), unit(hi)];
            let mid = unit((lo + hi) / 2.0);
            corners.push([
                [a[0] * far, a[1] * far],
                [b[0] * far, b[1] * far],
                [-mid[0] * APEX_BACK, -mid[1] * APEX_BACK],
            ]);
            ends.push(end);
            start = end;
        }
        Some(Fan {
            turned: corners.clone(),
            ends,
            corners,
        })
    }

    /// Number of beams.
    pub fn beams(&self) -> usize {
        self.ends.last().copied().unwrap_or(0)
    }

    /// Turn the wedges to a heading of sine `s` and cosine `c`.
    pub fn turn(&mut self, s: Real, c: Real) {
        for (w, body) in self.turned.iter_mut().zip(&self.corners) {
            for (w, b) in w.iter_mut().zip(body) {
                *w = [c * b[0] - s * b[1], s * b[0] + c * b[1]];
            }
        }
    }

    /// Each wedge's end beam (exclusive) and its triangle from `origin`, as last turned.
    pub(super) fn wedges(&self, origin: Vector) -> impl Iterator<Item = (usize, Triangle)> + '_ {
        self.ends
            .iter()
            .zip(&self.turned)
            .map(move |(&end, [a, b, back])| {
                let at = |v: &[Real; 2]| origin + Vector::new(v[0], v[1]);
                // Counter-clockwise, as parry takes a triangle's edge normals to point outward.
                (end, Triangle::new(at(back), at(a), at(b)))
            })
    }
}

#[cfg(test)]
mod tests {
    use rapier2d::parry::query::PointQuery;

    use super::*;
    use crate::sensors::SensorConfig;

    /// Every beam, from its origin out to the reach, lies inside its own wedge's triangle, at
    /// any heading: what lets a beam leave out the neighbours outside it.
    #[test]
    fn every_beam_lies_inside_its_wedge_out_to_the_reach() {
        let mut checked = 0;
        for (beams, fov_deg, reach) in [(180, 360.0, 5.0), (64, 90.0, 0.5), (2048, 360.0, 30.0)] {
            let angles = SensorConfig::lidar(beams, fov_deg, reach).reading_angles_deg();
            let mut fan = Fan::new(&angles, reach).unwrap();
            assert_eq!(fan.beams(), beams);
            let origin = Vector::new(3.0, -2.0);
            for heading in [0.0, 0.4, 2.0, -3.1] {
                let (s, c) = Real::sin_cos(heading);
                fan.turn(s, c);
                let mut start = 0;
                for (end, triangle) in fan.wedges(origin) {
                    assert!(end > start, "an empty wedge");
                    for a in &angles[start..end] {
                        let (bs, bc) = (a.to_radians() + heading).sin_cos();
                        for r in [0.0, 0.01, reach / 2.0, reach] {
                            let p = origin + Vector::new(bc, bs) * r;
                            assert!(triangle.contains_local_point(p), "{a} at {r}");
                            checked += 1;
                        }
                    }
                    start = end;
                }
                assert_eq!(start, beams);
            }
        }
        assert_eq!(checked, (180 + 64 + 2048) * 4 * 4);
    }

    /// A fan needs two beams or more, evenly spread less than 90 degrees apart.
    #[test]
    fn a_fan_needs_two_beams_close_enough() {
        assert!(Fan::new(&[0.0], 5.0).is_none());
        assert!(Fan::new(&[0.0, 120.0], 5.0).is_none());
        assert!(Fan::new(&[0.0, -1.0], 5.0).is_none());
        assert!(Fan::new(&[-1.0, 1.0], 5.0).is_some());
    }
}
