//! The interface every controller implements, and the values that cross it.
//!
//! Each control cycle the caller hands a controller the swarm's *measured* poses (what a
//! real toio reports: body centre and heading) and the goal(s); the controller returns, per
//! robot, a holonomic velocity command for the robot's effective centre together with the
//! wheel speeds of the shared effective-centre model ([`crate::kinematics::DiffDrive`]).
//!
//! Controllers never see obstacles. The one exception is the optional contact signal of
//! [`Observation::contacts`], which models a contact sensor: only contact-aware baselines
//! (Bound) read it.

use crate::error::CoreError;
use crate::kinematics::{DiffDrive, WheelSpeeds};
use crate::math::{Real, Vector, is_finite};

/// What a robot reports each cycle: its body (axle) centre and heading.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RobotObservation {
    /// Measured body centre, m, in the field frame.
    pub position: Vector,
    /// Measured heading, rad, counter-clockwise from +x.
    pub heading: Real,
}

impl RobotObservation {
    /// A new observation.
    pub const fn new(position: Vector, heading: Real) -> Self {
        RobotObservation { position, heading }
    }
}

/// Where the robots should go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Targets<'a> {
    /// One goal point `q_ref` for the whole swarm (the paper's experiments), m.
    Single(Vector),
    /// One goal per robot (pattern formation), m. Must have one entry per robot.
    PerRobot(&'a [Vector]),
}

impl Targets<'_> {
    /// The goal of robot `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Vector {
        match self {
            Targets::Single(g) => *g,
            Targets::PerRobot(g) => g[i],
        }
    }
}

/// The area the robots can be localised in, m: the extent of a toio mat, the simulator's field.
///
/// It is known to the system even though the obstacles inside it are not (a toio cube off its
/// mat loses its position), so a controller may treat everything outside it as closed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Workspace {
    /// Lower-left corner, m.
    pub min: Vector,
    /// Upper-right corner, m.
    pub max: Vector,
}

impl Workspace {
    /// The rectangle from `min` to `max`, m.
    pub const fn new(min: Vector, max: Vector) -> Self {
        Workspace { min, max }
    }

    /// Check that both corners are finite and `min` lies below and left of `max`.
    pub fn validate(&self) -> Result<(), CoreError> {
        for (field, v) in [
            ("workspace.min.x", self.min.x),
            ("workspace.min.y", self.min.y),
            ("workspace.max.x", self.max.x),
            ("workspace.max.y", self.max.y),
        ] {
            if !v.is_finite() {
                return Err(CoreError::invalid(field, v, "a finite coordinate, m"));
            }
        }
        if self.max.x <= self.min.x {
            return Err(CoreError::invalid("workspace.max.x", self.max.x, "greater than workspace.min.x"));
        }
        if self.max.y <= self.min.y {
            return Err(CoreError::invalid("workspace.max.y", self.max.y, "greater than workspace.min.y"));
        }
        Ok(())
    }
}

/// A contact with an obstacle, as a contact sensor would report it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Contact {
    /// The contact point, m.
    pub point: Vector,
    /// Unit normal pointing from the obstacle towards the robot. When the sensor cannot tell
    /// the direction (an IMU collision flag), use the reverse of the last command.
    pub normal: Vector,
}

/// Everything a controller is given for one control cycle.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Measured poses, one per robot.
    pub robots: &'a [RobotObservation],
    /// The goal(s).
    pub targets: Targets<'a>,
    /// Optional contact sensor readings, one per robot (`None` = no contact this cycle).
    pub contacts: Option<&'a [Option<Contact>]>,
    /// Optional participation mask, one per robot: a robot marked `false` (lifted off the mat,
    /// link lost) is given a zero command and is left out of every interaction until it is
    /// marked `true` again.
    pub active: Option<&'a [bool]>,
    /// Optional workspace: where the robots can be localised ([`Workspace`]). The SPH
    /// controller's routing field ([`crate::sph::RouteParams`]) treats everything outside it as
    /// closed; `None`: unknown space is open in every direction.
    pub workspace: Option<Workspace>,
    /// The poses as measured, when `robots` holds predictions of them (the latency compensator,
    /// [`crate::latency::LatencyCompensated`], sets it); `None`: `robots` is what was measured.
    /// A prediction runs ahead of the robot and, at a wall, into the wall; a controller that
    /// records where robots have been reads [`Observation::measured_poses`].
    pub measured: Option<&'a [RobotObservation]>,
}

