//! Static buoyancy of submerged stinger parts (thesis 7.3.5; model.md, "What the linear
//! model leaves out").
//!
//! Each part that displaces water is described by its reference geometry in the ship frame
//! (origin at the ship's CoG, x forward, z up): a rod with a displaced volume per metre of
//! its length, or a point with a displaced volume. The still water surface is the line
//! `z = water_level` of the ship frame (so it moves with the ship: ship motions do not
//! change the submergence in this static model). The submerged piece of a rod is the part
//! of its centre line with `z < water_level` (a straight line, so one interval); a point is
//! submerged when `z < water_level`. Each submerged piece carries the upward force
//! `rho g V` at its centroid (the centroid of the submerged piece of the centre line).
//!
//! The generalised force follows by virtual work with model.md's kinematics: a
//! stinger-fixed point with `r = Q - A` moves by `dz = -phi r_x`, so an upward force F at Q
//! gives `f_phi = -F r_x` (gravity, a downward force m g, gives `+m g r_x`; see
//! `generator/src/energy.rs`). Buoyancy has no component on the sheave DOFs.
//!
//! What is left out (each a small effect for a stinger hanging from its hinge, and none in
//! the thesis either): the change of the submerged volume with the stinger's rotation (a
//! water-plane stiffness), the rotation of the buoyant force's arm (the buoyant
//! counterpart of gravity's pendulum term `-m g r_z` in K), and every hydrodynamic effect
//! (added mass, drag, waves). The force is evaluated at the reference geometry and enters
//! the static forcing `f_g` of `M qdd + D qd + K q = f_g + B u` next to gravity.

use nalgebra::DVector;

/// What values a water level may take for a stinger hinged at `hinge_z` [m]: finite and
/// strictly below the hinge. A water level at or above the hinge A would put the ship's
/// deck (where the hinge sits) under water, which no operating condition of this model
/// describes.
pub fn water_level_violation(water_level: f64, hinge_z: f64) -> Option<&'static str> {
    if !water_level.is_finite() {
        Some("must be finite")
    } else if water_level >= hinge_z {
        Some("must lie below the stinger's hinge A (a water level at or above it puts the ship's deck under water)")
    } else {
        None
    }
}

/// The displacing geometry of one stinger part, reference configuration, ship frame [m].
#[derive(Debug, Clone, PartialEq)]
pub enum BuoyantShape {
    /// A straight member from `from` to `to` displacing `volume_per_m` [m^3] per metre of
    /// its length.
    Rod {
        from: [f64; 2],
        to: [f64; 2],
        volume_per_m: f64,
    },
    /// A displaced volume `volume` [m^3] centred at `at`.
    Point { at: [f64; 2], volume: f64 },
}

/// A stinger part that displaces water (a part of the reeving file's `[[stinger.parts]]`
/// with `displaced_volume_per_m` or `displaced_volume`).
#[derive(Debug, Clone, PartialEq)]
pub struct BuoyantPart {
    /// The part's name in the reeving file.
    pub name: String,
    pub shape: BuoyantShape,
}

/// The submerged piece of a part below `water_level`: its volume [m^3] and centroid [m]
/// (ship frame). `None` when nothing of the part is below the water level.
pub fn submerged(part: &BuoyantPart, water_level: f64) -> Option<(f64, [f64; 2])> {
    match part.shape {
        BuoyantShape::Point { at, volume } => (at[1] < water_level && volume > 0.0).then_some((volume, at)),
        BuoyantShape::Rod { from, to, volume_per_m } => {
            if volume_per_m <= 0.0 {
                return None;
            }
            let (z0, z1) = (from[1], to[1]);
            // Parameter interval [ta, tb] of P(t) = from + t (to - from) with z(t) < level.
            let (ta, tb) = if z0 < water_level && z1 < water_level {
                (0.0, 1.0)
            } else if z0 >= water_level && z1 >= water_level {
                return None;
            } else {
                // Exactly one end is below: the crossing lies strictly inside the rod.
                let tc = (water_level - z0) / (z1 - z0);
                if z0 < water_level {
                    (0.0, tc)
                } else {
                    (tc, 1.0)
                }
            };
            let length = (to[0] - from[0]).hypot(to[1] - from[1]);
            let volume = volume_per_m * length * (tb - ta);
            if volume <= 0.0 {
                return None;
            }
            let tm = 0.5 * (ta + tb);
            let centroid = [from[0] + tm * (to[0] - from[0]), from[1] + tm * (to[1] - from[1])];
            Some((volume, centroid))
        }
    }
}

/// What the static buoyancy of a model amounts to, for reports: the still water it was
/// evaluated with and what of the stinger is below it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BuoyancySummary {
    /// Water level [m], z in the ship frame, and density [kg/m^3].
    #[serde(rename = "water_level_m")]
    pub water_level: f64,
    #[serde(rename = "water_density_kg_m3")]
    pub water_density: f64,
    /// The parts below the water level (by name) and their submerged volume [m^3] in all.
    pub submerged_parts: Vec<String>,
    #[serde(rename = "submerged_volume_m3")]
    pub submerged_volume: f64,
    /// The upward force `rho g V` [N] and its generalised force on phi [N m]
    /// ([`static_buoyancy_force`]: on a part aft of the hinge A, where gravity's is
    /// negative, buoyancy's is positive).
    #[serde(rename = "force_n")]
    pub force: f64,
    #[serde(rename = "moment_nm")]
    pub moment: f64,
}

