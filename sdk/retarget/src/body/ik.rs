//! The IK refinement of the hand points (the [module docs](super), step 4).

use nalgebra::{DMatrix, DVector, Vector3};

use signbot_core::kinematics::{self, ReferenceFrame};
use signbot_core::spatial::skew;

use super::{
    link_world, BodyRetargetError, BodyRetargeter, FaceLandmark, IkOptions, SMPLX_TO_ROBOT,
};

impl BodyRetargeter<'_> {
    /// The IK refinement of the hand points (module docs, step 4).
    // Targets, weights, the solver loop and the report share the per-arm buffers built at the top.
    #[allow(clippy::too_many_lines)]
    pub(super) fn refine_arms(&mut self, ik: &IkOptions) -> Result<(), BodyRetargetError> {
        if self.arms.is_empty() {
            return Ok(());
        }
        let model = self.spec.model();
        let qo = model.q_offset();
        let vo = model.v_offset();
        let p = SMPLX_TO_ROBOT;
        let rho2 = ik.contact_radius * ik.contact_radius;
        let contact = |d: f64| (rho2 / (d * d + 0.01 * rho2)).powi(2);
        let face_robot = self
            .face
            .as_ref()
            .map(|f| link_world(model, &self.q, f.link).transform_point(&f.offset));
        let face_human = self.face.as_ref().map(|f| {
            let rest = self.skeleton.rest_positions();
            let landmark = match f.landmark {
                FaceLandmark::Chin => self.skeleton.rest_chin(),
                FaceLandmark::HeadCentre => self.skeleton.rest_head_centre(),
            };
            self.human[15].transform_point(&(p * (landmark - rest[15])))
        });
        let arms = self.arms.len();
        // Per arm: human hand point, hand offset in the world, absolute target, weights.
        let mut human_hand = [Vector3::zeros(); 2];
        let mut human_wrist = [Vector3::zeros(); 2];
        let mut hand_world = [Vector3::zeros(); 2];
        let mut anchors: [Vec<(Vector3<f64>, f64)>; 2] = [Vec::new(), Vec::new()];
        let mut hh_weight = [0.0; 2];
        for (a, arm) in self.arms.iter().enumerate() {
            let wrist = &self.human[arm.human_wrist];
            human_hand[a] = wrist.transform_point(&(p * arm.human_hand_offset));
            human_wrist[a] = wrist.translation;
            hand_world[a] = self.targets[arm.wrist_entry] * arm.hand_offset;
        }
        for (a, arm) in self.arms.iter().enumerate() {
            let h = human_hand[a];
            let h_sh = self.human[arm.human_shoulder].translation;
            let shoulder_frame = link_world(model, &self.q, arm.shoulder_link);
            let r_sh = shoulder_frame.transform_point(&arm.shoulder_offset);
            let correction = shoulder_frame.rotation
                * arm.reach_correction
                * shoulder_frame.rotation.transpose();
            // Arm-proportional: the wrist scaled about the shoulder, plus the robot's own hand.
            let t_sh = r_sh + correction * (human_wrist[a] - h_sh) * arm.k + hand_world[a];
            anchors[a].push((t_sh, 1.0));
            if let (Some(rf), Some(hf)) = (face_robot, face_human) {
                anchors[a].push((rf + (h - hf) * arm.k, contact((h - hf).norm())));
            }
            if arms == 2 {
                hh_weight[a] = contact((h - human_hand[1 - a]).norm());
            }
        }
        // Normalised weights: absolute part (weight, target) and hand–hand weight.
        let mut absolute = [(0.0, Vector3::zeros()); 2];
        // The posture prior acts with the shoulder anchor's share: fully away from contacts,
        // fading out as a contact anchor takes over.
        let mut prior = [0.0; 2];
        for a in 0..arms {
            let total: f64 = anchors[a].iter().map(|(_, w)| w).sum::<f64>() + hh_weight[a];
            prior[a] = anchors[a][0].1 / total;
            let wsum: f64 = anchors[a].iter().map(|(_, w)| w).sum();
            let target: Vector3<f64> =
                anchors[a].iter().map(|(t, w)| t * *w).sum::<Vector3<f64>>() / wsum;
            absolute[a] = (wsum / total, target);
            hh_weight[a] /= total;
        }
        let w_hh = hh_weight[0] + hh_weight[1];
        let k_hh = if arms == 2 {
            0.5 * (self.arms[0].k + self.arms[1].k)
        } else {
            1.0
        };
        let rel_target = if arms == 2 {
            (human_hand[0] - human_hand[1]) * k_hh
        } else {
            Vector3::zeros()
        };
        let sizes: Vec<usize> = self.arms.iter().map(|a| a.dofs.len()).collect();
        // The rotation-transfer solution, which the posture prior pulls towards.
        let start: Vec<f64> = self
            .arms
            .iter()
            .flat_map(|a| a.dofs.iter().map(|&d| self.q[qo + d]))
            .collect();
        let mu = ik.posture_weight * ik.posture_weight;
        let n: usize = sizes.iter().sum();
        let mut jac = [DMatrix::<f64>::zeros(3, 0), DMatrix::<f64>::zeros(3, 0)];
        let mut points = [Vector3::zeros(); 2];
        // Distances to the blended targets, for the report.
        let blended_error = |points: &[Vector3<f64>; 2], a: usize| -> f64 {
            let (wa, ta) = absolute[a];
            let mut t = ta * wa;
            if arms == 2 {
                let other = points[1 - a];
                let rel = if a == 0 { rel_target } else { -rel_target };
                t += (other + rel) * hh_weight[a];
            }
            (points[a] - t / (wa + hh_weight[a])).norm()
        };
        let mut before = [0.0; 2];
        for iteration in 0..=ik.iterations {
            for (a, arm) in self.arms.iter().enumerate() {
                kinematics::link_jacobian(
                    model,
                    &mut self.data,
                    &self.q,
                    arm.forearm_link,
                    ReferenceFrame::LocalWorldAligned,
                )?;
                let forearm = kinematics::link_pose(model, &self.data, arm.forearm_link);
                let lever = forearm.rotation * arm.wrist_offset;
                points[a] = forearm.translation + lever + hand_world[a];
                let lever_x = skew(&lever);
                let j = self.data.jacobian();
                let mut block = DMatrix::zeros(3, arm.dofs.len());
                for (c, &d) in arm.dofs.iter().enumerate() {
                    let col = j.column(vo + d);
                    let lin = Vector3::new(col[0], col[1], col[2]);
                    let ang = Vector3::new(col[3], col[4], col[5]);
                    // Velocity of the point `lever` away from the frame origin: v − lever × ω.
                    let v = lin - lever_x * ang;
                    block[(0, c)] = v.x;
                    block[(1, c)] = v.y;
                    block[(2, c)] = v.z;
                }
                jac[a] = block;
            }
            if iteration == 0 {
                for (a, b) in before.iter_mut().enumerate().take(arms) {
                    *b = blended_error(&points, a);
                }
            }
            if iteration == ik.iterations {
                break;
            }
            // Stacked, weighted residuals: each arm's absolute target, then the hand–hand
            // relation; (JᵀWJ + λ²I) Δ = JᵀW e.
            let rows = 3 * arms + if arms == 2 { 3 } else { 0 };
            let mut jw = DMatrix::<f64>::zeros(rows, n);
            let mut ew = DVector::<f64>::zeros(rows);
            let mut col = 0;
            for a in 0..arms {
                let (wa, ta) = absolute[a];
                let sw = wa.sqrt();
                let r = (ta - points[a]) * sw;
                for i in 0..3 {
                    ew[3 * a + i] = r[i];
                    for c in 0..sizes[a] {
                        jw[(3 * a + i, col + c)] = sw * jac[a][(i, c)];
                    }
                }
                col += sizes[a];
            }
            if arms == 2 {
                let sw = w_hh.sqrt();
                let r = (rel_target - (points[0] - points[1])) * sw;
                for i in 0..3 {
                    ew[6 + i] = r[i];
                    for c in 0..sizes[0] {
                        jw[(6 + i, c)] = sw * jac[0][(i, c)];
                    }
                    for c in 0..sizes[1] {
                        jw[(6 + i, sizes[0] + c)] = -sw * jac[1][(i, c)];
                    }
                }
            }
            let jt = jw.transpose();
            let h = &jt * &jw + DMatrix::<f64>::identity(n, n) * (ik.damping * ik.damping);
            let mut h = h;
            let mut g = &jt * &ew;
            let mut c = 0;
            for (a, arm) in self.arms.iter().enumerate() {
                for &d in &arm.dofs {
                    h[(c, c)] += mu * prior[a];
                    g[c] -= mu * prior[a] * (self.q[qo + d] - start[c]);
                    c += 1;
                }
            }
            let Some(chol) = h.cholesky() else {
                break;
            };
            let step = chol.solve(&g);
            let mut largest: f64 = 0.0;
            let mut offset = 0;
            for arm in &self.arms {
                for (c, &d) in arm.dofs.iter().enumerate() {
                    let old = self.q[qo + d];
                    let new = (old + step[offset + c]).clamp(arm.lower[c], arm.upper[c]);
                    largest = largest.max((new - old).abs());
                    self.q[qo + d] = new;
                }
                offset += arm.dofs.len();
            }
            if largest < ik.step_tolerance {
                break;
            }
        }
        // Keep the hands' world orientation: decompose the wrists again under the new forearms.
        let downstream: Vec<usize> = self
            .arms
            .iter()
            .flat_map(|a| a.downstream.iter().copied())
            .collect();
        for e in downstream {
            self.solve_entry(e, false)?;
        }
        // Final hand points for the report.
        for (a, arm) in self.arms.iter().enumerate() {
            let forearm = link_world(model, &self.q, arm.forearm_link);
            let driven = link_world(model, &self.q, self.entries[arm.wrist_entry].driven_link);
            points[a] =
                forearm.transform_point(&arm.wrist_offset) + driven.rotation * arm.hand_offset;
        }
        for (a, arm) in self.arms.iter().enumerate() {
            let after = blended_error(&points, a);
            let st = &mut self.stats.arms[arm.side.index()];
            st.sum_before += before[a];
            st.max_before = st.max_before.max(before[a]);
            st.sum_after += after;
            st.max_after = st.max_after.max(after);
            st.frames += 1;
        }
        Ok(())
    }
}
