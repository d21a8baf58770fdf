//! The real-robot loop: any sph-core [`Controller`] driving N [`CubeLink`]s.
//!
//! Every control period (the controller's, 100 ms for every registry controller) [`run`]:
//! 1. waits for the next tick of its [`BridgeClock`] (wall time for real cubes, virtual time
//!    for virtual cubes, `sph_sim::toio` with sph-sim's `toio` feature);
//! 2. drains every cube's notifications, decodes them and feeds each cube's [`CubeTracker`]; a
//!    link error marks the link down, a link that is connected again is marked up;
//! 3. converts the latest Position ID of each cube to metres and radians in the
//!    [`MatFrame`] and builds the [`Observation`], with the `active` mask from the trackers
//!    (a cube whose position is missed or whose link dropped is held out of the swarm until
//!    it reports a position again);
//! 4. tests for success (every cube active, within the goal radius, and slower than the
//!    threshold over the last period, all on *measured* positions — what a real setup knows;
//!    the test and the path and distance metrics are sph-core's [`sph_core::metrics`], as in
//!    the simulator);
//! 5. steps the controller and writes to each cube either motor control with duration
//!    ([`SpeedConverter`]: never above the configured limit; the duration makes a cube stop by
//!    itself if the link dies) or, for an inactive cube, [`CubeCommand::STOP`];
//! 6. records the measured trajectory.
//!
//! At the end — success, time limit, controller error, or the `stop` flag (Ctrl-C: see
//! [`watch_ctrl_c`]) — every connected cube is sent [`CubeCommand::STOP`] (with retries); the
//! report says which cubes got it.
//!
//! Steps 1–6 are one [`session::Session::cycle`], set-up and the final stops its
//! [`session::Session::start`] and [`session::Session::finish`].
//!
//! Contact-aware controllers (Bound) get the cube's collision flag (motion detection on the
//! sensor characteristic) as a contact whose normal is unknown (zero: the controller uses the
//! reverse of its last command, as sph-core documents for an IMU flag).

use alloc::string::String;
use alloc::vec::Vec;
use core::future::Future;
use core::sync::atomic::AtomicBool;
use core::time::Duration;

use sph_core::controller::Controller;

use sph_core::math::{Real, Vector};

use crate::failsafe::InactiveReason;
use crate::link::{CubeLink, LinkError};
use crate::mat::MatFrame;
use crate::protocol::Characteristic;
use crate::speed::SpeedError;
#[cfg(doc)]
use crate::{failsafe::CubeTracker, protocol::CubeCommand, speed::SpeedConverter};
#[cfg(doc)]
use sph_core::controller::Observation;

pub mod session;

use session::Session;

/// Where the bridge's time comes from.
pub trait BridgeClock: Send {
    /// Time since the start of the run.
    fn now(&self) -> Duration;

    /// Return once [`BridgeClock::now`] has reached `t` (immediately if it has).
    fn wait_until(&mut self, t: Duration) -> impl Future<Output = ()> + Send;
}

/// Wall-clock time (tokio's timer, so paused-time tests work too), from its creation.
#[derive(Debug, Clone, Copy)]
pub struct WallClock {
    start: tokio::time::Instant,
}

impl WallClock {
    /// A clock starting now.
    pub fn start() -> WallClock {
        WallClock { start: tokio::time::Instant::now() }
    }
}

impl BridgeClock for WallClock {
    fn now(&self) -> Duration {
        self.start.elapsed()
    }

    async fn wait_until(&mut self, t: Duration) {
        tokio::time::sleep_until(self.start + t).await;
    }
}

/// Per-robot targets for a run (a formation): where each cube is sent, and when the shape is
/// complete. Without one ([`run`]) every cube goes to [`BridgeConfig::goal`].
///
/// The bridge counts the plan's cycles from the first control cycle at which every cube has
/// reported a position (cycle 0 of the plan); from then on, every cycle, it calls
/// [`TargetPlan::complete`] with the measured positions and then [`TargetPlan::update`] for
/// the coming cycle. Until then the controller gets [`TargetPlan::targets`] as they stand (a
/// cube without a position is inactive and only gets stops). The run succeeds when
/// `complete` holds with every cube active and slower than [`BridgeConfig::speed_threshold`];
/// [`BridgeConfig::goal`] and its radius are not used.
pub trait TargetPlan: Send {
    /// Each robot's target, m (one per cube, `targets()[i]` for cube `i`).
    fn targets(&self) -> &[Vector];

    /// Update the targets from the measured positions at plan cycle `cycle` and the
    /// controller's collision points so far (m).
    ///
    /// # Errors
    /// A message; the run ends with [`Outcome::TargetError`].
    fn update(&mut self, cycle: u64, positions: &[Vector], points: &[Vector]) -> Result<(), String>;

