//! The stop time must not fall as speed, extension or payload rises
//! (within the search's resolution); where it does, say why.

use super::table::Row;
use ssm_core::config::CheckSettings;

/// A row whose stop is shorter than its neighbour's one level lower.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MonotoneBreak {
    /// Joint (0-based).
    pub joint: usize,
    /// `"speed"`, `"extension"` or `"payload"`.
    pub axis: &'static str,
    /// Levels (speed, extension, payload) of the lower row and the higher.
    pub from: [f64; 3],
    /// The higher row's levels.
    pub to: [f64; 3],
    /// Stop times, s.
    pub t_from: f64,
    /// s.
    pub t_to: f64,
    /// Why, in words.
    pub why: &'static str,
}

/// How far a stop time may fall between neighbouring rows and still count
/// as not falling, s: the search's own resolution, and for the brake its
/// back-off schedule (a stop within 1/0.9 of its closed form).
pub fn tolerance(settings: &CheckSettings, t: f64) -> f64 {
    settings.search.resolution.max(0.11 * t)
}

/// Every break of monotonicity between rows that differ in one level by
/// one step (verified rows only).
pub fn monotone_breaks(rows: &[Row], settings: &CheckSettings) -> Vec<MonotoneBreak> {
    let mut out = Vec::new();
    for a in rows.iter().filter(|r| r.verified()) {
        for b in rows.iter().filter(|r| r.verified() && r.joint == a.joint) {
            let diff: Vec<usize> = (0..3).filter(|&k| a.levels[k] != b.levels[k]).collect();
            let [k] = diff[..] else { continue };
            let step = b.levels[k] - a.levels[k];
            if !(step > 0.0 && step < 0.34) {
                continue;
            }
            let (ta, tb) = (a.stop.outcome.t_s, b.stop.outcome.t_s);
            if tb < ta - tolerance(settings, ta) {
                out.push(MonotoneBreak {
                    joint: a.joint,
                    axis: ["speed", "extension", "payload"][k],
                    from: a.levels,
                    to: b.levels,
                    t_from: ta,
                    t_to: tb,
                    why: match k {
                        0 => "the faster stop reached a less tight bound (another limit binds, or the brake's back-off took another step)",
                        1 => "another pose: the other joints differ between the extension levels, and the lighter-loaded pose stops sooner",
                        _ => "the larger payload bound let the brake's capacity step choose another deceleration",
                    },
                });
            }
        }
    }
    out
}
