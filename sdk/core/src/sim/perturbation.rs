//! Perturbations and dynamics parameters a world applies (the values; drawing them from the
//! paper's ranges is the randomizer's job, so backends stay deterministic and simple).

/// Dynamics parameters of a world, applied by [`World::set_dynamics`](super::World::set_dynamics).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DynamicsParams {
    /// Ground friction coefficient.
    pub friction: f64,
    /// Gravity [m/s²] (the nominal plus any offset).
    pub gravity: [f64; 3],
    /// Multipliers (s_p, s_d) of kp and kd per DoF: motor strength × PD-gain scale.
    pub gain_scale: Vec<[f64; 2]>,
    /// Mass added to a link \[kg\] with its centre of mass offset \[m\] (link name, mass, offset).
    pub added_mass: Vec<(String, f64, [f64; 3])>,
    /// Mass (and inertia) multipliers of links (link name, scale).
    pub link_mass_scale: Vec<(String, f64)>,
}

impl DynamicsParams {
    /// Applies the link mass scales to `link_inertias` (one per model link, in whatever frame the
    /// backend keeps them: a scale multiplies mass and rotational inertia alike) and returns the
    /// added point masses as (link, mass, offset in the link frame), all checked against the
    /// model. Backends then place the points in their own body frames.
    pub fn apply_mass_changes(
        &self,
        model: &crate::model::RobotModel,
        link_inertias: &mut [crate::spatial::Inertia],
    ) -> Result<Vec<(usize, f64, nalgebra::Vector3<f64>)>, super::SimError> {
        let invalid = |what: &str, detail: String| super::SimError::InvalidInput {
            what: what.into(),
            detail,
        };
        for (name, scale) in &self.link_mass_scale {
            let l = model.link_id(name).ok_or_else(|| {
                invalid("link mass scale", format!("the model has no link '{name}'"))
            })?;
            if !(scale.is_finite() && *scale > 0.0) {
                return Err(invalid(
                    "link mass scale",
                    format!("scale of '{name}' is {scale}; expected a finite value > 0"),
                ));
            }
            link_inertias[l].mass *= scale;
            link_inertias[l].rotational *= *scale;
        }
        let mut added = Vec::with_capacity(self.added_mass.len());
        for (name, mass, offset) in &self.added_mass {
            let l = model
                .link_id(name)
                .ok_or_else(|| invalid("added mass", format!("the model has no link '{name}'")))?;
            if !(mass.is_finite() && offset.iter().all(|x| x.is_finite())) {
                return Err(invalid(
                    "added mass",
                    format!("mass {mass} kg at {offset:?} on '{name}' is not finite"),
                ));
            }
            if *mass < 0.0 {
                return Err(invalid(
                    "added mass",
                    format!("mass {mass} kg on '{name}' is negative (scale the link instead)"),
                ));
            }
            added.push((l, *mass, nalgebra::Vector3::from(*offset)));
        }
        Ok(added)
    }

    /// The inertias of a backend's rigid bodies under these parameters (the link mass scales
    /// and added point masses of [`Self::apply_mass_changes`]), each in its body's frame. Link
    /// `l` is rigidly part of body `link_bodies[l].0`, at pose `link_bodies[l].1` in that body's
    /// frame: e.g. the model's bodies and each link's `placement`, or the parts a backend cuts
    /// them into. A body no link belongs to is massless.
    ///
    /// # Panics
    /// If `link_bodies` does not have one entry per model link, or names a body `>= bodies`.
    pub fn body_inertias(
        &self,
        model: &crate::model::RobotModel,
        link_bodies: &[(usize, crate::spatial::Se3)],
        bodies: usize,
    ) -> Result<Vec<crate::spatial::Inertia>, super::SimError> {
        use crate::spatial::Inertia;
        assert_eq!(link_bodies.len(), model.links().len(), "one body per link");
        let mut links: Vec<Inertia> = model
            .links()
            .iter()
            .zip(link_bodies)
            .map(|(link, (_, placement))| placement.act_inertia(&link.inertial.in_link_frame()))
            .collect();
        let added = self.apply_mass_changes(model, &mut links)?;
        let mut out = vec![Inertia::zero(); bodies];
        for ((b, _), inertia) in link_bodies.iter().zip(&links) {
            out[*b] = out[*b].combine(inertia);
        }
        for (l, mass, offset) in added {
            let (b, placement) = &link_bodies[l];
            let point = Inertia::new(
                mass,
                placement.transform_point(&offset),
                nalgebra::Matrix3::zeros(),
            );
            out[*b] = out[*b].combine(&point);
        }
        Ok(out)
    }

    /// Checks the values a world can apply without looking at its model: gravity finite, one
    /// finite, non-negative pair of gain scales per DoF, friction finite and non-negative.
    pub fn validate(&self, dof: usize) -> Result<(), super::SimError> {
        super::check_input("gravity", &self.gravity, 3)?;
        let invalid = |what: &str, detail: String| super::SimError::InvalidInput {
            what: what.into(),
            detail,
        };
        if self.gain_scale.len() != dof {
            return Err(invalid(
                "gain scales",
                format!("{} for {dof} DoFs", self.gain_scale.len()),
            ));
        }
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        if let Some(i) = self.gain_scale.iter().position(|s| !(ok(s[0]) && ok(s[1]))) {
            return Err(invalid(
                "gain scales",
                format!(
                    "scale {i} is {:?}; expected finite values >= 0",
                    self.gain_scale[i]
                ),
            ));
        }
        if !ok(self.friction) {
            return Err(invalid(
                "friction",
                format!("{}; expected a finite value >= 0", self.friction),
            ));
        }
        Ok(())
    }

    /// The nominal parameters of a world with `dof` DoFs: no change at all.
    pub fn nominal(dof: usize, friction: f64, gravity: [f64; 3]) -> Self {
        Self {
            friction,
            gravity,
            gain_scale: vec![[1.0, 1.0]; dof],
            added_mass: Vec::new(),
            link_mass_scale: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{BaseJoint, RobotModel};

    /// A 1 kg base with a 1 kg tip fixed 1 m ahead: one body of two links.
    const STICK: &str = r#"<robot name="stick">
      <link name="base"><inertial><mass value="1"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="weld" type="fixed"><parent link="base"/><child link="tip"/>
        <origin xyz="1 0 0"/></joint>
      <link name="tip"><inertial><mass value="1"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
    </robot>"#;

    #[test]
    fn body_inertias_merge_links_with_their_changes() {
        let model = RobotModel::from_urdf_str(STICK, BaseJoint::Floating).unwrap();
        let bodies: Vec<_> = model
            .links()
            .iter()
            .map(|l| (l.body, l.placement))
            .collect();
        let mut params = DynamicsParams::nominal(0, 1.0, [0.0, 0.0, -9.81]);
        let nominal = params.body_inertias(&model, &bodies, 1).unwrap();
        assert_eq!(nominal[0].mass, 2.0);
        assert!((nominal[0].com - nalgebra::Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-15);
        params.link_mass_scale = vec![("tip".into(), 2.0)];
        params.added_mass = vec![("base".into(), 1.0, [0.0, 0.0, 1.0])];
        let changed = params.body_inertias(&model, &bodies, 1).unwrap();
        assert_eq!(changed[0].mass, 4.0);
        assert!((changed[0].com - nalgebra::Vector3::new(0.5, 0.0, 0.25)).norm() < 1e-15);
        params.added_mass = vec![("nose".into(), 1.0, [0.0; 3])];
        assert!(params.body_inertias(&model, &bodies, 1).is_err());
    }
}
