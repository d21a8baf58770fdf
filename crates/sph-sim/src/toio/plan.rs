//! A formation through the bridge: [`FormationRun`] as sph-toio's [`TargetPlan`], so real and
//! virtual cubes form a scenario's shape with the simulator's assignment and success test.

use sph_core::math::Vector;
use sph_toio::bridge::TargetPlan;

use crate::formation::FormationRun;

impl TargetPlan for FormationRun {
    fn targets(&self) -> &[Vector] {
        self.assigned()
    }

    fn update(&mut self, cycle: u64, positions: &[Vector], points: &[Vector]) -> Result<(), String> {
        self.update_assignment_at(cycle, positions, points).map(|_| ()).map_err(|e| e.to_string())
    }

    fn complete(&mut self, cycle: u64, time_s: f64, period_s: f64, positions: &[Vector]) -> bool {
        self.measure(cycle, time_s, period_s, positions)
    }
}
