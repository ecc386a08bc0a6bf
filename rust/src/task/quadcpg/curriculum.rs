//! The curricula of `QuadCPG-v0` ([`Curriculum`]): a per-env level, 0 (easiest) to L − 1,
//! that rises or falls at each reset by the distance the last episode walked
//! ([`Curriculum::next_level`], legged_gym's rule scaled to this robot's episodes), and what
//! it grades — the ground (`terrain_curriculum`: L bands of the `terrain` keyword's kind side
//! by side along y, the robot starting on its level's band, [`Curriculum::grade`]) and the
//! commanded speeds (`command_curriculum`, [`Curriculum::command_range`]).
//!
//! All levels share one height field (built once per configuration), so envs at different
//! levels still share the lock-step lanes, and changing level costs nothing.

use crate::physics::terrain::GridExtent;

/// Width of a level's band of ground, m (along y). A 20 s episode at the commands' largest
/// curvature can drift several metres sideways; 4 m keeps the common straight-ahead walk on
/// its band, and a robot that strays walks on a neighbouring level's ground.
pub const BAND_WIDTH: f64 = 4.0;
/// Half-width of the blend between neighbouring bands, m: the magnitude ramps linearly over
/// 2 × 0.5 m, so the ground has no cliff between levels.
pub const BLEND_HALF_WIDTH: f64 = 0.5;
/// A level rises when the episode did not fall and walked at least this share of the
/// commanded distance `v_cmd · T` along its heading.
pub const PROMOTE_SHARE: f64 = 0.8;
/// A level falls when the episode walked less than this share of the commanded distance
/// (legged_gym's rule: half of it).
pub const DEMOTE_SHARE: f64 = 0.5;

/// The curricula's settings (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curriculum {
    /// Number of levels L (≥ 2).
    pub levels: usize,
    /// Whether the ground is graded by level (`terrain_curriculum`).
    pub terrain: bool,
    /// Whether the command range is graded by level (`command_curriculum`).
    pub command: bool,
    /// The `command_velocity` range at level 0, m/s (`command_curriculum_start`).
    pub command_start: (f64, f64),
}

impl Curriculum {
    /// Difficulty of `level`, `level / (L − 1)` ∈ [0, 1].
    pub fn difficulty(&self, level: usize) -> f64 {
        level.min(self.levels - 1) as f64 / (self.levels - 1) as f64
    }

    /// World y of the centre of `level`'s band, m: the bands lie side by side, level 0 at
    /// the most negative y, centred on y = 0 as a whole.
    pub fn band_centre(&self, level: usize) -> f64 {
        (level as f64 - 0.5 * (self.levels - 1) as f64) * BAND_WIDTH
    }

    /// The grid of the curriculum's ground: the default x range and spacing, y covering
    /// every band.
    pub fn extent(&self) -> GridExtent {
        let half = 0.5 * self.levels as f64 * BAND_WIDTH;
        GridExtent {
            y: [-half, half],
            ..GridExtent::default()
        }
    }

    /// The magnitude factor of the ground at world `y` (m): the difficulty of the band
    /// there, blended linearly with the neighbour's over [`BLEND_HALF_WIDTH`] on either side
    /// of a band's edge (continuous in y); beyond the outer bands, theirs.
    pub fn grade(&self, y: f64) -> f64 {
        let top = (self.levels - 1) as f64;
        let u = (y / BAND_WIDTH + 0.5 * top).clamp(-0.5, top + 0.5);
        let k = (u + 0.5).floor().clamp(0.0, top);
        let t = u - k;
        let beta = BLEND_HALF_WIDTH / BAND_WIDTH;
        let d = |level: f64| level.clamp(0.0, top) / top;
        if t > 0.5 - beta {
            let s = (t - (0.5 - beta)) / (2.0 * beta);
            d(k) + s * (d(k + 1.0) - d(k))
        } else if t < beta - 0.5 {
            let s = ((beta - 0.5) - t) / (2.0 * beta);
            d(k) + s * (d(k - 1.0) - d(k))
        } else {
            d(k)
        }
    }

    /// The level after an episode at `level` that walked `distance` m along its heading
    /// (the sum of its control steps' heading-projected displacements) under the command
    /// `command_velocity` (m/s) of an episode of `duration` s, and `fell` or not: with the
    /// commanded distance `D = command_velocity · duration`, one up (at most L − 1) when it
    /// did not fall and walked at least [`PROMOTE_SHARE`] D, one down (at least 0) when it
    /// walked less than [`DEMOTE_SHARE`] D, else unchanged; unchanged when D ≤ 0.
    pub fn next_level(
        &self,
        level: usize,
        distance: f64,
        command_velocity: f64,
        duration: f64,
        fell: bool,
    ) -> usize {
        let commanded = command_velocity * duration;
        if commanded <= 0.0 {
            level
        } else if !fell && distance >= PROMOTE_SHARE * commanded {
            (level + 1).min(self.levels - 1)
        } else if distance < DEMOTE_SHARE * commanded {
            level.saturating_sub(1)
        } else {
            level
        }
    }

    /// The `command_velocity` range at `level` (m/s): with the command curriculum, each bound
    /// moves linearly from `command_start`'s at level 0 to `full`'s at level L − 1; without
    /// it, `full`.
    pub fn command_range(&self, level: usize, full: (f64, f64)) -> (f64, f64) {
        if !self.command {
            return full;
        }
        let d = self.difficulty(level);
        let (s, f) = (self.command_start, full);
        (s.0 + d * (f.0 - s.0), s.1 + d * (f.1 - s.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: Curriculum = Curriculum {
        levels: 5,
        terrain: true,
        command: true,
        command_start: (0.2, 0.3),
    };

    #[test]
    fn a_level_rises_when_the_robot_walks_far_and_falls_when_it_does_not() {
        // Commanded distance 0.3 m/s × 20 s = 6 m.
        let next = |level, distance, fell| C.next_level(level, distance, 0.3, 20.0, fell);
        assert_eq!(next(2, 4.81, false), 3);
        assert_eq!(next(2, 4.79, false), 2);
        assert_eq!(next(2, 6.0, true), 2);
        assert_eq!(next(2, 2.99, false), 1);
        assert_eq!(next(2, 2.99, true), 1);
        assert_eq!(next(2, 3.01, false), 2);
        assert_eq!(next(4, 10.0, false), 4);
        assert_eq!(next(0, -1.0, false), 0);
        assert_eq!(C.next_level(3, 0.0, 0.0, 20.0, false), 3);
    }

    #[test]
    fn bands_are_centred_and_the_grade_is_continuous() {
        for level in 0..C.levels {
            let y = C.band_centre(level);
            assert_eq!(C.grade(y), C.difficulty(level));
            assert_eq!(
                C.grade(y + 0.5 * BAND_WIDTH - BLEND_HALF_WIDTH),
                C.difficulty(level)
            );
        }
        assert_eq!(C.band_centre(2), 0.0);
        let [lo, hi] = C.extent().y;
        let mut last = C.grade(lo);
        let n = 10_000;
        for i in 1..=n {
            let g = C.grade(lo + (hi - lo) * i as f64 / n as f64);
            // Slope of the blend: 1 / (L − 1) per 2 × 0.5 m.
            assert!((g - last).abs() <= 0.25 * (hi - lo) / n as f64 + 1e-12);
            last = g;
        }
        assert_eq!(C.command_range(0, (0.1, 0.5)), (0.2, 0.3));
        assert_eq!(C.command_range(4, (0.1, 0.5)), (0.1, 0.5));
    }
}
