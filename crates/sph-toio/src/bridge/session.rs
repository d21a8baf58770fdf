//! The phases of one bridge run ([`super::run`]): [`Session::start`] (checks, subscriptions,
//! the per-cube state), [`Session::cycle`] (one control period: wait, receive, observe and
//! test, control) and [`Session::finish`] (the final stops and the [`BridgeReport`]).
//!
//! A caller that wants to look at the run between cycles drives these itself:
//!
//! ```
//! use core::sync::atomic::AtomicBool;
//! use sph_core::registry::{ControllerKind, ControllerParams, build_controller};
//! use sph_toio::bridge::session::Session;
//! use sph_toio::bridge::{BridgeConfig, Outcome, WallClock};
//! use sph_toio::fake::FakeCube;
//! use sph_toio::mat::{Mat, MatFrame, YAxis};
//!
//! let kind = ControllerKind::Sph;
//! let mut controller = build_controller(kind, &ControllerParams::defaults_for(kind), 1, 0)?;
//! let (cube, handle) = FakeCube::new();
//! let mut links = [cube];
//! let mut config = BridgeConfig::new(MatFrame::new(Mat::DEVELOPER, YAxis::Up), [0.5, 0.3]);
//! config.time_limit = core::time::Duration::from_millis(300);
//! let stop = AtomicBool::new(false);
//! sph_toio::bridge::block_on(async {
//!     let mut clock = WallClock::start();
//!     let mut session = Session::start(controller.as_mut(), &mut links, &mut clock, &config).await?;
//!     let outcome = loop {
//!         if let Some(o) = session.cycle(&stop).await {
//!             break o;
//!         }
//!     };
//!     let report = session.finish(outcome).await;
//!     assert_eq!((&report.outcome, report.cycles), (&Outcome::TimeLimit, 3));
//!     assert!(report.all_stopped());
//!     Ok::<(), sph_toio::bridge::BridgeError>(())
//! })??;
//! // The cube never reported a position: it only ever got stops.
//! assert!(handle.commands().iter().all(|c| c == &Ok(sph_toio::CubeCommand::STOP)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use alloc::string::ToString;
use alloc::vec;
use alloc::vec::Vec;
use core::sync::atomic::{AtomicBool, Ordering};
use core::time::Duration;

use sph_core::controller::{Command, Contact, Controller, Observation, RobotObservation, Targets, Workspace};
use sph_core::math::{Real, Vector};
use sph_core::metrics::{GoalTest, PathMetrics};

use super::{
    BridgeClock, BridgeConfig, BridgeError, BridgeReport, CubeStats, Event, EventKind, Outcome, TargetPlan,
};
use crate::failsafe::{CubeTracker, Transition};
use crate::link::{CubeLink, LinkError};
use crate::protocol::{Characteristic, CubeCommand, IdInformation, Notification, SensorInformation};
use crate::speed::SpeedConverter;

fn ms(d: Duration) -> u64 {
    d.as_millis().min(u64::MAX as u128) as u64
}

/// What the bridge knows of one cube.
struct Cube {
    tracker: CubeTracker,
    link_down: bool,
    closed: bool,
    pose: Option<(Vector, Real)>,
    prev: Option<Vector>,
    collision: bool,
    stats: CubeStats,
}

fn transition(events: &mut Vec<Event>, t_ms: u64, cube: usize, t: Transition) {
    match t {
        Transition::Activated => events.push(Event { t_ms, cube, kind: EventKind::Activated }),
        Transition::Deactivated(r) => events.push(Event { t_ms, cube, kind: EventKind::Deactivated(r) }),
        Transition::Unchanged => {}
    }
}

