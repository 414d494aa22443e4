//! Domain randomization and pushes (SignBot's ranges), drawn here and applied by the
//! backend through [`World::set_dynamics`](signbot_core::sim::World::set_dynamics) and
//! [`World::push`](signbot_core::sim::World::push), so every backend sees the same draws for a seed.

use rand::Rng;
use serde::{Deserialize, Serialize};

use signbot_control::ControlError;
use signbot_core::embodiment::{EmbodimentSpec, PolicyEntry};
use signbot_core::model::RobotModel;
use signbot_core::sim::DynamicsParams;

/// A closed interval [lo, hi] to draw uniformly from.
pub type Range = [f64; 2];

/// Mass added to one link, with a random centre-of-mass offset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddedMass {
    /// The link (SignBot: `torso_link`).
    pub link: String,
    /// Added mass \[kg\] (may be negative: the link is then made lighter by scaling it).
    pub mass: Range,
    /// Each axis of the offset is drawn from ±this \[m\].
    pub com_offset: f64,
}

/// What to randomize and how much: an embodiment's is its manifest's `[policy.randomization]`
/// table ([`Randomization::for_embodiment`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomization {
    /// Ground friction, drawn from `buckets` evenly spaced values in the range.
    pub friction: Option<(Range, usize)>,
    /// Mass added to a link.
    pub added_mass: Option<AddedMass>,
    /// Mass scale of each listed link (a link listed twice gets the product of two draws, as
    /// SignBot's list does for `right_shoulder_pitch_link`).
    pub link_mass_scale: Option<(Vec<String>, Range)>,
    /// Motor strength (kp and kd multipliers, drawn separately per DoF) — once per run.
    pub motor_strength: Option<Range>,
    /// PD gain scales (kp and kd, per DoF) — every episode.
    pub pd_gain_scale: Option<Range>,
    /// Gravity: every `interval` seconds each axis gets `± offset` [m/s²] added to nominal.
    pub gravity: Option<(f64, f64)>,
}

impl Randomization {
    /// The embodiment's randomization: its manifest's `[policy.randomization]` table, else
    /// [`generic`](Self::generic). A table that is not a randomization is an error naming the
    /// manifest and the table.
    pub fn for_embodiment(spec: &EmbodimentSpec) -> Result<Self, ControlError> {
        match spec
            .policy_entry(PolicyEntry::Randomization)
            .map_err(|e| ControlError::from_manifest("randomization", e))?
        {
            Some(r) => Ok(r),
            None => Ok(Self::generic()),
        }
    }

    /// SignBot's ranges of what names no link, for any robot: ground friction 0.6–2.0 in 64
    /// buckets, motor strength and PD gain scales 0.8–1.2, gravity ±0.1 m/s² per axis every
    /// 10 s. No mass changes: their links are the robot's own.
    pub fn generic() -> Self {
        Self {
            friction: Some(([0.6, 2.0], 64)),
            added_mass: None,
            link_mass_scale: None,
            motor_strength: Some([0.8, 1.2]),
            pd_gain_scale: Some([0.8, 1.2]),
            gravity: Some((10.0, 0.1)),
        }
    }

    /// Nothing randomized.
    pub fn none() -> Self {
        Self {
            friction: None,
            added_mass: None,
            link_mass_scale: None,
            motor_strength: None,
            pd_gain_scale: None,
            gravity: None,
        }
    }
}

/// Pushes: every `interval` seconds the base's horizontal velocity is set to a random value in
/// ±`max_speed` per axis (SignBot: every 8 s, ±0.3 m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pushes {
    /// Time between pushes \[s\].
    pub interval: f64,
    /// Largest horizontal speed per axis [m/s].
    pub max_speed: f64,
}

impl Pushes {
    /// SignBot's pushes.
    pub fn signbot() -> Self {
        Self {
            interval: 8.0,
            max_speed: 0.3,
        }
    }

