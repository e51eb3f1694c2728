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
//!
//! [`sweep_status`] is what `sweep --status` prints and what a running sweep's progress lines
//! end with: each point's stages, the work left and the hours it needs at that rate.

use super::run::{StudyError, key_state, point_stages};
use super::sweep::Sweep;
use crate::stages::{Statuses, pack, traverse};
use crate::store::Store;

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

/// Nanoseconds per particle-step assumed when the store holds no checkpointed traverse of the
/// sweep: the paper's base case at the paper's Δt, a whole traverse on 2 threads of this
/// project's 2-core reference machine (data/validation/README.md, session 23: 44 min 16 s,
/// 13 940 steps/s of 7 925 grains, 9.1 ns), rounded up. A slower machine makes the estimate
/// short until the first checkpoints come in.
pub const FALLBACK_NS: f64 = 10.0;

/// One point of a sweep as the store has it.
#[derive(Debug, Clone)]
pub struct PointStatus {
    /// The point's label.
    pub label: String,
    /// The pack, traverse and analyze stages: `done`, `running`, `failed`, `interrupted` or
    /// `left` ([`key_state`]).
    pub stages: [&'static str; 3],
    /// `done` if all three are, else `running`, `failed` or `left`.
    pub overall: &'static str,
    /// The run (full id), once the traverse finished.
    pub run: Option<String>,
    /// The analysis (full id), once finished.
    pub analysis: Option<String>,
    /// The share of the traverse's steps behind it: 1 once it finished, else its last
    /// checkpoint's step over the path's steps (0 before the first); `None` without a store.
    pub traverse_progress: Option<f64>,
}

/// Where a sweep stands in a store, and how fast its traverses have run there.
#[derive(Debug, Clone)]
pub struct SweepStatus {
    /// The points in file order.
    pub points: Vec<PointStatus>,
    /// Particle-steps of traverse left (a traverse that several points share counted once,
    /// a stopped one from its last checkpoint).
    pub particle_steps_left: f64,
    /// The rate measured on this sweep's checkpoints, if any.
    pub rate: Option<SweepRate>,
    /// Whether `rate` comes from the points a narrowed sweep left out ([`Sweep::left_out`]),
    /// none of its own points having checkpointed yet: the same machine and file, so a
    /// better guess than [`FALLBACK_NS`].
    pub rate_from_left_out: bool,
}

impl SweepStatus {
    /// Points whose overall state is `state`.
    pub fn count(&self, state: &str) -> usize {
        self.points.iter().filter(|p| p.overall == state).count()
    }

    /// Particle-steps per second the estimate assumes: the measured rate, or [`FALLBACK_NS`].
    pub fn particle_steps_per_s(&self) -> f64 {
        self.rate
            .map_or(1e9 / FALLBACK_NS, |r| r.particle_steps_per_s)
    }

    /// Hours of traverse left at [`Self::particle_steps_per_s`].
    pub fn hours_left(&self) -> f64 {
        self.particle_steps_left / self.particle_steps_per_s() / 3600.0
    }

    /// [`Self::hours_left`] in words: hours, or minutes below one hour.
    pub fn time_left(&self) -> String {
        let h = self.hours_left();
        if h >= 1.0 {
            format!("{h:.1} h")
        } else {
            format!("{:.0} min", h * 60.0)
        }
    }

    /// Points done and time left in one phrase, as a running sweep's progress lines end.
    pub fn standing(&self) -> String {
        let rate = if self.rate_from_left_out {
            "the rate of the sweep's other points".to_string()
        } else if self.rate.is_some() {
            "the rate so far".to_string()
        } else {
            format!("an assumed {FALLBACK_NS} ns per particle-step")
        };
        format!(
            "{} of {} points done, traverse work left ≈ {} at {rate}",
            self.count("done"),
            self.points.len(),
            self.time_left()
        )
    }

