//! How fast a sweep's traverses ran, read from the wall-clock times of their checkpoints in
//! the journal: the rate `sweep --status` turns into hours left.
//!
//! A traverse's wall time from start to finish is a poor clock for a sweep: it counts the
//! time the process was stopped (a paused or interrupted sweep), and it says nothing of how
//! many points ran beside it. The checkpoints give both. Each traverse checkpoints every
//! `traverse.checkpoint_interval` of simulated time, so its checkpoints come at a steady wall
//! pace while it runs; an interval much longer than its own median is a stop, and is left
//! out. The sweep's rate is the particle-steps of the intervals kept over the wall time in
//! which at least one of them ran: two points at once count twice, as they should.

/// One traverse's checkpoints: the grains it steps and the `(wall time s, step)` of each
/// checkpoint in journal order.
#[derive(Debug, Clone)]
pub struct Progress {
    /// Grains in the scene (a step of the traverse is this many particle-steps).
    pub grains: f64,
    /// Wall-clock time (seconds since the epoch, as the journal records it) and step of each
    /// checkpoint, oldest first.
    pub checkpoints: Vec<(f64, u64)>,
}

/// The rate at which a set of traverses ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepRate {
    /// Particle-steps per wall second, all points running together.
    pub particle_steps_per_s: f64,
    /// Nanoseconds per particle-step of one point (the wall time of each point's own
    /// intervals over its own work).
    pub ns_per_particle_step: f64,
    /// Wall seconds in which at least one traverse ran (the intervals kept).
    pub busy_s: f64,
    /// Points running at once on average over `busy_s`.
    pub points_at_once: f64,
}

/// An interval is a stop, not a run, when it lasts more than this many times the median
/// interval of its traverse. Checkpoints of a running traverse come at a pace that varies
/// with the load beside it (tens of per cent); a paused or interrupted one leaves a gap of
/// minutes to hours.
const STOP_FACTOR: f64 = 2.0;

/// The rate of the traverses that have at least two checkpoints in a row, or `None` when
/// none has. Intervals across a stop, or whose step did not advance (a resume from an older
/// checkpoint), are left out.
pub fn sweep_rate(runs: &[Progress]) -> Option<SweepRate> {
    // (start, end, particle-steps) of every interval kept.
    let mut kept: Vec<(f64, f64, f64)> = Vec::new();
    for run in runs {
        let intervals: Vec<(f64, f64, f64)> = run
            .checkpoints
            .windows(2)
            .filter(|w| w[1].1 > w[0].1 && w[1].0 > w[0].0)
            .map(|w| (w[0].0, w[1].0, (w[1].1 - w[0].1) as f64 * run.grains))
            .collect();
        let Some(median) = median(intervals.iter().map(|(a, b, _)| b - a).collect()) else {
            continue;
        };
        kept.extend(
            intervals
                .into_iter()
                .filter(|(a, b, _)| b - a <= STOP_FACTOR * median),
        );
    }
    if kept.is_empty() {
        return None;
    }
    let work: f64 = kept.iter().map(|k| k.2).sum();
    let point_wall: f64 = kept.iter().map(|(a, b, _)| b - a).sum();
    let busy = union_length(&mut kept);
    Some(SweepRate {
        particle_steps_per_s: work / busy,
        ns_per_particle_step: point_wall / work * 1e9,
        busy_s: busy,
        points_at_once: point_wall / busy,
    })
}

/// The median of `values` (the mean of the middle two for an even count), `None` if empty.
fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    })
}

/// The length of the union of the intervals `(start, end, _)` (sorts them by start).
fn union_length(intervals: &mut [(f64, f64, f64)]) -> f64 {
    intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut total = 0.0;
    let mut current: Option<(f64, f64)> = None;
    for &(a, b, _) in intervals.iter() {
        current = match current {
            Some((s, e)) if a <= e => Some((s, e.max(b))),
            Some((s, e)) => {
                total += e - s;
                Some((a, b))
            }
            None => Some((a, b)),
        };
    }
    total + current.map_or(0.0, |(s, e)| e - s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A traverse of `grains` grains checkpointing every `every` s of wall time from `t0`,
    /// `steps` steps apart, `n` checkpoints.
    fn steady(grains: f64, t0: f64, every: f64, steps: u64, n: u64) -> Progress {
        Progress {
            grains,
            checkpoints: (0..n).map(|i| (t0 + every * i as f64, steps * i)).collect(),
        }
    }

    #[test]
    fn one_steady_traverse_runs_at_its_own_pace() {
        // 1 000 steps of 100 grains every 2 s: 5×10⁴ particle-steps/s, 2×10⁴ ns each.
        let r = sweep_rate(&[steady(100.0, 0.0, 2.0, 1000, 11)]).unwrap();
        assert_eq!(r.particle_steps_per_s, 5.0e4);
        assert_eq!(r.busy_s, 20.0);
        assert_eq!(r.points_at_once, 1.0);
        assert!((r.ns_per_particle_step - 2.0e4).abs() < 1e-9);
    }

    #[test]
    fn two_points_at_once_add_their_rates() {
        // Side by side over the same 20 s: the sweep does both points' work in that time.
        let a = steady(100.0, 0.0, 2.0, 1000, 11);
        let b = steady(50.0, 0.5, 2.0, 1000, 11);
        let r = sweep_rate(&[a, b]).unwrap();
        assert_eq!(r.busy_s, 20.5);
        assert!((r.particle_steps_per_s - 1.5e6 / 20.5).abs() < 1e-9);
        assert!((r.points_at_once - 40.0 / 20.5).abs() < 1e-12);
        // One after the other, the same work takes twice the wall time.
        let b_later = steady(50.0, 100.0, 2.0, 1000, 11);
        let r = sweep_rate(&[steady(100.0, 0.0, 2.0, 1000, 11), b_later]).unwrap();
        assert_eq!(r.busy_s, 40.0);
        assert_eq!(r.points_at_once, 1.0);
    }

    #[test]
    fn a_stop_and_a_resume_from_an_older_checkpoint_are_left_out() {
        let mut run = steady(100.0, 0.0, 2.0, 1000, 6);
        // Paused for an hour between the fifth checkpoint and the next.
        run.checkpoints.push((3608.0, 6000));
        // Interrupted, resumed from step 5 000: its next checkpoint repeats step 6 000.
        run.checkpoints.push((3700.0, 6000));
        run.checkpoints.push((3702.0, 7000));
        let r = sweep_rate(&[run]).unwrap();
        // Kept: the five steady intervals and the last one (6 000 → 7 000 in 2 s). Left out:
        // the hour-long stop, and the 92 s in which no new step was checkpointed.
        assert_eq!(r.busy_s, 12.0);
        assert_eq!(r.particle_steps_per_s, 5.0e4);
    }

    #[test]
    fn no_interval_gives_no_rate() {
        assert_eq!(sweep_rate(&[]), None);
        assert_eq!(sweep_rate(&[steady(100.0, 0.0, 2.0, 1000, 1)]), None);
    }
}