    /// The world-frame velocity change that sets the base's horizontal velocity to a random
    /// value, given its current world velocity.
    pub fn draw(&self, current: [f64; 3], rng: &mut impl Rng) -> [f64; 3] {
        let vx = rng.random_range(-self.max_speed..=self.max_speed);
        let vy = rng.random_range(-self.max_speed..=self.max_speed);
        [vx - current[0], vy - current[1], 0.0]
    }
}

/// Draws dynamics parameters for a robot from a [`Randomization`].
#[derive(Debug, Clone)]
pub struct Randomizer {
    config: Randomization,
    dofs: Vec<usize>,
    dof: usize,
    nominal_friction: f64,
    nominal_gravity: [f64; 3],
    motor_strength: Vec<[f64; 2]>,
    link_masses: Vec<(String, f64)>,
}

fn draw(rng: &mut impl Rng, r: Range) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..=r[1])
    } else {
        r[0]
    }
}

impl Randomizer {
    /// A randomizer for `model`, scaling the gains of `dofs` (SignBot: the policy's DoFs). The
    /// motor strengths are drawn now, once. Unknown links and bad ranges are refused.
    pub fn new(
        config: Randomization,
        model: &RobotModel,
        dofs: &[usize],
        nominal_friction: f64,
        rng: &mut impl Rng,
    ) -> Result<Self, ControlError> {
        let invalid = |detail: String| ControlError::InvalidConfig {
            what: "randomization".into(),
            detail,
        };
        let check = |what: &str, r: Range| {
            if r.iter().all(|x| x.is_finite()) && r[0] <= r[1] {
                Ok(())
            } else {
                Err(invalid(format!(
                    "{what} range {r:?} is not a finite [lo, hi]"
                )))
            }
        };
        let mut link_masses = Vec::new();
        let mut known = |name: &str| -> Result<f64, ControlError> {
            let l = model
                .link_id(name)
                .ok_or_else(|| invalid(format!("the robot has no link '{name}'")))?;
            let m = model.links()[l].inertial.mass;
            link_masses.push((name.to_owned(), m));
            Ok(m)
        };
        if let Some((r, buckets)) = config.friction {
            check("friction", r)?;
            if buckets == 0 || r[0] < 0.0 {
                return Err(invalid(format!("friction {r:?} in {buckets} buckets")));
            }
        }
        if let Some(a) = &config.added_mass {
            check("added mass", a.mass)?;
            let m = known(&a.link)?;
            if m + a.mass[0] <= 0.0 {
                return Err(invalid(format!(
                    "removing {} kg from '{}' ({m} kg) leaves no mass",
                    -a.mass[0], a.link
                )));
            }
        }
        if let Some((links, r)) = &config.link_mass_scale {
            check("link mass scale", *r)?;
            if r[0] <= 0.0 {
                return Err(invalid(format!("link mass scale {r:?} must stay above 0")));
            }
            for l in links {
                known(l)?;
            }
        }
        for (what, r) in [
            ("motor strength", config.motor_strength),
            ("PD gain scale", config.pd_gain_scale),
        ] {
            if let Some(r) = r {
                check(what, r)?;
            }
        }
        if let Some((interval, offset)) = config.gravity {
            if !(interval > 0.0 && offset.is_finite() && offset >= 0.0) {
                return Err(invalid(format!("gravity every {interval} s by ±{offset}")));
            }
        }
        if let Some(&j) = dofs.iter().find(|&&j| j >= model.dof()) {
            return Err(invalid(format!("DoF {j} is out of range")));
        }
        let motor_strength = dofs
            .iter()
            .map(|_| match config.motor_strength {
                Some(r) => [draw(rng, r), draw(rng, r)],
                None => [1.0, 1.0],
            })
            .collect();
        Ok(Self {
            dofs: dofs.to_vec(),
            dof: model.dof(),
            nominal_friction,
            nominal_gravity: model.gravity().into(),
            motor_strength,
            link_masses,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Randomization {
        &self.config
    }

    /// Parameters for a new episode: friction, masses, gain scales (motor strength × a fresh PD
    /// gain scale), nominal gravity.
    pub fn episode(&self, rng: &mut impl Rng) -> DynamicsParams {
        let mut p = DynamicsParams::nominal(self.dof, self.nominal_friction, self.nominal_gravity);
        if let Some((r, buckets)) = self.config.friction {
            let k = rng.random_range(0..buckets);
            p.friction = if buckets == 1 {
                r[0]
            } else {
                r[0] + (r[1] - r[0]) * k as f64 / (buckets - 1) as f64
            };
        }
        for (i, &j) in self.dofs.iter().enumerate() {
            let s = self
                .config
                .pd_gain_scale
                .map(|r| [draw(rng, r), draw(rng, r)])
                .unwrap_or([1.0, 1.0]);
            p.gain_scale[j] = [
                self.motor_strength[i][0] * s[0],
                self.motor_strength[i][1] * s[1],
            ];
        }
        if let Some((links, r)) = &self.config.link_mass_scale {
            for l in links {
                let s = draw(rng, *r);
                match p.link_mass_scale.iter_mut().find(|(n, _)| n == l) {
                    Some((_, x)) => *x *= s,
                    None => p.link_mass_scale.push((l.clone(), s)),
                }
            }
        }
        if let Some(a) = &self.config.added_mass {
            let dm = draw(rng, a.mass);
            let offset = [(); 3].map(|_| draw(rng, [-a.com_offset, a.com_offset]));
            if dm >= 0.0 {
                p.added_mass.push((a.link.clone(), dm, offset));
            } else {
                // A world only adds point masses; a lighter link is a scaled one.
                let m = self
                    .link_masses
                    .iter()
                    .find(|(n, _)| *n == a.link)
                    .map_or(1.0, |x| x.1);
                let s = (m + dm) / m;
                match p.link_mass_scale.iter_mut().find(|(n, _)| *n == a.link) {
                    Some((_, x)) => *x *= s,
                    None => p.link_mass_scale.push((a.link.clone(), s)),
                }
            }
        }
        p
    }

    /// Seconds between gravity re-draws, if gravity is randomized.
    pub fn gravity_interval(&self) -> Option<f64> {
        self.config.gravity.map(|g| g.0)
    }

    /// A perturbed gravity: each axis of the nominal gets ± the configured offset.
    pub fn gravity(&self, rng: &mut impl Rng) -> [f64; 3] {
        let off = self.config.gravity.map_or(0.0, |g| g.1);
        self.nominal_gravity.map(|g| g + draw(rng, [-off, off]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use signbot_core::embodiment::EmbodimentSpec;

    fn h1() -> EmbodimentSpec {
        signbot_testing::repository_embodiment("h1", "h1.toml")
    }

    /// SignBot's randomization of H1, from the H1 manifest.
    fn signbot_h1() -> Randomization {
        Randomization::for_embodiment(&h1()).unwrap()
    }

    #[test]
    fn the_h1_manifest_holds_the_randomization_the_sdk_coded() {
        // `Randomization::signbot_h1()` before the ranges became data.
        let links = [
            "pelvis",
            "left_hip_yaw_link",
            "left_hip_roll_link",
            "left_hip_pitch_link",
            "right_hip_yaw_link",
            "right_hip_roll_link",
            "right_hip_pitch_link",
            "torso_link",
            "left_shoulder_pitch_link",
            "left_shoulder_roll_link",
            "left_shoulder_yaw_link",
            "left_elbow_link",
            "left_hand_link",
            "right_shoulder_pitch_link",
            "right_shoulder_pitch_link",
            "right_shoulder_roll_link",
            "right_shoulder_yaw_link",
            "right_elbow_link",
            "right_hand_link",
        ];
        let as_coded = Randomization {
            friction: Some(([0.6, 2.0], 64)),
            added_mass: Some(AddedMass {
                link: "torso_link".into(),
                mass: [-1.0, 5.0],
                com_offset: 0.07,
            }),
            link_mass_scale: Some((links.iter().map(|s| s.to_string()).collect(), [0.75, 1.25])),
            motor_strength: Some([0.8, 1.2]),
            pd_gain_scale: Some([0.8, 1.2]),
            gravity: Some((10.0, 0.1)),
        };
        assert_eq!(signbot_h1(), as_coded);
        // The generic one is it without the link masses (what `signbot run --randomize` gave
        // robots other than H1).
        let mut without_masses = as_coded;
        without_masses.added_mass = None;
        without_masses.link_mass_scale = None;
        assert_eq!(Randomization::generic(), without_masses);
    }

    #[test]
    fn a_misspelt_randomization_key_is_an_error_naming_the_manifest() {
        let spec = h1();
        let path = spec.manifest_path().to_owned();
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("pd_gain_scale = [", "pd_gains_scale = [");
        let spec = EmbodimentSpec::from_sources(&text, &path, spec.urdf()).unwrap();
        let err = Randomization::for_embodiment(&spec)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("h1.toml")
                && err.contains("[policy.randomization]")
                && err.contains("pd_gains_scale"),
            "{err}"
        );
    }

    #[test]
    fn signbot_draws_stay_in_their_ranges_and_are_seeded() {
        let spec = h1();
        let dofs: Vec<usize> = (0..11).collect();
        let mut rng = rand::rngs::SmallRng::seed_from_u64(123);
        let r = Randomizer::new(signbot_h1(), spec.model(), &dofs, 1.0, &mut rng).unwrap();
        for _ in 0..200 {
            let p = r.episode(&mut rng);
            p.validate(55).unwrap();
            assert!((0.6..=2.0).contains(&p.friction));
            for (j, s) in p.gain_scale.iter().enumerate() {
                if j < 11 {
                    assert!(
                        s.iter().all(|x| (0.64 - 1e-12..=1.44 + 1e-12).contains(x)),
                        "{s:?}"
                    );
                } else {
                    assert_eq!(*s, [1.0, 1.0]);
                }
            }
            let rsp = p
                .link_mass_scale
                .iter()
                .find(|(n, _)| n == "right_shoulder_pitch_link")
                .unwrap()
                .1;
            assert!((0.75f64.powi(2) - 1e-12..=1.25f64.powi(2) + 1e-12).contains(&rsp));
            let torso = &p
                .link_mass_scale
                .iter()
                .find(|(n, _)| n == "torso_link")
                .unwrap()
                .1;
            assert!(*torso > 0.0);
            for (_, m, off) in &p.added_mass {
                assert!((0.0..=5.0).contains(m) && off.iter().all(|x| x.abs() <= 0.07));
            }
            let g = r.gravity(&mut rng);
            assert!((g[2] + 9.81).abs() <= 0.1 + 1e-9 && g[0].abs() <= 0.1);
        }
        let mut a = rand::rngs::SmallRng::seed_from_u64(5);
        let mut b = rand::rngs::SmallRng::seed_from_u64(5);
        let ra = Randomizer::new(signbot_h1(), spec.model(), &dofs, 1.0, &mut a).unwrap();
        let rb = Randomizer::new(signbot_h1(), spec.model(), &dofs, 1.0, &mut b).unwrap();
        assert_eq!(ra.episode(&mut a), rb.episode(&mut b));
    }

    #[test]
    fn unknown_links_and_bad_ranges_are_refused() {
        let spec = h1();
        let mut rng = rand::rngs::SmallRng::seed_from_u64(1);
        let mut c = signbot_h1();
        c.added_mass.as_mut().unwrap().link = "no_link".into();
        let e = Randomizer::new(c, spec.model(), &[], 1.0, &mut rng)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no_link"), "{e}");
        let mut c = Randomization::none();
        c.pd_gain_scale = Some([1.2, 0.8]);
        assert!(Randomizer::new(c, spec.model(), &[], 1.0, &mut rng).is_err());
    }

    #[test]
    fn a_push_sets_the_horizontal_velocity_within_the_limit() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(3);
        for _ in 0..100 {
            let current = [0.5, -0.2, 0.1];
            let d = Pushes::signbot().draw(current, &mut rng);
            let v = [current[0] + d[0], current[1] + d[1]];
            assert!(v.iter().all(|x| x.abs() <= 0.3) && d[2] == 0.0);
        }
    }
}
