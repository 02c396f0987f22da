//! The twelve material variants of MODEL.md §2–3 as scenes, and a deterministic perturbation,
//! shared by the tests that check every variant.

use abm_fenicsx::config::{Dynamics, Kinematics, Law, Scene, SolventCfg};

/// {neo-Hooke, Gent} × {plane stress, plane strain} × {elastic, Allen–Cahn, Cahn–Hilliard} on an
/// `n × n` mesh, hydrogels with the given mobility.
pub fn all_variants(n: usize, mobility: f64) -> Vec<Scene> {
    let mut out = Vec::new();
    for law in [Law::NeoHooke, Law::Gent] {
        for kin in [Kinematics::PlaneStress, Kinematics::PlaneStrain] {
            for dynamics in [
                None,
                Some(Dynamics::AllenCahn),
                Some(Dynamics::CahnHilliard),
            ] {
                let mut s = Scene::default();
                s.mesh.n = n;
                s.material.law = law;
                s.material.kinematics = kin;
                s.solvent = dynamics.map(|d| SolventCfg {
                    dynamics: d,
                    mobility,
                    ..SolventCfg::default()
                });
                out.push(s);
            }
        }
    }
    out
}

/// A deterministic pseudo-random number in (−1, 1) for index `k` (`salt` picks the sequence).
pub fn wiggle(k: usize, salt: f64) -> f64 {
    ((k as f64 * salt).sin() * 43758.5453).fract()
}

/// "law kinematics dynamics" of a scene, for failure messages.
pub fn label(s: &Scene) -> String {
    format!(
        "{:?} {:?} {:?}",
        s.material.law,
        s.material.kinematics,
        s.solvent.as_ref().map(|v| v.dynamics)
    )
}
