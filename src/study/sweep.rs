//! Sweeps: a study as a set of points (scene + overrides + seed), each run through pack →
//! traverse → analyze. Points that share (φ, seed, …) share their packing through its stage
//! key, so it is made once; every stage is cached and resumable, so a rerun after an
//! interruption redoes nothing that finished.
//!
//! A sweep file (`pipeline/*.toml`):
//!
//! ```toml
//! scene = "../data/scenes/paper.toml"   # relative to the sweep file
//! seeds = [1]                            # every point is run once per seed
//! set = ["traverse.distance=0.32"]       # overrides for every point
//!
//! [[group]]                              # one group = one cartesian product
//! name = "speed"
//! set = ["pack.phi=0.76"]
//! vary = { "traverse.v0" = [1e-4, 2.7e-3, 1e-2] }
//! seeds = [1, 2, 3]                      # this group's seeds instead of the file's
//! ```
//!
//! Groups that share a name form one table and one set of figures: consecutive groups named
//! alike can give some values of the varied key other overrides (a shorter path for the slow
//! speeds of `pipeline/paper.toml`).
//!
//! Keys under `analyze.` set analysis parameters instead of scene values
//! (`analyze.snapshot_stride`, `analyze.chain_frames`; see [`analyze_params`]), so that a study
//! can vary how a run is analysed without re-simulating it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::artifact::AnalyzeParams;
use crate::scene::{self, Scene, SceneError};

/// A sweep file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Base scene, relative to the sweep file.
    pub scene: String,
    /// Seeds; every point runs once per seed (default `[1]`).
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// Overrides applied to every point.
    #[serde(default)]
    pub set: Vec<String>,
    /// Groups of points.
    pub group: Vec<Group>,
}

/// One cartesian product of values.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    /// Name, used in point labels.
    pub name: String,
    /// Overrides for this group.
    #[serde(default)]
    pub set: Vec<String>,
    /// Keys and their values; the group's points are every combination.
    #[serde(default)]
    pub vary: BTreeMap<String, Vec<toml::Value>>,
    /// Seeds of this group's points, instead of the file's (e.g. a third seed at the base
    /// case only).
    #[serde(default)]
    pub seeds: Vec<u64>,
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// Label: group name, varied values and seed (stable, file-name safe).
    pub label: String,
    /// Group.
    pub group: String,
    /// The scene overrides that make this point, in order (base, group, varied, seed).
    pub overrides: Vec<String>,
    /// The `analyze.*` overrides of this point, in order.
    pub analyze: Vec<String>,
    /// The varied keys and values of this point.
    pub varied: BTreeMap<String, String>,
    /// Seed.
    pub seed: u64,
}