/// One bridge run in progress: `controller` driving `links` on `clock`'s time.
pub struct Session<'a, L: CubeLink, K: BridgeClock> {
    controller: &'a mut dyn Controller,
    links: &'a mut [L],
    clock: &'a mut K,
    config: &'a BridgeConfig,
    speeds: SpeedConverter,
    period: Duration,
    period_s: Real,
    max_cycles: u64,
    uses_contacts: bool,
    goal: GoalTest,
    /// The mat's extent in the controller's frame: where the cubes can be localised, so a
    /// controller may treat the rest as closed.
    mat: Workspace,
    cubes: Vec<Cube>,
    obs: Vec<RobotObservation>,
    active: Vec<bool>,
    contacts: Vec<Option<Contact>>,
    motions: Vec<Command>,
    events: Vec<Event>,
    trajectory: Vec<Vec<Option<[Real; 2]>>>,
    /// Path lengths and the smallest distance, on the measured positions.
    metrics: PathMetrics,
    /// Scratch: the measured positions of the cubes tracked this cycle, for the spacing.
    known: Vec<Vector>,
    time_to_goal: Option<Duration>,
    start: Duration,
    cycle: u64,
    /// Per-robot targets ([`Session::with_targets`]).
    plan: Option<&'a mut dyn TargetPlan>,
    /// The control cycle that is the plan's cycle 0 (every cube had a position).
    plan_start: Option<u64>,
    /// Scratch: every cube's measured position, for the plan.
    positions: Vec<Vector>,
}

impl<L: CubeLink, K: BridgeClock> core::fmt::Debug for Session<'_, L, K> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Session").field("cubes", &self.cubes.len()).field("cycle", &self.cycle).finish()
    }
}

impl<'a, L: CubeLink, K: BridgeClock> Session<'a, L, K> {
    /// Set up a run: check the cube count, the speed limit and the period, subscribe every
    /// cube to ID information (and to sensor information for a contact-aware controller),
    /// start the clock's count at its current time.
    ///
    /// # Errors
    /// As [`super::run`].
    pub async fn start(
        controller: &'a mut dyn Controller,
        links: &'a mut [L],
        clock: &'a mut K,
        config: &'a BridgeConfig,
    ) -> Result<Session<'a, L, K>, BridgeError> {
        let n = links.len();
        if n == 0 || controller.robot_count() != n {
            return Err(BridgeError::CubeCount { controller: controller.robot_count(), links: n });
        }
        let speeds = SpeedConverter::new(config.speed_limit)?;
        let period = match config.period {
            Some(p) => p,
            None => {
                let p = controller.period();
                if p.is_finite() && p > 0.0 { Duration::from_secs_f64(p as f64) } else { Duration::ZERO }
            }
        };
        if period.is_zero() {
            return Err(BridgeError::Period(period));
        }
        let uses_contacts = controller.uses_contacts();
        for (i, l) in links.iter_mut().enumerate() {
            let mut chars = vec![Characteristic::Id];
            if uses_contacts {
                chars.push(Characteristic::Sensor);
            }
            for ch in chars {
                l.subscribe(ch).await.map_err(|source| BridgeError::Subscribe {
                    cube: i,
                    characteristic: ch,
                    source,
                })?;
            }
        }

