//! Where the base should be: the goal, and a handle to change it while the controller runs
//! (inside a [`DecoupledController`](signbot::control::DecoupledController), say).

use std::sync::{Arc, Mutex, MutexGuard};

use crate::report::TickReport;

/// Where the base's reference point (the axle midpoint) should be.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum PositionGoal {
    /// The reference's root position (`ControlInput::reference`), extrapolated over the
    /// horizon with the reference's root velocity. The default.
    #[default]
    Reference,
    /// A fixed point in the world, `[x, y]` \[m\].
    Fixed([f64; 2]),
}

/// Which way the base should face.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum HeadingGoal {
    /// The reference's root yaw, extrapolated with its yaw rate. The default.
    #[default]
    Reference,
    /// A fixed yaw in the world \[rad\].
    Fixed(f64),
    /// Toward a point in the world `[x, y]` \[m\] (the person W1 talks to), re-aimed every tick
    /// from where the base is.
    Toward([f64; 2]),
}

/// The base goal: a position and a heading.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BaseGoal {
    /// Where to be.
    pub position: PositionGoal,
    /// Which way to face.
    pub heading: HeadingGoal,
}

impl BaseGoal {
    /// Hold the reference's root pose (the default).
    pub fn reference() -> Self {
        Self::default()
    }

    /// A fixed pose in the world: `[x, y]` \[m\] and yaw \[rad\].
    pub fn pose(x: f64, y: f64, yaw: f64) -> Self {
        Self {
            position: PositionGoal::Fixed([x, y]),
            heading: HeadingGoal::Fixed(yaw),
        }
    }

    /// Whether every number in the goal is finite.
    pub fn is_finite(&self) -> bool {
        let p = match self.position {
            PositionGoal::Reference => true,
            PositionGoal::Fixed(p) => p.iter().all(|x| x.is_finite()),
        };
        let h = match self.heading {
            HeadingGoal::Reference => true,
            HeadingGoal::Fixed(y) => y.is_finite(),
            HeadingGoal::Toward(p) => p.iter().all(|x| x.is_finite()),
        };
        p && h
    }
}

#[derive(Debug, Default)]
pub(crate) struct Shared {
    pub(crate) goal: BaseGoal,
    pub(crate) report: TickReport,
}

/// A cloneable handle on a running [`WheeledMpc`](crate::WheeledMpc): set its goal and read its
/// last tick from anywhere (another thread, the application's conversation logic) while the
/// controller itself sits boxed inside a `DecoupledController`. A goal set here is taken up at
/// the controller's next tick.
#[derive(Debug, Clone)]
pub struct MpcHandle {
    pub(crate) shared: Arc<Mutex<Shared>>,
}

impl MpcHandle {
    pub(crate) fn lock(&self) -> MutexGuard<'_, Shared> {
        // A panic while holding the lock cannot leave `Shared` half-written in a harmful way
        // (plain values), so a poisoned lock is still used.
        self.shared.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The goal in force.
    pub fn goal(&self) -> BaseGoal {
        self.lock().goal
    }

    /// Replaces the goal. A goal with NaN or infinite values is refused (returns false) and the
    /// previous one stays.
    pub fn set_goal(&self, goal: BaseGoal) -> bool {
        if !goal.is_finite() {
            return false;
        }
        self.lock().goal = goal;
        true
    }

    /// Go to and hold a fixed pose `[x, y]` \[m\], yaw \[rad\].
    pub fn set_goal_pose(&self, x: f64, y: f64, yaw: f64) -> bool {
        self.set_goal(BaseGoal::pose(x, y, yaw))
    }

    /// Keep the position goal, face the yaw `yaw` \[rad\].
    pub fn face_heading(&self, yaw: f64) -> bool {
        let mut g = self.goal();
        g.heading = HeadingGoal::Fixed(yaw);
        self.set_goal(g)
    }

    /// Keep the position goal, face the point `[x, y]` \[m\] (e.g. the person signing).
    pub fn face_point(&self, point: [f64; 2]) -> bool {
        let mut g = self.goal();
        g.heading = HeadingGoal::Toward(point);
        self.set_goal(g)
    }

    /// Back to holding the reference's root pose.
    pub fn follow_reference(&self) {
        self.lock().goal = BaseGoal::reference();
    }

    /// What the controller did in its last tick.
    pub fn last_tick(&self) -> TickReport {
        self.lock().report.clone()
    }
}