/// [`BuoyancySummary`] of these parts and this water; `None` when no part displaces water
/// (the reeving file gives no displaced volume: buoyancy is not modelled at all).
pub fn summary(hinge: [f64; 2], parts: &[BuoyantPart], water_level: f64, water_density: f64, g: f64) -> Option<BuoyancySummary> {
    if parts.is_empty() {
        return None;
    }
    let below: Vec<(&str, f64)> = parts.iter().filter_map(|p| submerged(p, water_level).map(|(v, _)| (p.name.as_str(), v))).collect();
    let volume = below.iter().map(|(_, v)| v).sum::<f64>();
    Some(BuoyancySummary {
        water_level,
        water_density,
        submerged_parts: below.iter().map(|(n, _)| n.to_string()).collect(),
        submerged_volume: volume,
        force: water_density * g * volume,
        moment: static_buoyancy_force(hinge, parts, water_level, water_density, g, 1)[0],
    })
}

impl BuoyancySummary {
    /// One sentence for notes: the water, and what is submerged or that nothing is.
    pub fn describe(&self) -> String {
        let water = format!("water level z = {} m (ship frame), density {} kg/m^3", self.water_level, self.water_density);
        if self.submerged_parts.is_empty() {
            format!("Static buoyancy: {water}; every displacing part of the stinger is above it, so it adds nothing.")
        } else {
            format!(
                "Static buoyancy: {water}; submerged: {} ({:.4} m^3), an upward {:.2} kN, {:.2} kN m on the stinger's rotation about its hinge (in the static forcing).",
                self.submerged_parts.join(", "),
                self.submerged_volume,
                self.force / 1e3,
                self.moment / 1e3
            )
        }
    }
}

/// The static buoyancy forcing [N m] on the `n_dof` generalised coordinates (model.md
/// order: phi, then the sheaves) of a stinger hinged at `hinge`, for the still water
/// surface at `z = water_level` [m, ship frame], water density `water_density` [kg/m^3]
/// and gravity `g` [m/s^2]: `f_phi = -sum rho g V_i (c_i - A)_x` over the submerged pieces
/// (centroids `c_i`), zero on every sheave DOF. Exactly zero when no part is below the
/// water level.
pub fn static_buoyancy_force(
    hinge: [f64; 2],
    parts: &[BuoyantPart],
    water_level: f64,
    water_density: f64,
    g: f64,
    n_dof: usize,
) -> DVector<f64> {
    let mut f = DVector::zeros(n_dof);
    if n_dof == 0 {
        return f;
    }
    for part in parts {
        if let Some((volume, c)) = submerged(part, water_level) {
            f[0] -= water_density * g * volume * (c[0] - hinge[0]);
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rod(from: [f64; 2], to: [f64; 2], v: f64) -> BuoyantPart {
        BuoyantPart { name: "rod".into(), shape: BuoyantShape::Rod { from, to, volume_per_m: v } }
    }

    #[test]
    fn a_rod_is_clipped_at_the_water_level_from_either_end() {
        // A 3-4-5 rod from z = 4 down to z = -4 (length 10): level 0 leaves the lower half.
        let down = rod([0.0, 4.0], [-6.0, -4.0], 0.5);
        let (v, c) = submerged(&down, 0.0).unwrap();
        assert!((v - 2.5).abs() < 1e-12, "{v}");
        assert!((c[0] + 4.5).abs() < 1e-12 && (c[1] + 2.0).abs() < 1e-12, "{c:?}");
        // The same rod given the other way round.
        let up = rod([-6.0, -4.0], [0.0, 4.0], 0.5);
        let (v2, c2) = submerged(&up, 0.0).unwrap();
        assert!((v2 - 2.5).abs() < 1e-12 && (c2[0] + 4.5).abs() < 1e-12 && (c2[1] + 2.0).abs() < 1e-12);
        // Wholly below, wholly above.
        let (v3, c3) = submerged(&down, 5.0).unwrap();
        assert!((v3 - 5.0).abs() < 1e-12 && (c3[0] + 3.0).abs() < 1e-12 && c3[1].abs() < 1e-12);
        assert!(submerged(&down, -4.0).is_none());
        assert!(submerged(&down, -10.0).is_none());
    }

    #[test]
    fn an_upward_force_aft_of_the_hinge_gives_a_positive_moment_on_phi() {
        // A point 10 m aft of the hinge (r_x = -10) displacing 2 m^3: f_phi = +rho g 2 10.
        let p = BuoyantPart { name: "float".into(), shape: BuoyantShape::Point { at: [-20.0, -3.0], volume: 2.0 } };
        let f = static_buoyancy_force([-10.0, 5.0], &[p.clone()], 0.0, 1000.0, 10.0, 3);
        assert_eq!(f.as_slice(), &[2.0e5, 0.0, 0.0]);
        let dry = static_buoyancy_force([-10.0, 5.0], &[p], -3.0, 1000.0, 10.0, 3);
        assert_eq!(dry.as_slice(), &[0.0, 0.0, 0.0]);
    }

    #[test]
    fn water_levels_at_or_above_the_hinge_are_refused() {
        assert!(water_level_violation(-1.0, 5.0).is_none());
        assert!(water_level_violation(5.0, 5.0).is_some());
        assert!(water_level_violation(6.0, 5.0).is_some());
        assert!(water_level_violation(f64::NAN, 5.0).is_some());
    }
}