impl<'a> Observation<'a> {
    /// An observation with poses and targets only.
    pub fn new(robots: &'a [RobotObservation], targets: Targets<'a>) -> Self {
        Observation { robots, targets, contacts: None, active: None, workspace: None, measured: None }
    }

    /// Add contact-sensor readings.
    pub fn with_contacts(mut self, contacts: &'a [Option<Contact>]) -> Self {
        self.contacts = Some(contacts);
        self
    }

    /// Add a participation mask.
    pub fn with_active(mut self, active: &'a [bool]) -> Self {
        self.active = Some(active);
        self
    }

    /// Add the workspace the robots are localised in.
    pub fn with_workspace(mut self, workspace: Workspace) -> Self {
        self.workspace = Some(workspace);
        self
    }

    /// The poses as measured: [`Observation::measured`] if set, else [`Observation::robots`].
    #[inline]
    pub fn measured_poses(&self) -> &'a [RobotObservation] {
        self.measured.unwrap_or(self.robots)
    }

    /// Whether robot `i` takes part this cycle.
    #[inline(always)]
    pub fn is_active(&self, i: usize) -> bool {
        self.active.is_none_or(|a| a[i])
    }

    /// Check lengths against `n` robots and that every pose and goal is finite.
    pub fn validate(&self, n: usize) -> Result<(), CoreError> {
        len("robots", self.robots.len(), n)?;
        if let Targets::PerRobot(g) = self.targets {
            len("targets", g.len(), n)?;
        }
        if let Some(c) = self.contacts {
            len("contacts", c.len(), n)?;
        }
        if let Some(a) = self.active {
            len("active", a.len(), n)?;
        }
        if let Some(m) = self.measured {
            len("measured", m.len(), n)?;
            for (i, r) in m.iter().enumerate() {
                finite_vec("measured position", i, &r.position)?;
            }
        }
        if let Some(w) = &self.workspace {
            w.validate()?;
        }
        // A branch-free scan first (it vectorises); the first bad value is looked for only
        // when there is one.
        let poses_bad =
            self.robots.iter().fold(false, |b, r| b | bad(r.position.x) | bad(r.position.y) | bad(r.heading));
        if poses_bad {
            for (i, r) in self.robots.iter().enumerate() {
                finite_vec("position", i, &r.position)?;
                if !r.heading.is_finite() {
                    return Err(CoreError::NonFiniteInput {
                        what: "heading",
                        index: i,
                        value: r.heading as f64,
                    });
                }
            }
        }
        match self.targets {
            Targets::Single(g) => finite_vec("goal", 0, &g)?,
            Targets::PerRobot(gs) => {
                if gs.iter().fold(false, |b, g| b | bad(g.x) | bad(g.y)) {
                    for (i, g) in gs.iter().enumerate() {
                        finite_vec("goal", i, g)?;
                    }
                }
            }
        }
        if let Some(cs) = self.contacts {
            for (i, c) in cs.iter().enumerate() {
                if let Some(c) = c {
                    finite_vec("contact point", i, &c.point)?;
                    finite_vec("contact normal", i, &c.normal)?;
                }
            }
        }
        Ok(())
    }
}

fn len(what: &'static str, got: usize, expected: usize) -> Result<(), CoreError> {
    if got == expected { Ok(()) } else { Err(CoreError::LengthMismatch { what, got, expected }) }
}

