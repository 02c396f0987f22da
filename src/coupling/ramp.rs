//! The strain ramp of MODEL.md §6 step 5: ε(t) = ε_max · min(t, t_ramp)/t_ramp at t_k = k·τ
//! (not accumulated), and the predictor u_y += ε_max τ / t_ramp · y after each step that started
//! before t_ramp.

use crate::config::Scene;

/// The strain ramp of MODEL.md §6 step 5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    pub strain_max: f64,
    pub ramp_time: f64,
    pub dt: f64,
}

impl Ramp {
    pub fn of(scene: &Scene) -> Self {
        Ramp {
            strain_max: scene.stretch.strain_max,
            ramp_time: scene.stretch.ramp_time,
            dt: scene.run.dt,
        }
    }

    /// t_k = k·τ.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    /// ε(t) = ε_max · min(t, t_ramp)/t_ramp (ε_max at once for t_ramp ≤ 0).
    pub fn strain(&self, t: f64) -> f64 {
        if self.ramp_time <= 0.0 {
            return self.strain_max;
        }
        self.strain_max * t.min(self.ramp_time) / self.ramp_time
    }

    /// What the step at t_k starts from: the top value q_k was solved at (ε(t_{k−1}); 0 for the
    /// reference state at k = 0) and the predictor slope already added to it.
    pub fn start_of(&self, k: usize) -> (f64, f64) {
        match k.checked_sub(1) {
            None => (0.0, 0.0),
            Some(j) => (
                self.strain(self.time(j)),
                self.predictor_after(j).unwrap_or(0.0),
            ),
        }
    }

    /// The predictor slope to add after the step that started at t_k, if any.
    pub fn predictor_after(&self, k: usize) -> Option<f64> {
        (self.strain_max != 0.0 && self.ramp_time > 0.0 && self.time(k) < self.ramp_time)
            .then(|| self.strain_max * self.dt / self.ramp_time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_matches_published_stretch_rows() {
        // stretch_*/stress_strain.csv: dt = 0.01, step 1 strain 0, step 2 strain 0.01.
        let r = Ramp {
            strain_max: 1.0,
            ramp_time: 1.0,
            dt: 0.01,
        };
        assert_eq!(r.strain(r.time(0)), 0.0);
        assert!((r.strain(r.time(1)) - 0.01).abs() < 1e-15);
        assert_eq!(r.strain(r.time(150)), 1.0);
        assert_eq!(r.predictor_after(99), Some(0.01));
        assert_eq!(r.predictor_after(100), None);
        // step 3 (k = 2) starts from q_2, solved at ε(t_1) = 0.01 with the predictor 0.01 added
        assert_eq!(r.start_of(0), (0.0, 0.0));
        let (top, slope) = r.start_of(2);
        assert!((top - 0.01).abs() < 1e-15 && (slope - 0.01).abs() < 1e-15);
        assert_eq!(r.start_of(150).1, 0.0);
        let flat = Ramp {
            strain_max: 0.0,
            ramp_time: 1.0,
            dt: 0.01,
        };
        assert_eq!(flat.predictor_after(0), None);
    }
}
