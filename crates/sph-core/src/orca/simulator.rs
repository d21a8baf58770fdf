//! [`OrcaSimulator`]: the counterpart of `RVO::RVOSimulator`.

use alloc::vec::Vec;

use super::agent::{Agents, SelfAgent, compute_new_velocity};
use super::kdtree::AgentTree;
use super::lp::Line;
use super::obstacle::Obstacles;
use super::scale;
use crate::error::{CoreError, check};
use crate::math::{Real, Vector, is_finite};

/// The per-agent ORCA parameters, in the order of RVO2's `setAgentDefaults`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct AgentParams {
    /// Largest centre-to-centre distance at which other agents are considered, m (strict
    /// `<`). RVO2's examples: 15.
    pub neighbor_dist: Real,
    /// Largest number of agent neighbours, nearest first. RVO2's examples: 10. Zero disables
    /// agent avoidance.
    pub max_neighbors: usize,
    /// Time horizon for other agents, s: velocities that collide within it are excluded.
    /// RVO2's examples: 5–10.
    pub time_horizon: Real,
    /// Time horizon for obstacles, s. RVO2's examples: 5–10.
    pub time_horizon_obst: Real,
    /// Agent radius, m. RVO2's examples: 1.5–2.
    pub radius: Real,
    /// Maximum speed, m/s. RVO2's examples: 2.
    pub max_speed: Real,
}

/// RVO2's name for the parameters new agents get ([`OrcaSimulator::new`]).
pub type AgentDefaults = AgentParams;

impl AgentParams {
    /// Reject non-finite or out-of-range values (the simulator itself, like RVO2, accepts
    /// anything and may then produce NaN).
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] naming the first offending field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("neighbor_dist", self.neighbor_dist, self.neighbor_dist >= 0.0, ">= 0 m")?;
        check("time_horizon", self.time_horizon, self.time_horizon > 0.0, "> 0 s")?;
        check("time_horizon_obst", self.time_horizon_obst, self.time_horizon_obst > 0.0, "> 0 s")?;
        check("radius", self.radius, self.radius >= 0.0, ">= 0 m")?;
        check("max_speed", self.max_speed, self.max_speed >= 0.0, ">= 0 m/s")
    }
}

/// A 2-D ORCA crowd simulator with RVO2's API and results (see the [module
/// docs](super) for what is ported and how faithfully).
///
/// Agents are numbered from 0 in the order they are added; obstacle vertices likewise (the
/// obstacle BSP tree may add vertices when it splits edges, as in RVO2).
///
/// All buffers are kept between steps: once the neighbour and line counts have been reached,
/// [`step`](Self::step) allocates nothing.
///
/// # Panics
/// Methods taking an agent or vertex index panic when it is out of range, like slice
/// indexing.
#[derive(Debug, Clone)]
pub struct OrcaSimulator {
    time_step: Real,
    global_time: Real,
    defaults: AgentParams,

    // Agent state, indexed by agent id.
    position: Vec<Vector>,
    velocity: Vec<Vector>,
    pref_velocity: Vec<Vector>,
    new_velocity: Vec<Vector>,
    params: Vec<AgentParams>,

    // Results of the last velocity computation, flattened: agent i owns
    // `x[x_start[i]..x_start[i + 1]]`.
    agent_nbr: Vec<(Real, u32)>,
    agent_nbr_start: Vec<u32>,
    obst_nbr: Vec<(Real, u32)>,
    obst_nbr_start: Vec<u32>,
    lines: Vec<Line>,
    line_start: Vec<u32>,
    num_obst_lines: Vec<u32>,
    lp2_fail: Vec<u32>,

    tree: AgentTree,
    obstacles: Obstacles,
    proj_lines: Vec<Line>,
}

impl OrcaSimulator {
    /// A simulator with time step `time_step` (s) whose agents get `defaults` unless added
    /// with their own parameters (RVO2's `RVOSimulator(timeStep, ...)` constructor).
    pub fn new(time_step: Real, defaults: AgentDefaults) -> Self {
        OrcaSimulator {
            time_step,
            global_time: 0.0,
            defaults,
            position: Vec::new(),
            velocity: Vec::new(),
            pref_velocity: Vec::new(),
            new_velocity: Vec::new(),
            params: Vec::new(),
            agent_nbr: Vec::new(),
            agent_nbr_start: Vec::new(),
            obst_nbr: Vec::new(),
            obst_nbr_start: Vec::new(),
            lines: Vec::new(),
            line_start: Vec::new(),
            num_obst_lines: Vec::new(),
            lp2_fail: Vec::new(),
            tree: AgentTree::default(),
            obstacles: Obstacles::default(),
            proj_lines: Vec::new(),
        }
    }