/// A sweep: the base scene's path and its points, deduplicated, in file order.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Base scene file.
    pub scene: PathBuf,
    /// The base scene as the sweep file names it (stable whatever the working directory).
    pub scene_text: String,
    /// Points, each a distinct (scene, analysis): what is run.
    pub points: Vec<Point>,
    /// Every point of the file in file order, with the index in `points` of the one that runs
    /// it: a point reached from two groups (the base case of a study usually is) belongs to
    /// both groups' tables and figures.
    pub members: Vec<(Point, usize)>,
    /// The file's points that [`Sweep::only`] left out (none for a whole sweep): not run, but
    /// their traverses in the store still say how fast this machine runs the sweep
    /// (`progress::sweep_status`).
    pub left_out: Vec<Point>,
}

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Reads and expands a sweep file; every point's scene is validated, so a bad point fails the
/// whole sweep before anything runs.
pub fn load(path: &Path) -> Result<Sweep, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::File {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let file: SweepFile = toml::from_str(&text).map_err(|e| SceneError::Syntax {
        origin: path.display().to_string(),
        field: ".".into(),
        reason: e.message().to_string(),
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let scene_path = base.join(&file.scene);
    let seeds = if file.seeds.is_empty() {
        vec![1]
    } else {
        file.seeds.clone()
    };
    let mut points: Vec<Point> = Vec::new();
    for g in &file.group {
        let keys: Vec<&String> = g.vary.keys().collect();
        let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
        for k in &keys {
            let values = &g.vary[*k];
            let mut next = Vec::new();
            for c in &combos {
                for v in values {
                    let mut c2 = c.clone();
                    c2.push(((*k).clone(), value_text(v)));
                    next.push(c2);
                }
            }
            combos = next;
        }
        let group_seeds = if g.seeds.is_empty() { &seeds } else { &g.seeds };
        for combo in combos {
            for &seed in group_seeds {
                let mut all = file.set.clone();
                all.extend(g.set.iter().cloned());
                all.extend(combo.iter().map(|(k, v)| format!("{k}={v}")));
                all.push(format!("seed={seed}"));
                let (analyze, overrides): (Vec<String>, Vec<String>) = all
                    .into_iter()
                    .partition(|o| o.trim_start().starts_with("analyze."));
                let tag: Vec<String> = combo
                    .iter()
                    .map(|(k, v)| {
                        let short = k.rsplit('.').next().unwrap_or(k);
                        format!("{short}{v}")
                    })
                    .collect();
                let name = if tag.is_empty() {
                    g.name.clone()
                } else {
                    format!("{}-{}", g.name, tag.join("-"))
                };
                let label = format!("{name}-s{seed}").replace(
                    |c: char| !(c.is_ascii_alphanumeric() || "-_.".contains(c)),
                    "_",
                );
                let point = Point {
                    label,
                    group: g.name.clone(),
                    overrides,
                    analyze,
                    varied: combo.iter().cloned().collect(),
                    seed,
                };
                scene::load(&scene_path, &point.overrides)?;
                analyze_params(&point)?;
                points.push(point);
            }
        }
    }
    // The same scene (analysed the same way) reached from two groups is run once.
    let mut seen: Vec<(Scene, AnalyzeParams)> = Vec::new();
    let mut unique = Vec::new();
    let mut members = Vec::new();
    for p in points {
        let s = (scene::load(&scene_path, &p.overrides)?, analyze_params(&p)?);
        let k = match seen.iter().position(|x| *x == s) {
            Some(k) => k,
            None => {
                seen.push(s);
                unique.push(p.clone());
                unique.len() - 1
            }
        };
        members.push((p, k));
    }
    Ok(Sweep {
        scene: scene_path,
        scene_text: file.scene.clone(),
        points: unique,
        members,
        left_out: Vec::new(),
    })
}

impl Sweep {
    /// The sweep narrowed to the points whose label matches one of `patterns` (`*` stands
    /// for any run of characters, `?` for one; `speed-*` is a group, `*-s1` a seed), with the
    /// members that name them: each kept point is the same scene, seed and analysis as in the
    /// whole sweep, so it has the same stage keys and shares the store's work with it. A
    /// pattern that matches no point is an error naming it, `origin` (the sweep file) and the
    /// labels there are.
    pub fn only(self, patterns: &[String], origin: &str) -> Result<Sweep, SceneError> {
        if let Some(unmatched) = patterns
            .iter()
            .find(|pat| !self.points.iter().any(|p| glob_match(pat, &p.label)))
        {
            let labels: Vec<&str> = self.points.iter().map(|p| p.label.as_str()).collect();
            return Err(SceneError::Invalid {
                at: origin.to_string(),
                field: "--only".into(),
                value: unmatched.clone(),
                allowed: format!(
                    "a pattern (`*` any characters, `?` one) that matches one of its {} \
                     point labels: {}",
                    labels.len(),
                    labels.join(", ")
                ),
            });
        }
        let keep: Vec<bool> = self
            .points
            .iter()
            .map(|p| patterns.iter().any(|pat| glob_match(pat, &p.label)))
            .collect();
        let mut new_index = vec![usize::MAX; keep.len()];
        let (mut points, mut left_out) = (Vec::new(), self.left_out);
        for (k, p) in self.points.into_iter().enumerate() {
            if keep[k] {
                new_index[k] = points.len();
                points.push(p);
            } else {
                left_out.push(p);
            }
        }
        let members = self
            .members
            .into_iter()
            .filter(|(_, k)| keep[*k])
            .map(|(p, k)| (p, new_index[k]))
            .collect();
        Ok(Sweep {
            points,
            members,
            left_out,
            ..self
        })
    }
}

/// Whether `text` matches `pattern`, where `*` stands for any run of characters (none
/// included) and `?` for exactly one; every other character stands for itself.
pub fn glob_match(pattern: &str, text: &str) -> bool {
    let (p, t): (Vec<char>, Vec<char>) = (pattern.chars().collect(), text.chars().collect());
    // The classic two-pointer walk: on a mismatch, let the last `*` take one more character.
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < t.len() {
        if i < p.len() && (p[i] == '?' || p[i] == t[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// The analysis parameters of a point: the defaults with its `analyze.*` overrides applied.
/// Known keys: `analyze.snapshot_stride` (analyse every k-th stored state, k ≥ 1: a coarser
/// snapshot cadence without re-simulating) and `analyze.chain_frames` (0 turns the chain
/// analysis off).
pub fn analyze_params(p: &Point) -> Result<AnalyzeParams, SceneError> {
    let mut a = AnalyzeParams::default();
    for o in &p.analyze {
        let (k, v) = o.split_once('=').unwrap_or((o.as_str(), ""));
        let (k, v) = (k.trim(), v.trim());
        let bad = |allowed: &str| SceneError::Invalid {
            at: format!("sweep point {}", p.label),
            field: k.to_string(),
            value: v.to_string(),
            allowed: allowed.to_string(),
        };
        match k {
            "analyze.snapshot_stride" => {
                a.snapshot_stride = v
                    .parse::<u32>()
                    .ok()
                    .filter(|&s| s >= 1)
                    .ok_or_else(|| bad("an integer ≥ 1"))?;
            }
            "analyze.chain_frames" => {
                a.chain_frames = v.parse::<u32>().map_err(|_| bad("an integer ≥ 0"))?;
            }
            _ => {
                return Err(bad(
                    "a known analysis key: analyze.snapshot_stride, analyze.chain_frames",
                ));
            }
        }
    }
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::glob_match;

    #[test]
    fn glob_patterns_match_labels_as_a_shell_would() {
        let label = "speed-v00.0001-s1";
        for yes in [
            "speed-*",
            "*-s1",
            "speed-v00.0001-s?",
            "*",
            label,
            "s*1",
            "*0001*",
        ] {
            assert!(glob_match(yes, label), "{yes}");
        }
        for no in [
            "speed",
            "*-s2",
            "speed-v00.0001-s??",
            "base-*",
            "?",
            "",
            "s*2",
        ] {
            assert!(!glob_match(no, label), "{no}");
        }
        assert!(glob_match("", ""));
        assert!(glob_match("*", ""));
        assert!(glob_match("a*b*c", "aXbYbZc"));
        assert!(!glob_match("a*b*c", "aXbYbZ"));
    }
}