    /// Measure the shape at plan cycle `cycle` (bridge time `time_s`, period `period_s`):
    /// whether it is complete.
    fn complete(&mut self, cycle: u64, time_s: f64, period_s: f64, positions: &[Vector]) -> bool;
}

/// What the bridge is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BridgeConfig {
    /// Mat units ↔ the controller's frame (metres; use [`crate::mat::YAxis::Up`] for
    /// sph-core's counter-clockwise headings).
    pub frame: MatFrame,
    /// The swarm's goal, m.
    pub goal: [Real; 2],
    /// Success radius around the goal, m.
    pub goal_radius: Real,
    /// Success speed threshold, m/s.
    pub speed_threshold: Real,
    /// Stop after this long.
    pub time_limit: Duration,
    /// Control period (`None`: the controller's period).
    pub period: Option<Duration>,
    /// Never command more than this wheel speed, m/s.
    pub speed_limit: f32,
    /// Duration of each motor command: the cube stops by itself this long after the last
    /// command that reached it.
    pub command_duration: Duration,
    /// Deactivate a cube that sent no position for this long (`None`: never; mind the cube's
    /// 300 ms pause while nothing changes).
    pub stale_after: Option<Duration>,
    /// Attempts to deliver each final stop.
    pub stop_attempts: u32,
    /// Keep the measured trajectory.
    pub record_trajectory: bool,
}

impl BridgeConfig {
    /// Defaults: goal radius 0.15 m, speed threshold 0.1 m/s, 100 s, the controller's period,
    /// the physical speed limit (115 units), 250 ms motor durations, no staleness timeout, 3
    /// stop attempts, trajectory recorded.
    pub fn new(frame: MatFrame, goal: [Real; 2]) -> BridgeConfig {
        BridgeConfig {
            frame,
            goal,
            goal_radius: 0.15,
            speed_threshold: 0.1,
            time_limit: Duration::from_secs(100),
            period: None,
            speed_limit: crate::speed::MAX_WHEEL_SPEED,
            command_duration: Duration::from_millis(250),
            stale_after: None,
            stop_attempts: 3,
            record_trajectory: true,
        }
    }
}

/// Why the bridge could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BridgeError {
    /// No cubes, or the controller drives another number of robots.
    #[error("the controller drives {controller} robots but {links} cube link(s) were given")]
    CubeCount {
        /// The controller's robot count.
        controller: usize,
        /// The number of links.
        links: usize,
    },
    /// The speed limit is invalid.
    #[error(transparent)]
    Speed(#[from] SpeedError),
    /// The period is not positive.
    #[error("the control period must be positive, got {0:?}")]
    Period(Duration),
    /// Subscribing to a cube's notifications failed.
    #[error("cube {cube}: cannot subscribe to {characteristic}: {source}")]
    Subscribe {
        /// The cube.
        cube: usize,
        /// The characteristic.
        characteristic: Characteristic,
        /// The link's error.
        source: LinkError,
    },
    /// A [`TargetPlan`] has another number of targets than there are cubes.
    #[error("the target plan has {targets} target(s) for {links} cube link(s)")]
    TargetCount {
        /// The plan's targets.
        targets: usize,
        /// The number of links.
        links: usize,
    },
    /// The async runtime could not start.
    #[error("cannot start the async runtime: {0}")]
    Runtime(String),
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Outcome {
    /// Every cube reached the goal.
    Success,
    /// The time limit passed first.
    TimeLimit,
    /// The stop flag was raised (Ctrl-C).
    Interrupted,
    /// The controller failed (the message).
    ControllerError(String),
    /// The [`TargetPlan`] failed (the message).
    TargetError(String),
}

/// Something that happened to one cube.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum EventKind {
    /// Became active (a position on the mat, link up).
    Activated,
    /// Became inactive.
    Deactivated(InactiveReason),
    /// The link dropped.
    LinkDown,
    /// The link is back.
    LinkUp,
    /// A stop was delivered.
    StopSent,
}

/// A timestamped [`EventKind`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Event {
    /// Bridge time, ms.
    pub t_ms: u64,
    /// The cube.
    pub cube: usize,
    /// What happened.
    pub kind: EventKind,
}

/// Counters of one cube over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CubeStats {
    /// Motor commands (with duration) delivered to the link.
    pub motor_commands: u64,
    /// Stops delivered (while inactive and at the end).
    pub stops: u64,
    /// Writes that failed.
    pub write_errors: u64,
    /// Notifications received.
    pub notifications: u64,
    /// Position IDs received.
    pub positions: u64,
    /// Notifications that did not decode.
    pub decode_errors: u64,
    /// Cycles the cube was active.
    pub active_cycles: u64,
    /// Whether the final stop reached the link.
    pub final_stop: bool,
}