        let mut tracker = CubeTracker::new().with_mat(config.frame.mat);
        if let Some(s) = config.stale_after {
            tracker = tracker.with_stale_after(ms(s));
        }
        let cubes = (0..n)
            .map(|_| Cube {
                tracker: tracker.clone(),
                link_down: false,
                closed: false,
                pose: None,
                prev: None,
                collision: false,
                stats: CubeStats::default(),
            })
            .collect();
        let start = clock.now();
        Ok(Session {
            controller,
            links,
            clock,
            config,
            speeds,
            period,
            period_s: period.as_secs_f64() as Real,
            max_cycles: (config.time_limit.as_secs_f64() / period.as_secs_f64()).round() as u64,
            uses_contacts,
            mat: {
                let (w, h) = config.frame.extent_m();
                Workspace::new(Vector::zeros(), Vector::new(w as Real, h as Real))
            },
            goal: GoalTest {
                goal: Vector::new(config.goal[0], config.goal[1]),
                radius: config.goal_radius,
                speed_threshold: config.speed_threshold,
            },
            cubes,
            obs: vec![RobotObservation::default(); n],
            active: vec![false; n],
            contacts: vec![None; n],
            motions: vec![Command::default(); n],
            events: Vec::new(),
            trajectory: Vec::new(),
            metrics: PathMetrics::new(n),
            known: Vec::with_capacity(n),
            time_to_goal: None,
            start,
            cycle: 0,
            plan: None,
            plan_start: None,
            positions: Vec::with_capacity(n),
        })
    }

    /// Drive the cubes to per-robot targets: `plan` says where each goes and when the run has
    /// succeeded ([`TargetPlan`]).
    ///
    /// # Errors
    /// [`BridgeError::TargetCount`] when the plan has another number of targets than there are
    /// cubes.
    pub fn with_targets(mut self, plan: &'a mut dyn TargetPlan) -> Result<Self, BridgeError> {
        let (targets, links) = (plan.targets().len(), self.cubes.len());
        if targets != links {
            return Err(BridgeError::TargetCount { targets, links });
        }
        self.plan = Some(plan);
        Ok(self)
    }

    /// Control cycles completed so far.
    pub fn cycles(&self) -> u64 {
        self.cycle
    }

    /// One control cycle: wait for its tick, receive every cube's notifications, build the
    /// observation and test for success (and for `stop` and the time limit), then step the
    /// controller and write the commands. `Some(outcome)` when the run ends at this cycle
    /// (the controller is not stepped then), `None` when it goes on.
    pub async fn cycle(&mut self, stop: &AtomicBool) -> Option<Outcome> {
        self.clock.wait_until(self.start + self.period * self.cycle as u32).await;
        let now_ms = ms(self.clock.now());
        self.receive(now_ms);
        let done = match self.observe() {
            Ok(done) => done,
            Err(outcome) => return Some(outcome),
        };
        if done {
            self.time_to_goal = Some(self.period * self.cycle as u32);
            return Some(Outcome::Success);
        }
        if stop.load(Ordering::SeqCst) {
            return Some(Outcome::Interrupted);
        }
        if self.cycle >= self.max_cycles {
            return Some(Outcome::TimeLimit);
        }
        if let Err(e) = self.control(now_ms).await {
            return Some(e);
        }
        self.cycle += 1;
        None
    }

    /// Drain every cube's notifications into its pose, collision flag and tracker; mark links
    /// down and up.
    fn receive(&mut self, now_ms: u64) {
        let events = &mut self.events;
        for (i, (l, c)) in self.links.iter_mut().zip(self.cubes.iter_mut()).enumerate() {
            c.collision = false;
            if c.closed {
                continue;
            }
            loop {
                match l.try_next_notification() {
                    Ok(Some((ch, bytes))) => {
                        c.stats.notifications += 1;
                        let Ok(note) = Notification::decode(ch, &bytes) else {
                            c.stats.decode_errors += 1;
                            continue;
                        };
                        match note {
                            Notification::Id(IdInformation::PositionId(p)) => {
                                c.stats.positions += 1;
                                let pose = self.config.frame.pose(&p);
                                c.pose = Some((Vector::new(pose.x, pose.y), pose.heading));
                            }
                            Notification::Sensor(SensorInformation::Motion(m)) if m.collision => {
                                c.collision = true;
                            }
                            _ => {}
                        }
                        transition(events, now_ms, i, c.tracker.on_notification(now_ms, &note));
                    }
                    Ok(None) => break,
                    Err(e) => {
                        if !c.link_down {
                            c.link_down = true;
                            events.push(Event { t_ms: now_ms, cube: i, kind: EventKind::LinkDown });
                        }
                        transition(events, now_ms, i, c.tracker.on_link_down());
                        if e == LinkError::Closed {
                            c.closed = true;
                        }
                        break;
                    }
                }
            }
            let connected = l.is_connected() && !c.closed;
            if !connected && !c.link_down {
                c.link_down = true;
                events.push(Event { t_ms: now_ms, cube: i, kind: EventKind::LinkDown });
                transition(events, now_ms, i, c.tracker.on_link_down());
            } else if connected && c.link_down {
                c.link_down = false;
                events.push(Event { t_ms: now_ms, cube: i, kind: EventKind::LinkUp });
                transition(events, now_ms, i, c.tracker.on_link_up());
            }
            transition(events, now_ms, i, c.tracker.tick(now_ms));
        }
    }

    /// The observation, the active mask and the contacts from the latest poses; the path,
    /// distance and trajectory bookkeeping; with a [`TargetPlan`], its measurement and update.
    /// Returns whether the success test passes, or the outcome of a failed plan.
    fn observe(&mut self) -> Result<bool, Outcome> {
        let mut all_in = true;
        let mut max_speed: Real = 0.0;
        for (i, c) in self.cubes.iter_mut().enumerate() {
            self.active[i] = c.tracker.is_active() && c.pose.is_some();
            if self.active[i] {
                c.stats.active_cycles += 1;
            }
            match c.pose {
                Some((p, h)) => {
                    if let Some(q) = c.prev {
                        max_speed = max_speed.max(self.metrics.step(i, q, p, self.period_s));
                    } else {
                        max_speed = Real::INFINITY;
                    }
                    all_in &= self.active[i] && self.goal.contains(p);
                    c.prev = Some(p);
                    self.obs[i] = RobotObservation::new(p, h);
                }
                None => {
                    all_in = false;
                    self.obs[i] = RobotObservation::new(self.goal.goal, 0.0);
                }
            }
            self.contacts[i] =
                c.collision.then_some(Contact { point: self.obs[i].position, normal: Vector::zeros() });
        }
        self.known.clear();
        self.known.extend(self.cubes.iter().filter_map(|c| c.prev));
        self.metrics.spacing(&self.known);
        if self.config.record_trajectory {
            self.trajectory.push(self.cubes.iter().map(|c| c.prev.map(|p| [p.x, p.y])).collect());
        }
        if let Some(plan) = self.plan.as_deref_mut() {
            self.positions.clear();
            self.positions.extend(self.cubes.iter().filter_map(|c| c.prev));
            if self.positions.len() < self.cubes.len() {
                return Ok(false);
            }
            let k = self.cycle - *self.plan_start.get_or_insert(self.cycle);
            let all_active = self.active.iter().all(|&a| a);
            let time_s = (self.period * self.cycle as u32).as_secs_f64();
            let complete = plan.complete(k, time_s, self.period.as_secs_f64(), &self.positions);
            plan.update(k, &self.positions, self.controller.collision_points())
                .map_err(Outcome::TargetError)?;
            return Ok(self.goal.passes(self.cycle, all_active && complete, max_speed));
        }
        Ok(self.goal.passes(self.cycle, all_in, max_speed))
    }

    /// Step the controller and write each cube's command: motor control with duration for an
    /// active cube, a stop for an inactive one, nothing while its link is down.
    async fn control(&mut self, now_ms: u64) -> Result<(), Outcome> {
        let targets = match self.plan.as_deref() {
            Some(plan) => Targets::PerRobot(plan.targets()),
            None => Targets::Single(self.goal.goal),
        };
        let mut o = Observation::new(&self.obs, targets).with_active(&self.active).with_workspace(self.mat);
        if self.uses_contacts {
            o = o.with_contacts(&self.contacts);
        }
        if let Err(e) = self.controller.step(&o, &mut self.motions) {
            return Err(Outcome::ControllerError(e.to_string()));
        }
        let commands: Vec<Option<CubeCommand>> = self
            .cubes
            .iter()
            .zip(&self.motions)
            .zip(&self.active)
            .map(|((c, m), &a)| {
                if c.link_down || c.closed {
                    None
                } else if a {
                    Some(
                        self.speeds
                            .motor_control_with_duration(
                                m.wheels.left,
                                m.wheels.right,
                                self.config.command_duration,
                            )
                            .into(),
                    )
                } else {
                    Some(CubeCommand::STOP)
                }
            })
            .collect();
        let results = send_all(self.links, &commands).await;
        for (i, (r, cmd)) in results.into_iter().zip(&commands).enumerate() {
            let c = &mut self.cubes[i];
            match r {
                None => {}
                Some(Ok(())) if *cmd == Some(CubeCommand::STOP) => {
                    c.stats.stops += 1;
                    if c.tracker.pending_stop() {
                        c.tracker.stop_sent();
                        self.events.push(Event { t_ms: now_ms, cube: i, kind: EventKind::StopSent });
                    }
                }
                Some(Ok(())) => c.stats.motor_commands += 1,
                Some(Err(e)) => {
                    c.stats.write_errors += 1;
                    if matches!(e, crate::ToioError::Link(LinkError::Disconnected | LinkError::Closed))
                        && !c.link_down
                    {
                        c.link_down = true;
                        self.events.push(Event { t_ms: now_ms, cube: i, kind: EventKind::LinkDown });
                        transition(&mut self.events, now_ms, i, c.tracker.on_link_down());
                    }
                }
            }
        }
        Ok(())
    }

    /// End the run with `outcome`: send every cube that is not closed a stop (up to
    /// [`BridgeConfig::stop_attempts`] times) and return the report.
    pub async fn finish(mut self, outcome: Outcome) -> BridgeReport {
        let n = self.cubes.len();
        let end_ms = ms(self.clock.now());
        let mut todo: Vec<bool> = vec![true; n];
        for _ in 0..self.config.stop_attempts.max(1) {
            let cmds: Vec<Option<CubeCommand>> = todo
                .iter()
                .zip(&self.cubes)
                .map(|(&t, c)| (t && !c.closed).then_some(CubeCommand::STOP))
                .collect();
            if cmds.iter().all(Option::is_none) {
                break;
            }
            for (i, r) in send_all(self.links, &cmds).await.into_iter().enumerate() {
                match r {
                    Some(Ok(())) => {
                        todo[i] = false;
                        self.cubes[i].stats.stops += 1;
                        self.cubes[i].stats.final_stop = true;
                        self.events.push(Event { t_ms: end_ms, cube: i, kind: EventKind::StopSent });
                    }
                    Some(Err(_)) => self.cubes[i].stats.write_errors += 1,
                    None => {}
                }
            }
        }

        BridgeReport {
            outcome,
            cycles: self.cycle,
            period: self.period,
            time_to_goal: self.time_to_goal,
            elapsed: self.clock.now().saturating_sub(self.start),
            trajectory: self.trajectory,
            min_distance: self.metrics.min_distance(),
            path_length: self.metrics.take_path_lengths(),
            final_positions: self.cubes.iter().map(|c| c.prev.map(|p| [p.x, p.y])).collect(),
            collision_points: self.controller.collision_points().iter().map(|p| [p.x, p.y]).collect(),
            cubes: self.cubes.iter().map(|c| c.stats).collect(),
            events: self.events,
        }
    }
}

/// Send `commands[i]` (if any) to `links[i]`, all at once.
async fn send_all<L: CubeLink>(
    links: &mut [L],
    commands: &[Option<CubeCommand>],
) -> Vec<Option<Result<(), crate::ToioError>>> {
    futures::future::join_all(links.iter_mut().zip(commands).map(|(l, c)| async move {
        match c {
            Some(c) => Some(l.send(c).await),
            None => None,
        }
    }))
    .await
}
