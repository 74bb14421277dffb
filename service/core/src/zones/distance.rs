//! Closest points of two segments (Ericson, Real-Time Collision Detection,
//! §5.1.9, as implemented by parry), and the closest human capsule to a
//! robot segment.

use crate::scalar::V3;
use parry3d_f64::math::Vector;
use parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations_nD;
use parry3d_f64::shape::{Segment, SegmentPointLocation};
use ssm_shm_types::Capsule;

#[inline]
fn to_parry(v: &V3<f64>) -> Vector {
    Vector::new(v.0[0], v.0[1], v.0[2])
}

#[inline]
fn point_at(a: &V3<f64>, b: &V3<f64>, loc: &SegmentPointLocation) -> V3<f64> {
    match loc {
        SegmentPointLocation::OnVertex(0) => *a,
        SegmentPointLocation::OnVertex(_) => *b,
        SegmentPointLocation::OnEdge(w) => a.scale(w[0]).add(&b.scale(w[1])),
    }
}

/// Distance between segments `[a1, b1]` and `[a2, b2]` and the closest
/// points on each.
#[inline]
pub fn segment_distance(
    a1: &V3<f64>,
    b1: &V3<f64>,
    a2: &V3<f64>,
    b2: &V3<f64>,
) -> (f64, V3<f64>, V3<f64>) {
    let s1 = Segment::new(to_parry(a1), to_parry(b1));
    let s2 = Segment::new(to_parry(a2), to_parry(b2));
    let (l1, l2) = closest_points_segment_segment_with_locations_nD((&s1.a, &s1.b), (&s2.a, &s2.b));
    let p1 = point_at(a1, b1, &l1);
    let p2 = point_at(a2, b2, &l2);
    (p2.sub(&p1).norm(), p1, p2)
}

/// The human capsule closest to a robot segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// Index of the human capsule.
    pub index: usize,
    /// Segment–segment distance, m.
    pub distance: f64,
    /// Unit vector from the robot's closest point to the human's (`δ`);
    /// zero if the segments touch.
    pub delta: V3<f64>,
    /// Radius of that human capsule.
    pub radius: f64,
    /// Smallest `d − r_h,j` over the human capsules (for clearances).
    pub gap: f64,
}

/// Closest of `human` (non-empty) to the segment `[a, b]`, ranking by the
/// surface gap `d − r_h`.
pub fn closest_human(a: &V3<f64>, b: &V3<f64>, human: &[Capsule]) -> Option<Closest> {
    let mut best: Option<Closest> = None;
    for (j, c) in human.iter().enumerate() {
        let (d, p1, p2) = segment_distance(a, b, &V3(c.a), &V3(c.b));
        let gap = d - c.radius;
        if best.is_none_or(|x| gap < x.gap) {
            let delta = if d > 1e-12 {
                p2.sub(&p1).scale(1.0 / d)
            } else {
                V3::zero()
            };
            best = Some(Closest {
                index: j,
                distance: d,
                delta,
                radius: c.radius,
                gap,
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Independent check: dense sampling of both segments.
    fn brute(a1: &V3<f64>, b1: &V3<f64>, a2: &V3<f64>, b2: &V3<f64>) -> f64 {
        let n = 400;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            let p = a1.add(&b1.sub(a1).scale(i as f64 / n as f64));
            for k in 0..=n {
                let q = a2.add(&b2.sub(a2).scale(k as f64 / n as f64));
                best = best.min(q.sub(&p).norm());
            }
        }
        best
    }

    #[test]
    fn matches_dense_sampling_on_random_segments() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut r = || {
            V3([
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ])
        };
        for _ in 0..30 {
            let (a1, b1, a2, b2) = (r(), r(), r(), r());
            let (d, p1, p2) = segment_distance(&a1, &b1, &a2, &b2);
            let reference = brute(&a1, &b1, &a2, &b2);
            // Sampling can only overestimate, by at most half a step.
            assert!(
                d <= reference + 1e-12 && reference - d < 0.01,
                "{d} vs {reference}"
            );
            assert!((p2.sub(&p1).norm() - d).abs() < 1e-12);
        }
    }

    #[test]
    fn parallel_and_crossing_cases() {
        let (d, _, _) = segment_distance(
            &V3([0.0, 0.0, 0.0]),
            &V3([1.0, 0.0, 0.0]),
            &V3([0.0, 0.5, 0.0]),
            &V3([1.0, 0.5, 0.0]),
        );
        assert!((d - 0.5).abs() < 1e-12);
        let (d, _, _) = segment_distance(
            &V3([-1.0, 0.0, 0.0]),
            &V3([1.0, 0.0, 0.0]),
            &V3([0.0, -1.0, 0.3]),
            &V3([0.0, 1.0, 0.3]),
        );
        assert!((d - 0.3).abs() < 1e-12);
    }

    #[test]
    fn closest_human_picks_the_smallest_gap_and_points_at_it() {
        let human = [
            Capsule {
                a: [2.0, 0.0, 0.0],
                b: [2.0, 0.0, 1.0],
                radius: 0.1,
            },
            Capsule {
                a: [0.0, 1.0, 0.0],
                b: [0.0, 1.0, 1.0],
                radius: 0.3,
            },
        ];
        let c = closest_human(&V3([0.0, 0.0, 0.5]), &V3([0.5, 0.0, 0.5]), &human).unwrap();
        assert_eq!(c.index, 1);
        assert!((c.gap - 0.7).abs() < 1e-12);
        assert!((c.delta.0[1] - 1.0).abs() < 1e-12);
        assert!(closest_human(&V3([0.0; 3]), &V3([1.0, 0.0, 0.0]), &[]).is_none());
    }
}
