//! RVO2's agent kd-tree (`KdTree::buildAgentTree`, `queryAgentTreeRecursive` and
//! `Agent::insertAgentNeighbor`), without recursion.
//!
//! The tree keeps its own permutation of the agents, which persists between steps exactly as
//! RVO2's `agents_` pointer array does; new agents are appended to it. The positions are copied
//! into tree order at each build so that queries read them contiguously. Build and query use
//! explicit stacks (RVO2 recurses), which visit the nodes in the same order and so give the
//! same neighbour lists; they cannot overflow the call stack when many agents coincide.

use alloc::vec::Vec;

use super::{MAX_LEAF_SIZE, abs_sq, cpp_max};
use crate::math::{Real, Vector};

/// A kd-tree node: the agents `begin..end` (tree order) and their bounding box.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Node {
    begin: u32,
    end: u32,
    left: u32,
    right: u32,
    min_x: Real,
    max_x: Real,
    min_y: Real,
    max_y: Real,
}

/// The agent kd-tree with its persistent permutation and reusable buffers.
#[derive(Debug, Clone, Default)]
pub(crate) struct AgentTree {
    /// Agent ids in tree order (persistent between builds).
    order: Vec<u32>,
    /// Agent positions in tree order (refreshed at each build).
    pos: Vec<Vector>,
    nodes: Vec<Node>,
    build_stack: Vec<(u32, u32, u32)>,
    query_stack: Vec<(u32, Real)>,
}

impl AgentTree {
    /// Forget all agents (and the permutation).
    pub fn clear(&mut self) {
        self.order.clear();
        self.pos.clear();
        self.nodes.clear();
    }

    /// `KdTree::buildAgentTree` over `positions` (indexed by agent id).
    pub fn build(&mut self, positions: &[Vector]) {
        let n = positions.len();
        if self.order.len() < n {
            for i in self.order.len()..n {
                self.order.push(i as u32);
            }
            self.nodes.resize(2 * n - 1, Node::default());
        }
        self.pos.clear();
        self.pos.extend(self.order.iter().map(|&id| positions[id as usize]));

        if n == 0 {
            return;
        }
        self.build_stack.clear();
        self.build_stack.push((0, n as u32, 0));
        while let Some((begin, end, node)) = self.build_stack.pop() {
            let (begin, end) = (begin as usize, end as usize);
            let mut nd = Node { begin: begin as u32, end: end as u32, ..Node::default() };
            let p0 = self.pos[begin];
            nd.min_x = p0.x;
            nd.max_x = p0.x;
            nd.min_y = p0.y;
            nd.max_y = p0.y;
            for p in &self.pos[begin + 1..end] {
                // std::max / std::min in RVO2's argument order.
                nd.max_x = cpp_max(nd.max_x, p.x);
                nd.min_x = super::cpp_min(nd.min_x, p.x);
                nd.max_y = cpp_max(nd.max_y, p.y);
                nd.min_y = super::cpp_min(nd.min_y, p.y);
            }

            if end - begin > MAX_LEAF_SIZE {
                // Not a leaf: split the longer side at its midpoint.
                let is_vertical = nd.max_x - nd.min_x > nd.max_y - nd.min_y;
                let split_value =
                    if is_vertical { 0.5 * (nd.max_x + nd.min_x) } else { 0.5 * (nd.max_y + nd.min_y) };
                let coord = |p: &Vector| if is_vertical { p.x } else { p.y };

                let mut left = begin;
                let mut right = end;
                while left < right {
                    while left < right && coord(&self.pos[left]) < split_value {
                        left += 1;
                    }
                    while right > left && coord(&self.pos[right - 1]) >= split_value {
                        right -= 1;
                    }
                    if left < right {
                        self.pos.swap(left, right - 1);
                        self.order.swap(left, right - 1);
                        left += 1;
                        right -= 1;
                    }
                }

                if left == begin {
                    left += 1;
                }

                nd.left = node + 1;
                nd.right = node + 2 * (left - begin) as u32;
                self.build_stack.push((left as u32, end as u32, nd.right));
                self.build_stack.push((begin as u32, left as u32, nd.left));
            }
            self.nodes[node as usize] = nd;
        }
    }

    /// `KdTree::computeAgentNeighbors` for agent `id` at `position`: append its neighbours to
    /// `out[base..]` as `(distSq, id)`, at most `max_neighbors`, sorted by `distSq`, using and
    /// shrinking `range_sq` exactly as RVO2 does.
    #[inline]
    pub fn query(
        &mut self,
        id: u32,
        position: Vector,
        range_sq: &mut Real,
        max_neighbors: usize,
        out: &mut Vec<(Real, u32)>,
        base: usize,
    ) {
        if self.pos.is_empty() {
            return;
        }
        let nodes = &self.nodes;
        // A local Vec (moved out and back) keeps its length in registers.
        let mut stack = core::mem::take(&mut self.query_stack);
        stack.clear();
        // The root is always visited.
        stack.push((0, Real::NEG_INFINITY));

        while let Some((node, dist_sq_node)) = stack.pop() {
            // RVO2 tests the nearer child before descending into it, and the farther child
            // only after the nearer subtree is done, against the range as it is then.
            if dist_sq_node < *range_sq {
                let nd = &nodes[node as usize];
                if (nd.end - nd.begin) as usize <= MAX_LEAF_SIZE {
                    for k in nd.begin as usize..nd.end as usize {
                        insert_agent_neighbor(
                            id,
                            position,
                            self.order[k],
                            self.pos[k],
                            range_sq,
                            max_neighbors,
                            out,
                            base,
                        );
                    }
                } else {
                    let dist_sq_left = box_dist_sq(&nodes[nd.left as usize], position);
                    let dist_sq_right = box_dist_sq(&nodes[nd.right as usize], position);
                    if dist_sq_left < dist_sq_right {
                        stack.push((nd.right, dist_sq_right));
                        stack.push((nd.left, dist_sq_left));
                    } else {
                        stack.push((nd.left, dist_sq_left));
                        stack.push((nd.right, dist_sq_right));
                    }
                }
            }
        }
        self.query_stack = stack;
    }
}

/// Squared distance from `p` to a node's box, summed in RVO2's order.
#[inline(always)]
fn box_dist_sq(n: &Node, p: Vector) -> Real {
    let a = cpp_max(0.0, n.min_x - p.x);
    let b = cpp_max(0.0, p.x - n.max_x);
    let c = cpp_max(0.0, n.min_y - p.y);
    let d = cpp_max(0.0, p.y - n.max_y);
    a * a + b * b + c * c + d * d
}

/// `Agent::insertAgentNeighbor`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn insert_agent_neighbor(
    self_id: u32,
    position: Vector,
    other_id: u32,
    other_pos: Vector,
    range_sq: &mut Real,
    max_neighbors: usize,
    out: &mut Vec<(Real, u32)>,
    base: usize,
) {
    if self_id == other_id {
        return;
    }
    let dist_sq = abs_sq(position - other_pos);
    if dist_sq < *range_sq {
        if out.len() - base < max_neighbors {
            out.push((dist_sq, other_id));
        }
        let mut i = out.len() - 1;
        while i != base && dist_sq < out[i - 1].0 {
            out[i] = out[i - 1];
            i -= 1;
        }
        out[i] = (dist_sq, other_id);

        if out.len() - base == max_neighbors {
            *range_sq = out[out.len() - 1].0;
        }
    }
}