/// Whether `x` is infinite or NaN, from its bits (an integer compare, which vectorises).
#[inline(always)]
fn bad(x: Real) -> bool {
    (x.to_bits() & 0x7fff_ffff) as i32 >= 0x7f80_0000
}

fn finite_vec(what: &'static str, index: usize, v: &Vector) -> Result<(), CoreError> {
    if is_finite(v) {
        Ok(())
    } else {
        let value = if v.x.is_finite() { v.y } else { v.x };
        Err(CoreError::NonFiniteInput { what, index, value: value as f64 })
    }
}

/// One robot's command for one control cycle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Command {
    /// Velocity of the effective centre that the wheel speeds below produce, m/s (equal to
    /// `requested` unless wheel saturation slowed it; the direction is always kept).
    pub velocity: Vector,
    /// The holonomic velocity the controller asked for, m/s.
    pub requested: Vector,
    /// Forward speed of the body, m/s.
    pub forward: Real,
    /// Turn rate, rad/s, counter-clockwise positive.
    pub angular: Real,
    /// Wheel speeds, m/s.
    pub wheels: WheelSpeeds,
}

/// A swarm controller: measured poses in, per-robot commands out, once per control cycle.
///
/// Implementations keep their own per-robot state (velocity state, detector integrals, …)
/// and reuse their buffers, so a warm `step` allocates nothing.
pub trait Controller: Send {
    /// The controller's name, as the command line knows it (`sph-obs`, `rvo`, …).
    fn name(&self) -> &'static str;

    /// The number of robots this controller drives.
    fn robot_count(&self) -> usize;

    /// The control period Δt, s.
    fn period(&self) -> Real;

    /// The differential-drive model used to turn velocities into wheel speeds.
    fn drive(&self) -> &DiffDrive;

    /// Compute one cycle's commands into `out` (one per robot).
    ///
    /// # Errors
    /// A length mismatch or non-finite input gives an error and leaves the state unchanged.
    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError>;

    /// Obstacle points the controller has inferred so far (empty for controllers without a
    /// detector), m.
    fn collision_points(&self) -> &[Vector] {
        &[]
    }

    /// Whether this controller reads [`Observation::contacts`] (a contact sensor). Only
    /// contact-aware baselines do; callers must not hand contact ground truth to any other.
    fn uses_contacts(&self) -> bool {
        false
    }

    /// Whether a latency compensator wrapping this controller overdrives its wheel targets
    /// against the motor lag ([`crate::latency::LatencyParams::overdrive`]). Default false: the
    /// baselines are sent their wheels as they are; `sph-obs` opts in
    /// ([`crate::sph::SphParams::overdrive`], `docs/extensions.md` §10).
    fn accepts_overdrive(&self) -> bool {
        false
    }

    /// Forget all state, as if newly constructed.
    fn reset(&mut self);
}

/// A controller behind a pointer (`Box<C>`, `&mut C`) is a controller: every method forwards.
macro_rules! forward_controller {
    ($($ptr:ty),*) => {$(
        impl<C: Controller + ?Sized> Controller for $ptr {
            fn name(&self) -> &'static str {
                (**self).name()
            }
            fn robot_count(&self) -> usize {
                (**self).robot_count()
            }
            fn period(&self) -> Real {
                (**self).period()
            }
            fn drive(&self) -> &DiffDrive {
                (**self).drive()
            }
            fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
                (**self).step(obs, out)
            }
            fn collision_points(&self) -> &[Vector] {
                (**self).collision_points()
            }
            fn uses_contacts(&self) -> bool {
                (**self).uses_contacts()
            }
            fn accepts_overdrive(&self) -> bool {
                (**self).accepts_overdrive()
            }
            fn reset(&mut self) {
                (**self).reset()
            }
        }
    )*};
}

forward_controller!(alloc::boxed::Box<C>, &mut C);

/// Check the `out` slice length.
pub(crate) fn check_out(out: &[Command], n: usize) -> Result<(), CoreError> {
    len("out", out.len(), n)
}