    /// Add an agent at `position` (m) with the default parameters and zero velocity. Returns
    /// its id.
    pub fn add_agent(&mut self, position: Vector) -> usize {
        self.add_agent_with_params(position, Vector::zeros(), self.defaults)
    }

    /// Add an agent at `position` (m) with initial `velocity` (m/s) and the default
    /// parameters. Returns its id.
    pub fn add_agent_with_velocity(&mut self, position: Vector, velocity: Vector) -> usize {
        self.add_agent_with_params(position, velocity, self.defaults)
    }

    /// Add an agent with its own parameters. Returns its id.
    pub fn add_agent_with_params(
        &mut self,
        position: Vector,
        velocity: Vector,
        params: AgentParams,
    ) -> usize {
        let id = self.position.len();
        self.position.push(position);
        self.velocity.push(velocity);
        self.pref_velocity.push(Vector::zeros());
        self.new_velocity.push(Vector::zeros());
        self.params.push(params);
        self.invalidate_results();
        id
    }

    /// Remove every agent (obstacles are kept). The kd-tree forgets its permutation, so the
    /// simulator then behaves like a new one with the same obstacles.
    pub fn clear_agents(&mut self) {
        self.position.clear();
        self.velocity.clear();
        self.pref_velocity.clear();
        self.new_velocity.clear();
        self.params.clear();
        self.tree.clear();
        self.invalidate_results();
    }