/// Everything a run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeReport {
    /// How it ended.
    pub outcome: Outcome,
    /// Control cycles run.
    pub cycles: u64,
    /// The control period used.
    pub period: Duration,
    /// Time of the passing success test.
    pub time_to_goal: Option<Duration>,
    /// Bridge time at the end.
    pub elapsed: Duration,
    /// Measured positions each cycle (`[cycle][cube]`, `None` before a cube's first position),
    /// m; empty unless recorded.
    pub trajectory: Vec<Vec<Option<[Real; 2]>>>,
    /// Path length of each cube over its measured positions, m.
    pub path_length: Vec<f64>,
    /// Smallest measured distance between two cubes, m (infinite with fewer than two).
    pub min_distance: f64,
    /// The last measured position of each cube.
    pub final_positions: Vec<Option<[Real; 2]>>,
    /// The controller's inferred obstacle points, m.
    pub collision_points: Vec<[Real; 2]>,
    /// Per-cube counters.
    pub cubes: Vec<CubeStats>,
    /// Activations, deactivations, link changes and stops, in order.
    pub events: Vec<Event>,
}

impl BridgeReport {
    /// Whether the swarm reached the goal.
    pub fn success(&self) -> bool {
        self.outcome == Outcome::Success
    }

    /// Whether every cube's final stop reached its link.
    pub fn all_stopped(&self) -> bool {
        self.cubes.iter().all(|c| c.final_stop)
    }
}

/// Run `controller` on `links` until success, the time limit, a controller error or `stop`.
///
/// `links[i]` is robot `i` of the controller. Cubes must be connected when the run starts
/// (they are subscribed to ID information, and to sensor information for contact-aware
/// controllers). The phases (set-up, one control cycle, the final stops and the report) are
/// [`session`]'s.
///
/// # Errors
/// [`BridgeError`] for a setup that cannot run (wrong cube count, bad limit or period, a
/// failed subscription). Everything after the start is recorded in the report instead.
pub async fn run<L: CubeLink, K: BridgeClock>(
    controller: &mut dyn Controller,
    links: &mut [L],
    clock: &mut K,
    config: &BridgeConfig,
    stop: &AtomicBool,
) -> Result<BridgeReport, BridgeError> {
    let mut session = Session::start(controller, links, clock, config).await?;
    let outcome = loop {
        if let Some(outcome) = session.cycle(stop).await {
            break outcome;
        }
    };
    Ok(session.finish(outcome).await)
}

/// [`run`] with per-robot targets: `plan` says where each cube goes and when the run has
/// succeeded ([`TargetPlan`]).
///
/// # Errors
/// As [`run`], and [`BridgeError::TargetCount`] when the plan has another number of targets
/// than there are links.
pub async fn run_with_targets<L: CubeLink, K: BridgeClock>(
    controller: &mut dyn Controller,
    links: &mut [L],
    clock: &mut K,
    config: &BridgeConfig,
    plan: &mut dyn TargetPlan,
    stop: &AtomicBool,
) -> Result<BridgeReport, BridgeError> {
    let mut session = Session::start(controller, links, clock, config).await?.with_targets(plan)?;
    let outcome = loop {
        if let Some(outcome) = session.cycle(stop).await {
            break outcome;
        }
    };
    Ok(session.finish(outcome).await)
}

/// Run a future to completion on a new single-threaded tokio runtime (timers and I/O on),
/// for callers without one (the command line).
///
/// # Errors
/// [`BridgeError::Runtime`] if the runtime cannot start.
pub fn block_on<F: Future>(future: F) -> Result<F::Output, BridgeError> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| BridgeError::Runtime(alloc::string::ToString::to_string(&e)))?;
    Ok(rt.block_on(future))
}

/// A flag that turns true on Ctrl-C (SIGINT), for [`run`]'s `stop`. Must be called inside a
/// tokio runtime. On Unix the handler is installed before this returns; from then on Ctrl-C
/// no longer kills the process: the bridge ends its cycle, stops every cube and returns.
///
/// # Errors
/// [`BridgeError::Runtime`] if the signal handler cannot be installed.
#[cfg(feature = "ctrl-c")]
pub fn watch_ctrl_c() -> Result<alloc::sync::Arc<AtomicBool>, BridgeError> {
    let flag = alloc::sync::Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        let mut sig = signal(SignalKind::interrupt())
            .map_err(|e| BridgeError::Runtime(alloc::format!("cannot install the Ctrl-C handler: {e}")))?;
        tokio::spawn(async move {
            if sig.recv().await.is_some() {
                f.store(true, core::sync::atomic::Ordering::SeqCst);
            }
        });
    }
    #[cfg(not(unix))]
    tokio::spawn(async move {
        if tokio::signal::ctrl_c().await.is_ok() {
            f.store(true, core::sync::atomic::Ordering::SeqCst);
        }
    });
    Ok(flag)
}
