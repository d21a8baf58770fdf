//! Polygon obstacles and RVO2's obstacle BSP tree (`Obstacle.h`, `KdTree::buildObstacleTree`,
//! `KdTree::queryObstacleTreeRecursive`, `Agent::insertObstacleNeighbor`).
//!
//! Each obstacle vertex also stands for the edge from it to the next vertex. Building the tree
//! may split an edge that straddles a splitting line: a new vertex with the next free id is
//! then inserted, exactly as RVO2 does.

use alloc::vec::Vec;

use super::{RVO_EPSILON, abs_sq, det, dist_sq_point_line_segment, left_of, normalize, scale};
use crate::math::{Real, Vector};

/// No child / no node.
pub(crate) const NONE: u32 = u32::MAX;

/// One obstacle vertex, and the edge to its successor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ObstacleVertex {
    /// The vertex, m.
    pub point: Vector,
    /// Unit direction of the edge to the next vertex (for a split vertex: of the original
    /// edge).
    pub unit_dir: Vector,
    /// The next vertex (counter-clockwise).
    pub next: u32,
    /// The previous vertex.
    pub prev: u32,
    /// Whether the polygon is convex at this vertex.
    pub convex: bool,
}

/// A node of the obstacle BSP tree.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ObstacleNode {
    /// The vertex whose edge splits this node.
    vertex: u32,
    left: u32,
    right: u32,
}

/// All obstacle vertices and the BSP tree over their edges.
#[derive(Debug, Clone)]
pub(crate) struct Obstacles {
    pub vertices: Vec<ObstacleVertex>,
    nodes: Vec<ObstacleNode>,
    root: u32,
    /// Vertices were added since the tree was last built.
    pub dirty: bool,
}

impl Default for Obstacles {
    fn default() -> Self {
        Obstacles { vertices: Vec::new(), nodes: Vec::new(), root: NONE, dirty: false }
    }
}

impl Obstacles {
    /// `RVOSimulator::addObstacle`: append a polygon (counter-clockwise for a solid obstacle;
    /// two vertices for a line segment). Returns the id of its first vertex. The caller has
    /// checked `vertices.len() >= 2`.
    pub fn add(&mut self, vertices: &[Vector]) -> usize {
        let obstacle_no = self.vertices.len();
        let n = vertices.len();
        for i in 0..n {
            let id = self.vertices.len() as u32;
            let prev = if i == 0 { (obstacle_no + n - 1) as u32 } else { id - 1 };
            let next = if i == n - 1 { obstacle_no as u32 } else { id + 1 };
            let following = vertices[if i == n - 1 { 0 } else { i + 1 }];
            let convex = if n == 2 {
                true
            } else {
                left_of(vertices[if i == 0 { n - 1 } else { i - 1 }], vertices[i], following) >= 0.0
            };
            self.vertices.push(ObstacleVertex {
                point: vertices[i],
                unit_dir: normalize(following - vertices[i]),
                next,
                prev,
                convex,
            });
        }
        self.dirty = true;
        obstacle_no
    }

    /// `KdTree::buildObstacleTree`: (re)build the BSP tree over all current edges.
    pub fn build(&mut self) {
        self.nodes.clear();
        let all: Vec<u32> = (0..self.vertices.len() as u32).collect();
        self.root = self.build_recursive(&all);
        self.dirty = false;
    }