    /// Add a solid polygon obstacle (RVO2's `addObstacle`): vertices in counter-clockwise
    /// order, or two vertices for a two-sided segment. Returns the id of its first vertex. The
    /// obstacle takes effect after [`process_obstacles`](Self::process_obstacles), which
    /// [`step`](Self::step) calls itself when obstacles were added since the last processing.
    ///
    /// Clockwise vertices are refused rather than reoriented: RVO2 reads them as an obstacle
    /// whose outside is blocked (agents inside it cross its edges freely from within), which a
    /// solid obstacle listed the wrong way round silently becomes. That reading is
    /// [`add_bounding_obstacle`](Self::add_bounding_obstacle).
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] for fewer than two vertices or a clockwise polygon (its
    /// signed area, m², is the value), and [`CoreError::NonFiniteInput`] for a NaN or
    /// infinite coordinate (`index` is the vertex).
    pub fn add_obstacle(&mut self, vertices: &[Vector]) -> Result<usize, CoreError> {
        check_vertices(vertices)?;
        let area = signed_area(vertices);
        if vertices.len() > 2 && area <= 0.0 {
            return Err(CoreError::invalid(
                "obstacle vertices (signed area, m²)",
                area as f64,
                "counter-clockwise vertices (area > 0); clockwise ones make the polygon's outside the obstacle: use add_bounding_obstacle for that",
            ));
        }
        Ok(self.obstacles.add(vertices))
    }

    /// Add a bounding polygon (RVO2's `addObstacle` with clockwise vertices): its outside is
    /// the obstacle, e.g. walls enclosing the agents. Returns the id of its first vertex.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] for fewer than three vertices or a counter-clockwise
    /// polygon, and [`CoreError::NonFiniteInput`] as [`add_obstacle`](Self::add_obstacle).
    pub fn add_bounding_obstacle(&mut self, vertices: &[Vector]) -> Result<usize, CoreError> {
        check_vertices(vertices)?;
        let area = signed_area(vertices);
        if vertices.len() < 3 || area >= 0.0 {
            return Err(CoreError::invalid(
                "bounding obstacle vertices (signed area, m²)",
                area as f64,
                "at least 3 clockwise vertices (area < 0)",
            ));
        }
        Ok(self.obstacles.add(vertices))
    }

    /// Build the obstacle BSP tree (RVO2's `processObstacles`). This may split edges, adding
    /// vertices.
    pub fn process_obstacles(&mut self) {
        self.obstacles.build();
    }

    /// Compute every agent's neighbours, ORCA lines and new velocity from the current
    /// positions and velocities, without moving anyone (the first half of
    /// [`step`](Self::step)). Read the result with [`new_velocity`](Self::new_velocity).
    pub fn compute_new_velocities(&mut self) {
        if self.obstacles.dirty {
            self.obstacles.build();
        }
        let n = self.position.len();
        self.tree.build(&self.position);

        self.agent_nbr.clear();
        self.obst_nbr.clear();
        self.lines.clear();
        self.agent_nbr_start.clear();
        self.obst_nbr_start.clear();
        self.line_start.clear();
        self.num_obst_lines.clear();
        self.lp2_fail.clear();
        self.agent_nbr_start.push(0);
        self.obst_nbr_start.push(0);
        self.line_start.push(0);

        let agents = Agents { position: &self.position, velocity: &self.velocity, params: &self.params };

        for i in 0..n {
            let params = self.params[i];
            let position = self.position[i];

            // computeNeighbors: obstacles first, then agents.
            let obst_base = self.obst_nbr.len();
            let range = params.time_horizon_obst * params.max_speed + params.radius;
            self.obstacles.query(position, range * range, &mut self.obst_nbr, obst_base);

            let agent_base = self.agent_nbr.len();
            if params.max_neighbors > 0 {
                let mut range_sq = params.neighbor_dist * params.neighbor_dist;
                self.tree.query(
                    i as u32,
                    position,
                    &mut range_sq,
                    params.max_neighbors,
                    &mut self.agent_nbr,
                    agent_base,
                );
            }

            // computeNewVelocity.
            let me = SelfAgent {
                position,
                velocity: self.velocity[i],
                pref_velocity: self.pref_velocity[i],
                params,
            };
            let line_base = self.lines.len();
            let out = compute_new_velocity(
                &me,
                &self.obst_nbr[obst_base..],
                &self.agent_nbr[agent_base..],
                &self.obstacles.vertices,
                &agents,
                self.time_step,
                &mut self.lines,
                &mut self.proj_lines,
            );
            self.new_velocity[i] = out.new_velocity;

            self.agent_nbr_start.push(self.agent_nbr.len() as u32);
            self.obst_nbr_start.push(self.obst_nbr.len() as u32);
            self.line_start.push(self.lines.len() as u32);
            self.num_obst_lines.push(out.num_obst_lines as u32);
            self.lp2_fail.push(if out.lp2_fail < self.lines.len() - line_base {
                out.lp2_fail as u32
            } else {
                u32::MAX
            });
        }
    }

    /// Move every agent with its new velocity: `velocity = new_velocity`, `position +=
    /// velocity · time_step`, and advance the global time (the second half of
    /// [`step`](Self::step)).
    pub fn apply_new_velocities(&mut self) {
        for ((p, v), nv) in self.position.iter_mut().zip(&mut self.velocity).zip(&self.new_velocity) {
            *v = *nv;
            *p += scale(*v, self.time_step);
        }
        self.global_time += self.time_step;
    }

    /// One simulation step (RVO2's `doStep`): obstacles are processed first if needed, then
    /// [`compute_new_velocities`](Self::compute_new_velocities) and
    /// [`apply_new_velocities`](Self::apply_new_velocities).
    pub fn step(&mut self) {
        self.compute_new_velocities();
        self.apply_new_velocities();
    }

    fn invalidate_results(&mut self) {
        self.agent_nbr.clear();
        self.obst_nbr.clear();
        self.lines.clear();
        self.agent_nbr_start.clear();
        self.obst_nbr_start.clear();
        self.line_start.clear();
        self.num_obst_lines.clear();
        self.lp2_fail.clear();
    }

    // --- Agents ---------------------------------------------------------------------------

    /// The number of agents.
    pub fn agent_count(&self) -> usize {
        self.position.len()
    }

    /// Position of agent `i`, m.
    pub fn position(&self, i: usize) -> Vector {
        self.position[i]
    }

    /// Set the position of agent `i`, m.
    pub fn set_position(&mut self, i: usize, position: Vector) {
        self.position[i] = position;
    }

    /// Velocity of agent `i`, m/s.
    pub fn velocity(&self, i: usize) -> Vector {
        self.velocity[i]
    }

    /// Set the velocity of agent `i`, m/s.
    pub fn set_velocity(&mut self, i: usize, velocity: Vector) {
        self.velocity[i] = velocity;
    }

    /// Preferred velocity of agent `i`, m/s.
    pub fn pref_velocity(&self, i: usize) -> Vector {
        self.pref_velocity[i]
    }

    /// Set the preferred velocity of agent `i`, m/s.
    pub fn set_pref_velocity(&mut self, i: usize, velocity: Vector) {
        self.pref_velocity[i] = velocity;
    }

    /// The velocity computed for agent `i` by the last
    /// [`compute_new_velocities`](Self::compute_new_velocities) (or [`step`](Self::step)),
    /// m/s.
    pub fn new_velocity(&self, i: usize) -> Vector {
        self.new_velocity[i]
    }

    /// Parameters of agent `i`.
    pub fn agent_params(&self, i: usize) -> &AgentParams {
        &self.params[i]
    }

    /// Change the parameters of agent `i`.
    pub fn set_agent_params(&mut self, i: usize, params: AgentParams) {
        self.params[i] = params;
    }

    /// The parameters new agents get.
    pub fn defaults(&self) -> &AgentDefaults {
        &self.defaults
    }

    /// Change the parameters new agents get (RVO2's `setAgentDefaults`).
    pub fn set_defaults(&mut self, defaults: AgentDefaults) {
        self.defaults = defaults;
    }

    /// The time step, s.
    pub fn time_step(&self) -> Real {
        self.time_step
    }

    /// Change the time step, s.
    pub fn set_time_step(&mut self, time_step: Real) {
        self.time_step = time_step;
    }

    /// The simulated time: the number of steps times the time step, accumulated in `f32` as
    /// RVO2 does, s.
    pub fn global_time(&self) -> Real {
        self.global_time
    }

    // --- Results of the last velocity computation -------------------------------------------

    /// Whether agent `i` has results from the last computation (agents added since have
    /// none).
    fn has_results(&self, i: usize) -> bool {
        i + 1 < self.line_start.len()
    }

    /// Agent `i`'s agent neighbours from the last computation, nearest first, as
    /// `(id, squared distance)`. Empty before the first computation.
    pub fn agent_neighbors(&self, i: usize) -> impl ExactSizeIterator<Item = (usize, Real)> + '_ {
        let s = if self.has_results(i) {
            &self.agent_nbr[self.agent_nbr_start[i] as usize..self.agent_nbr_start[i + 1] as usize]
        } else {
            &[]
        };
        s.iter().map(|&(d, id)| (id as usize, d))
    }

    /// Agent `i`'s obstacle neighbours from the last computation, nearest first, as
    /// `(vertex id of the edge's first vertex, squared distance to the edge)`.
    pub fn obstacle_neighbors(&self, i: usize) -> impl ExactSizeIterator<Item = (usize, Real)> + '_ {
        let s = if self.has_results(i) {
            &self.obst_nbr[self.obst_nbr_start[i] as usize..self.obst_nbr_start[i + 1] as usize]
        } else {
            &[]
        };
        s.iter().map(|&(d, id)| (id as usize, d))
    }

    /// Agent `i`'s ORCA lines from the last computation: the obstacle lines first
    /// ([`obstacle_line_count`](Self::obstacle_line_count) of them), then one per agent
    /// neighbour in neighbour order.
    pub fn orca_lines(&self, i: usize) -> &[Line] {
        if self.has_results(i) {
            &self.lines[self.line_start[i] as usize..self.line_start[i + 1] as usize]
        } else {
            &[]
        }
    }

    /// How many of [`orca_lines`](Self::orca_lines)`(i)` come from obstacles.
    pub fn obstacle_line_count(&self, i: usize) -> usize {
        if self.has_results(i) { self.num_obst_lines[i] as usize } else { 0 }
    }

    /// The line on which `linearProgram2` was infeasible for agent `i` in the last
    /// computation (so `linearProgram3` ran), or `None` when it succeeded.
    pub fn lp2_fail_line(&self, i: usize) -> Option<usize> {
        if self.has_results(i) && self.lp2_fail[i] != u32::MAX {
            Some(self.lp2_fail[i] as usize)
        } else {
            None
        }
    }

    // --- Obstacles ----------------------------------------------------------------------------

    /// The number of obstacle vertices (including those added by edge splitting).
    pub fn obstacle_vertex_count(&self) -> usize {
        self.obstacles.vertices.len()
    }

    /// Obstacle vertex `v`, m.
    pub fn obstacle_vertex(&self, v: usize) -> Vector {
        self.obstacles.vertices[v].point
    }

    /// The vertex after `v` on its polygon.
    pub fn next_obstacle_vertex(&self, v: usize) -> usize {
        self.obstacles.vertices[v].next as usize
    }

    /// The vertex before `v` on its polygon.
    pub fn prev_obstacle_vertex(&self, v: usize) -> usize {
        self.obstacles.vertices[v].prev as usize
    }

    /// Whether the polygon is convex at vertex `v`.
    pub fn is_obstacle_vertex_convex(&self, v: usize) -> bool {
        self.obstacles.vertices[v].convex
    }

    /// Unit direction of the edge that starts at vertex `v`.
    pub fn obstacle_unit_dir(&self, v: usize) -> Vector {
        self.obstacles.vertices[v].unit_dir
    }
}

/// At least two vertices, all finite.
fn check_vertices(vertices: &[Vector]) -> Result<(), CoreError> {
    if vertices.len() < 2 {
        return Err(CoreError::invalid("obstacle vertices", vertices.len() as f64, "at least 2 vertices"));
    }
    if let Some((index, v)) = vertices.iter().enumerate().find(|(_, v)| !is_finite(v)) {
        let value = if v.x.is_finite() { v.y } else { v.x };
        return Err(CoreError::NonFiniteInput { what: "obstacle vertex", index, value: value as f64 });
    }
    Ok(())
}

/// Signed area of a polygon, m² (shoelace formula): positive counter-clockwise.
fn signed_area(vertices: &[Vector]) -> Real {
    let n = vertices.len();
    0.5 * (0..n).map(|k| vertices[k].perp(&vertices[(k + 1) % n])).sum::<Real>()
}
