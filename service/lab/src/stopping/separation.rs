//! The protective separation distance of ISO/TS 15066 (clause 5.5.4):
//! `S_p = v_h (t_r + t_s) + v_r t_r + B + C + Z_d + Z_r`, each term named.

/// The terms of `S_p` and their sum, m (speeds m/s, times s).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Separation {
    /// Human speed `v_h`, m/s (the settings' `human_speed`).
    pub v_h: f64,
    /// Reaction time `t_r`, s (the settings' `reaction_time`).
    pub t_r: f64,
    /// Stop time `t_s`, s (the verified stop).
    pub t_s: f64,
    /// Robot speed `v_r` toward the human, m/s: the tool point's speed.
    pub v_r: f64,
    /// The human's travel `v_h (t_r + t_s)`, m.
    pub s_h: f64,
    /// The robot's travel in the reaction time `v_r t_r`, m.
    pub s_r: f64,
    /// The robot's stopping distance `B` (the tool point's travel over
    /// the stop), m.
    pub b: f64,
    /// Intrusion distance `C`, m: here the robot capsule's radius at the
    /// tool (the human's own extent is in their capsules).
    pub c: f64,
    /// Position uncertainty of the human `Z_d`, m: the settings'
    /// perception error `ξ`.
    pub z_d: f64,
    /// Position uncertainty of the robot `Z_r`, m.
    pub z_r: f64,
    /// The sum, m.
    pub s_p: f64,
}

/// `S_p` from its inputs.
#[allow(clippy::too_many_arguments)]
pub fn separation(
    v_h: f64,
    t_r: f64,
    t_s: f64,
    v_r: f64,
    b: f64,
    c: f64,
    z_d: f64,
    z_r: f64,
) -> Separation {
    let s_h = v_h * (t_r + t_s);
    let s_r = v_r * t_r;
    Separation {
        v_h,
        t_r,
        t_s,
        v_r,
        s_h,
        s_r,
        b,
        c,
        z_d,
        z_r,
        s_p: s_h + s_r + b + c + z_d + z_r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sum_of_its_terms() {
        // 1.6 m/s for 0.01 + 0.2 s, 1 m/s for 0.01 s, 0.1 m braking,
        // 0.05 + 0.1 + 0 m: 0.336 + 0.01 + 0.25 = 0.596 m.
        let s = separation(1.6, 0.01, 0.2, 1.0, 0.1, 0.05, 0.1, 0.0);
        assert!((s.s_p - 0.596).abs() < 1e-12, "{}", s.s_p);
        assert!((s.s_h - 0.336).abs() < 1e-12);
    }
}