    fn build_recursive(&mut self, obstacles: &[u32]) -> u32 {
        if obstacles.is_empty() {
            return NONE;
        }

        let mut optimal_split = 0;
        let mut min_left = obstacles.len();
        let mut min_right = obstacles.len();

        for (i, &oi) in obstacles.iter().enumerate() {
            let mut left_size = 0usize;
            let mut right_size = 0usize;

            let i1 = self.vertices[oi as usize].point;
            let i2 = self.vertices[self.vertices[oi as usize].next as usize].point;

            // Compute the optimal split node.
            for (j, &oj) in obstacles.iter().enumerate() {
                if i == j {
                    continue;
                }
                let j1 = self.vertices[oj as usize].point;
                let j2 = self.vertices[self.vertices[oj as usize].next as usize].point;

                let j1_left_of_i = left_of(i1, i2, j1);
                let j2_left_of_i = left_of(i1, i2, j2);

                if j1_left_of_i >= -RVO_EPSILON && j2_left_of_i >= -RVO_EPSILON {
                    left_size += 1;
                } else if j1_left_of_i <= RVO_EPSILON && j2_left_of_i <= RVO_EPSILON {
                    right_size += 1;
                } else {
                    left_size += 1;
                    right_size += 1;
                }

                if (left_size.max(right_size), left_size.min(right_size))
                    >= (min_left.max(min_right), min_left.min(min_right))
                {
                    break;
                }
            }

            if (left_size.max(right_size), left_size.min(right_size))
                < (min_left.max(min_right), min_left.min(min_right))
            {
                min_left = left_size;
                min_right = right_size;
                optimal_split = i;
            }
        }

        // Build the split node.
        let mut left_obstacles: Vec<u32> = Vec::with_capacity(min_left);
        let mut right_obstacles: Vec<u32> = Vec::with_capacity(min_right);

        let split_vertex = obstacles[optimal_split];
        let i1 = self.vertices[split_vertex as usize].point;
        let i2 = self.vertices[self.vertices[split_vertex as usize].next as usize].point;

        for (j, &oj) in obstacles.iter().enumerate() {
            if j == optimal_split {
                continue;
            }
            let j1_id = oj as usize;
            let j2_id = self.vertices[j1_id].next as usize;
            let j1 = self.vertices[j1_id].point;
            let j2 = self.vertices[j2_id].point;

            let j1_left_of_i = left_of(i1, i2, j1);
            let j2_left_of_i = left_of(i1, i2, j2);

            if j1_left_of_i >= -RVO_EPSILON && j2_left_of_i >= -RVO_EPSILON {
                left_obstacles.push(oj);
            } else if j1_left_of_i <= RVO_EPSILON && j2_left_of_i <= RVO_EPSILON {
                right_obstacles.push(oj);
            } else {
                // Split edge j.
                let t = det(i2 - i1, j1 - i1) / det(i2 - i1, j1 - j2);
                let split_point = j1 + scale(j2 - j1, t);

                let new_id = self.vertices.len() as u32;
                self.vertices.push(ObstacleVertex {
                    point: split_point,
                    unit_dir: self.vertices[j1_id].unit_dir,
                    next: j2_id as u32,
                    prev: j1_id as u32,
                    convex: true,
                });
                self.vertices[j1_id].next = new_id;
                self.vertices[j2_id].prev = new_id;

                if j1_left_of_i > 0.0 {
                    left_obstacles.push(oj);
                    right_obstacles.push(new_id);
                } else {
                    right_obstacles.push(oj);
                    left_obstacles.push(new_id);
                }
            }
        }

        let node = self.nodes.len() as u32;
        self.nodes.push(ObstacleNode { vertex: split_vertex, left: NONE, right: NONE });
        let left = self.build_recursive(&left_obstacles);
        let right = self.build_recursive(&right_obstacles);
        self.nodes[node as usize].left = left;
        self.nodes[node as usize].right = right;
        node
    }

    /// `KdTree::computeObstacleNeighbors`: append to `out[base..]` every edge within
    /// `range_sq` of `position` that `position` is on the right (outer) side of, sorted by
    /// squared distance to the segment (ties keep traversal order).
    #[inline]
    pub fn query(&self, position: Vector, range_sq: Real, out: &mut Vec<(Real, u32)>, base: usize) {
        if self.root != NONE {
            self.query_recursive(position, range_sq, self.root, out, base);
        }
    }

    fn query_recursive(
        &self,
        position: Vector,
        range_sq: Real,
        node: u32,
        out: &mut Vec<(Real, u32)>,
        base: usize,
    ) {
        if node == NONE {
            return;
        }
        let n = self.nodes[node as usize];
        let v1 = &self.vertices[n.vertex as usize];
        let p1 = v1.point;
        let p2 = self.vertices[v1.next as usize].point;

        let agent_left_of_line = left_of(p1, p2, position);

        self.query_recursive(
            position,
            range_sq,
            if agent_left_of_line >= 0.0 { n.left } else { n.right },
            out,
            base,
        );

        let dist_sq_line = agent_left_of_line * agent_left_of_line / abs_sq(p2 - p1);

        if dist_sq_line < range_sq {
            if agent_left_of_line < 0.0 {
                // Try the obstacle at this node only if the agent is on its right side (and
                // can see it).
                self.insert_neighbor(n.vertex, position, range_sq, out, base);
            }

            // Try the other side of the line.
            self.query_recursive(
                position,
                range_sq,
                if agent_left_of_line >= 0.0 { n.right } else { n.left },
                out,
                base,
            );
        }
    }

    /// `Agent::insertObstacleNeighbor`.
    #[inline]
    fn insert_neighbor(
        &self,
        vertex: u32,
        position: Vector,
        range_sq: Real,
        out: &mut Vec<(Real, u32)>,
        base: usize,
    ) {
        let v = &self.vertices[vertex as usize];
        let next = &self.vertices[v.next as usize];
        let dist_sq = dist_sq_point_line_segment(v.point, next.point, position);

        if dist_sq < range_sq {
            out.push((dist_sq, vertex));
            let mut i = out.len() - 1;
            while i != base && dist_sq < out[i - 1].0 {
                out[i] = out[i - 1];
                i -= 1;
            }
            out[i] = (dist_sq, vertex);
        }
    }
}