    /// Where the rate comes from, in words.
    pub fn basis(&self) -> String {
        let whose = if self.rate_from_left_out {
            "none of these points has checkpointed yet; the sweep file's other traverses"
        } else {
            "this sweep's traverses"
        };
        match self.rate {
            Some(r) => format!(
                "measured: {whose} in this store ran {:.3e} particle-steps/s over {:.2} h of \
                 checkpoints, {:.1} points at once, {:.1} ns per particle-step each; stops \
                 left out",
                r.particle_steps_per_s,
                r.busy_s / 3600.0,
                r.points_at_once,
                r.ns_per_particle_step
            ),
            None => format!(
                "assumed: no traverse of this sweep has checkpointed in this store yet \
                 ({FALLBACK_NS} ns per particle-step, the 2-core reference machine's whole \
                 base-case traverse)"
            ),
        }
    }
}

/// Each point's stages in `store` (`None`: no store yet, everything left), the traverse work
/// left and the rate of the sweep's checkpointed traverses, or, if none of its points has
/// checkpointed, that of the points [`Sweep::only`] left out. Runs nothing.
pub fn sweep_status(store: Option<&Store>, sw: &Sweep) -> Result<SweepStatus, StudyError> {
    // One read of the journal for every point's keys.
    let journal = store.map(Statuses::read).transpose()?;
    let mut points = Vec::with_capacity(sw.points.len());
    let mut steps_left = 0.0f64;
    let mut progress: Vec<Progress> = Vec::new();
    // Points that share a traverse (variants that only analyse differently) count it once.
    let mut counted = std::collections::BTreeSet::new();
    for p in &sw.points {
        let (scene, grains, shared) = point_scene(sw, p, &mut counted)?;
        let cad = traverse::Cadence::of(&scene);
        let mut stages = ["left"; 3];
        let (mut run, mut analysis, mut traverse_progress) = (None, None, None);
        if let (Some(store), Some(journal)) = (store, &journal) {
            let keys = point_stages(journal, &sw.scene, p)?;
            stages[0] = key_state(store, journal, &keys.pack.0);
            if let Some((tkey, id)) = &keys.traverse {
                stages[1] = key_state(store, journal, tkey);
                run = id.map(|r| r.hex());
                // A traverse stopped part way resumes from its last checkpoint: the steps
                // behind it count as done, both for its progress and for the work left.
                let checkpoints = &journal.get(tkey).checkpoint_times;
                let behind = checkpoints
                    .last()
                    .map_or(0, |&(_, step)| step.min(cad.total));
                let done = stages[1] == "done";
                traverse_progress = Some(if done {
                    1.0
                } else {
                    behind as f64 / cad.total.max(1) as f64
                });
                if !shared {
                    if !done {
                        steps_left -= behind as f64 * grains;
                    }
                    progress.push(Progress {
                        grains,
                        checkpoints: checkpoints.clone(),
                    });
                }
            }
            if let Some((akey, id)) = &keys.analyze {
                stages[2] = key_state(store, journal, akey);
                analysis = id.map(|a| a.hex());
            }
        }
        if stages[1] != "done" && !shared {
            steps_left += cad.total as f64 * grains;
        }
        let overall = if stages.iter().all(|s| *s == "done") {
            "done"
        } else if stages.contains(&"running") {
            "running"
        } else if stages.contains(&"failed") {
            "failed"
        } else {
            "left"
        };
        points.push(PointStatus {
            label: p.label.clone(),
            stages,
            overall,
            run,
            analysis,
            traverse_progress,
        });
    }
    let mut rate = sweep_rate(&progress);
    let mut rate_from_left_out = false;
    if let (None, Some(journal)) = (rate, &journal) {
        let mut others = Vec::new();
        for p in &sw.left_out {
            let (_, grains, shared) = point_scene(sw, p, &mut counted)?;
            if shared {
                continue;
            }
            if let Some((tkey, _)) = point_stages(journal, &sw.scene, p)?.traverse {
                others.push(Progress {
                    grains,
                    checkpoints: journal.get(&tkey).checkpoint_times.clone(),
                });
            }
        }
        rate = sweep_rate(&others);
        rate_from_left_out = rate.is_some();
    }
    Ok(SweepStatus {
        points,
        particle_steps_left: steps_left,
        rate,
        rate_from_left_out,
    })
}

/// Point `p`'s scene, its grains, and whether its traverse is one `counted` already holds:
/// the traverse is a function of the scene (and its packing of the scene), so points that
/// differ only in their analysis share it, and it counts once.
fn point_scene(
    sw: &Sweep,
    p: &super::sweep::Point,
    counted: &mut std::collections::BTreeSet<String>,
) -> Result<(crate::scene::Scene, f64, bool), StudyError> {
    let scene = crate::scene::load(&sw.scene, &p.overrides)?;
    let c = pack::grain_counts(&scene);
    let shared = !counted
        .insert(serde_json::to_string(&traverse::canonical_scene(&scene)).expect("serialises"));
    Ok((scene, (c.small + c.large) as f64, shared))
}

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
