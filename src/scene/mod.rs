//! Scenes: versioned TOML in SI units, validated once into the resolved [`Scene`].
//!
//! Every key has the paper's value as its default (Tables I–III, PHYSICS.md), so
//! `data/scenes/paper.toml` only has to state what it is. `--set section.key=value` overrides
//! any key before validation ([`load`]). Every error names the field, the value and what is
//! allowed ([`SceneError`]); nothing is written anywhere before a scene has validated.

mod locate;
mod raw;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use raw::RawScene;

use crate::physics::basal::BasalVariant;
use crate::physics::contact::Elastic;

/// The only scene-file version this build reads.
pub const SCENE_VERSION: i64 = 1;

/// The highest target packing fraction accepted: bidisperse frictionless disks jam near
/// φ ≈ 0.84, and the soft grains tolerate a little more (PHYSICS.md §6).
pub const PHI_MAX: f64 = 0.85;

/// Δt_ref of the regularized basal rule by default: the paper's step (§III), so that the rule
/// holds and creeps as the paper's code did at its Δt (DECISIONS.md D21).
pub const DEFAULT_REFERENCE_DT: f64 = 3.2e-6;

/// The largest Δt_ref accepted (s): beyond it the hold m v'/Δt_ref is below any Coulomb limit
/// of the paper's grains and the rule is Coulomb-stick in all but name.
pub const MAX_REFERENCE_DT: f64 = 1e-3;

/// A scene that cannot be used, with the field, the value and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// A value out of its range.
    #[error("scene {}field `{field}` = {value}: {allowed}", at_prefix(.at))]
    Invalid {
        /// Where it was written: `file:line:column`, `--set KEY=VALUE`, or empty if unknown.
        at: String,
        /// Dotted key, e.g. `basal.mu_static`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What would be accepted.
        allowed: String,
    },
    /// The file could not be read.
    #[error("scene file {path}: {reason}")]
    File {
        /// The path given.
        path: String,
        /// Why it failed.
        reason: String,
    },
    /// The TOML is malformed or has an unknown key.
    #[error("scene {origin}: field `{field}`: {reason}")]
    Syntax {
        /// Where: `file:line:column`, the file, or `--set KEY=VALUE`.
        origin: String,
        /// Dotted key path where the problem is (`.` if unknown).
        field: String,
        /// The parser's message.
        reason: String,
    },
}

fn at_prefix(at: &str) -> String {
    if at.is_empty() {
        String::new()
    } else {
        format!("{at}: ")
    }
}

/// A number as a reader wants it: `1e300`, not its 301 digits.
pub fn show_number(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn invalid(field: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        at: String::new(),
        field: field.to_string(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

/// One material (PHYSICS.md Table I).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Young's modulus (Pa).
    pub young: f64,
    /// Poisson ratio.
    pub poisson: f64,
    /// Density (kg/m³).
    pub density: f64,
}

impl Material {
    /// The elastic part.
    pub fn elastic(&self) -> Elastic {
        Elastic {
            young: self.young,
            poisson: self.poisson,
        }
    }
}

/// The interior of the cell, centred on the origin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Length along x (m).
    pub lx: f64,
    /// Length along y (m).
    pub ly: f64,
    /// Whether the four lateral walls exist.
    pub walls: bool,
}

/// One grain given explicitly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GrainInit {
    /// Position (m).
    pub x: [f64; 2],
    /// Velocity (m/s).
    pub v: [f64; 2],
    /// Angular velocity (rad/s).
    pub omega: f64,
    /// Diameter (m).
    pub diameter: f64,
    /// Thickness (m).
    pub thickness: f64,
    /// Steady applied in-plane force (N).
    pub applied_force: [f64; 2],
}

/// Where the grains come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum GrainSource {
    /// Packed by the `pack` stage, numbers from Eq. 5.
    Packed,
    /// Listed in the scene (TOML or CSV).
    Explicit(Vec<GrainInit>),
}

/// Grain sizes and source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grains {
    /// Small diameter d_s (m).
    pub small_diameter: f64,
    /// Large diameter d_l (m).
    pub large_diameter: f64,
    /// Thickness h (m).
    pub thickness: f64,
    /// Packed or explicit.
    pub source: GrainSource,
}

/// Effective mass used for grain–intruder contacts (PHYSICS.md §3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntruderMass {
    /// m* = m_g m_I/(m_g + m_I), what LIGGGHTS does for a `fix move` particle (default).
    Reduced,
    /// m* = m_g.
    Infinite,
}

/// The kinematic intruder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intruder {
    /// Diameter (m).
    pub diameter: f64,
    /// Thickness (m).
    pub thickness: f64,
    /// Start position (m).
    pub start: [f64; 2],
    /// Effective-mass convention.
    pub mass: IntruderMass,
}

impl Intruder {
    /// Mass ρ π r² h (kg).
    pub fn mass_kg(&self, material: &Material) -> f64 {
        let r = 0.5 * self.diameter;
        material.density * std::f64::consts::PI * r * r * self.thickness
    }
}

/// Restitution and friction of one pair class (PHYSICS.md Table II).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairCoefficients {
    /// Restitution e ∈ (0, 1].
    pub restitution: f64,
    /// Coulomb friction μ ≥ 0.
    pub friction: f64,
}

/// Contact coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Grain–grain.
    pub grain_grain: PairCoefficients,
    /// Grain–intruder.
    pub grain_intruder: PairCoefficients,
    /// Grain–lateral wall.
    pub grain_wall: PairCoefficients,
    /// LIGGGHTS `limitForce`.
    pub limit_force: bool,
}

/// Basal friction (PHYSICS.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Basal {
    /// Whether basal friction acts during the traverse.
    pub enabled: bool,
    /// Which reading of the rule.
    pub variant: BasalVariant,
    /// Table III factor s (1.0 = 100 %).
    pub scale: f64,
    /// μ_d,g at 100 %.
    pub mu_dynamic: f64,
    /// μ_s,g at 100 %.
    pub mu_static: f64,
    /// μ_iw at 100 %.
    pub mu_intruder: f64,
    /// v' (m/s).
    pub v_threshold: f64,
    /// Whether `scale` also multiplies the lateral-wall μ_gw (§9 item 6).
    pub scale_lateral_walls: bool,
    /// |g| (m/s²).
    pub gravity: f64,
}

/// How the insertion square is brought to the cell's size (DECISIONS.md D3, D20).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Compression {
    /// The four walls move in and push the grains: a grain moves only once the layer piled
    /// up in front of a wall reaches it, so below jamming the core keeps its insertion φ.
    Walls,
    /// The space is compressed: every grain's position is rescaled with the walls each step
    /// (an affine remap, like LIGGGHTS `fix deform … remap x`), so φ rises everywhere at once.
    Affine,
}

/// Packing protocol (PHYSICS.md §6.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pack {
    /// How the insertion square is compressed to the cell.
    pub compression: Compression,
    /// Target φ (Eq. 5).
    pub phi: f64,
    /// φ of the random insertion.
    pub phi_initial: f64,
    /// Wall speed v_c (m/s).
    pub wall_speed: f64,
    /// Viscous drag rate c_v during compression (1/s).
    pub viscous_damping: f64,
    /// Factor on μ_gg and μ_gw during compression.
    pub compress_friction: f64,
    /// Longest relaxation (s).
    pub relax_max_time: f64,
    /// Time step (s).
    pub dt: f64,
    /// Checkpoint interval (simulated s).
    pub checkpoint_interval: f64,
}

/// The intruder run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Traverse {
    /// V0 (m/s).
    pub v0: f64,
    /// Distance (m).
    pub distance: f64,
    /// Time-series cadence (s).
    pub series_interval: f64,
    /// Checkpoint cadence (s).
    pub checkpoint_interval: f64,
    /// Snapshot cadence (s).
    pub snapshot_interval: f64,
}

/// Time integration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Integration {
    /// Δt (s).
    pub dt: f64,
    /// Verlet skin (m). A performance knob only: it never changes a result.
    pub skin: f64,
    /// Accept a Δt above the stability estimate (the run then watches for instability).
    pub allow_unstable_dt: bool,
}

impl Integration {
    /// The default Verlet skin (m): 0.3 mm lists 16 k pairs for the 8.7 k contacts of the
    /// paper's packing and ran 43 ns per particle-step on 1 thread, against 19 k pairs and
    /// 50 ns at 1 mm (`dragnet bench`, DECISIONS.md D9).
    pub const DEFAULT_SKIN: f64 = 3e-4;
}

/// A validated scene: every value present, in range and consistent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Seed of the random insertion.
    pub seed: u64,
    /// The cell, or `None` for an unbounded plate.
    pub cell: Option<Cell>,
    /// Grain material.
    pub grain_material: Material,
    /// Intruder material.
    pub intruder_material: Material,
    /// Wall material.
    pub wall_material: Material,
    /// Grains.
    pub grains: Grains,
    /// The intruder, if any.
    pub intruder: Option<Intruder>,
    /// Contact coefficients.
    pub contact: Contact,
    /// Basal friction.
    pub basal: Basal,
    /// Packing protocol.
    pub pack: Pack,
    /// Traverse.
    pub traverse: Traverse,
    /// Integration.
    pub integration: Integration,
}

/// Reads a scene file, applies `--set` overrides and validates it.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::File {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    from_str(&text, &path.display().to_string(), &base, overrides)
}

/// Parses scene text (`origin` names it in errors; CSV paths are relative to `base_dir`).
pub fn from_str(
    text: &str,
    origin: &str,
    base_dir: &Path,
    overrides: &[String],
) -> Result<Scene, SceneError> {
    // Where a key was written: the `--set` that gives it, else its line in the file.
    let place = |field: &str| -> String {
        if let Some(o) = locate::find_override(overrides, field) {
            format!("--set {o}")
        } else if let Some((line, col)) = locate::find_key(text, field) {
            format!("{origin}:{line}:{col}")
        } else {
            origin.to_string()
        }
    };
    if text
        .lines()
        .all(|l| l.trim().is_empty() || l.trim_start().starts_with('#'))
    {
        return Err(SceneError::Syntax {
            origin: origin.to_string(),
            field: ".".into(),
            reason: "the scene is empty; a scene file needs at least `version = 1` \
                     (data/scenes/paper.toml writes out every key)"
                .into(),
        });
    }
    let mut table: toml::Table = toml::from_str(text).map_err(|e| {
        let (at, near, key, table) = match e.span() {
            Some(span) => {
                let (line, col) = locate::line_col(text, span.start);
                let near: String = text
                    .get(span.start..span.end.min(text.len()))
                    .unwrap_or("")
                    .chars()
                    .take(40)
                    .collect();
                // The key of the line the error is on, when the error lies in its value.
                let key = text.lines().nth(line - 1).and_then(|l| {
                    let (k, _) = l.split_once('=')?;
                    let k = k.trim();
                    let plain = !k.is_empty() && !k.starts_with('[') && !k.contains(' ');
                    (plain && col > l.find('=')?).then(|| k.to_string())
                });
                let table = locate::table_at(text, line);
                (format!("{origin}:{line}:{col}"), near, key, table)
            }
            None => (origin.to_string(), String::new(), None, String::new()),
        };
        let near = near.trim();
        let mut reason = e.message().trim().to_string();
        // A key-like span (a duplicate key, say) names the field; so does the key of a value.
        let is_key = near.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
            && near
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        let key = key.or_else(|| is_key.then(|| near.to_string()));
        // On a `[table]` line the key is the table's own name, not a key inside the last one.
        let on_header = e.span().is_some_and(|sp| {
            let (line, _) = locate::line_col(text, sp.start);
            text.lines()
                .nth(line - 1)
                .is_some_and(|l| l.trim_start().starts_with('['))
        });
        let table = if on_header { String::new() } else { table };
        let field = match (key, table.is_empty()) {
            (Some(k), true) => k,
            (Some(k), false) => format!("{table}.{k}"),
            (None, true) => ".".to_string(),
            (None, false) => table,
        };
        if !near.is_empty() && !is_key && !reason.contains(near) {
            reason.push_str(&format!(" (at `{near}`)"));
        }
        SceneError::Syntax {
            origin: at,
            field,
            reason,
        }
    })?;
    for o in overrides {
        apply_override(&mut table, o).map_err(|e| match e {
            SceneError::Invalid {
                field,
                value,
                allowed,
                ..
            } => SceneError::Invalid {
                at: format!("--set {o}"),
                field,
                value,
                allowed,
            },
            other => other,
        })?;
    }
    let raw: RawScene = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(
        |e: serde_path_to_error::Error<toml::de::Error>| {
            let field = e.path().to_string();
            let mut reason = e.inner().message().trim().to_string();
            if let Some(s) = locate::suggestion(&reason) {
                reason.push_str(&format!("; did you mean `{s}`?"));
            }
            SceneError::Syntax {
                origin: place(&field),
                field,
                reason,
            }
        },
    )?;
    resolve(raw, base_dir).map_err(|e| match e {
        SceneError::Invalid {
            at,
            field,
            value,
            allowed,
        } if at.is_empty() => SceneError::Invalid {
            at: place(&field),
            field,
            value,
            allowed,
        },
        other => other,
    })
}

/// Applies one `section.key=value` override. The value is read as a TOML value (number, bool,
/// string, array); anything that is not valid TOML is taken as a string.
fn apply_override(table: &mut toml::Table, item: &str) -> Result<(), SceneError> {
    let Some((key, value)) = item.split_once('=') else {
        return Err(invalid(
            "--set",
            item,
            "expected section.key=value, e.g. pack.phi=0.80",
        ));
    };
    let key = key.trim();
    let value_text = value.trim();
    let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value_text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value_text.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(invalid("--set", item, "the key must be section.key"));
    }
    let mut cursor = table;
    for part in &parts[..parts.len() - 1] {
        let entry = cursor
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cursor = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(invalid(
                    key,
                    value_text,
                    format!("`{part}` is a value, not a section"),
                ));
            }
        };
    }
    cursor.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// Checks `value` with `ok` and returns it, or an error naming `field` and `allowed`.
fn check(field: &str, value: f64, ok: bool, allowed: &str) -> Result<f64, SceneError> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(invalid(field, show_number(value), allowed))
    }
}

fn positive(field: &str, value: f64) -> Result<f64, SceneError> {
    check(field, value, value > 0.0, "must be a finite number > 0")
}

fn material(
    field: &str,
    raw: Option<raw::RawMaterial>,
    default: Material,
) -> Result<Material, SceneError> {
    let raw = raw.unwrap_or_default();
    let young = raw.young.unwrap_or(default.young);
    let poisson = raw.poisson.unwrap_or(default.poisson);
    let density = raw.density.unwrap_or(default.density);
    Ok(Material {
        young: check(
            &format!("{field}.young"),
            young,
            (1e3..=1e13).contains(&young),
            "allowed 1e3 ≤ E ≤ 1e13 Pa",
        )?,
        poisson: check(
            &format!("{field}.poisson"),
            poisson,
            (0.0..=0.5).contains(&poisson),
            "allowed 0 ≤ ν ≤ 0.5",
        )?,
        density: positive(&format!("{field}.density"), density)?,
    })
}

fn pair(
    field: &str,
    raw: Option<raw::RawPair>,
    default: PairCoefficients,
) -> Result<PairCoefficients, SceneError> {
    let raw = raw.unwrap_or_default();
    let e = raw.restitution.unwrap_or(default.restitution);
    let mu = raw.friction.unwrap_or(default.friction);
    Ok(PairCoefficients {
        restitution: check(
            &format!("{field}.restitution"),
            e,
            e > 0.0 && e <= 1.0,
            "allowed 0 < e ≤ 1",
        )?,
        friction: check(
            &format!("{field}.friction"),
            mu,
            (0.0..=100.0).contains(&mu),
            "allowed 0 ≤ μ ≤ 100",
        )?,
    })
}

/// The paper's materials (Table I).
pub mod defaults {
    use super::*;
    /// Polyurethane grains.
    pub const GRAIN: Material = Material {
        young: 4.14e6,
        poisson: 0.5,
        density: 1280.0,
    };
    /// Steel intruder, E reduced 100× as in the paper (§III).
    pub const INTRUDER: Material = Material {
        young: 1.96e9,
        poisson: 0.29,
        density: 7800.0,
    };
    /// Glass walls.
    pub const WALL: Material = Material {
        young: 0.64e11,
        poisson: 0.23,
        density: 2500.0,
    };
}

/// Grain numbers of Eq. (5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GrainCounts {
    /// N_s.
    pub small: u32,
    /// N_l.
    pub large: u32,
}

/// N_s and N_l for the target φ (paper Eq. 5): equal areas of small and large grains,
/// φ = (π/4)(N_s d_s² + N_l d_l²)/(Lx Ly − (π/4) d_int²). N_l is rounded first and N_s then
/// chosen to hit φ best, which reproduces PHYSICS.md §6.1 for φ = 0.76 … 0.83.
pub fn grain_counts(scene: &Scene) -> GrainCounts {
    let Some(cell) = scene.cell else {
        return GrainCounts { small: 0, large: 0 };
    };
    let quarter_pi = std::f64::consts::FRAC_PI_4;
    let a_int = scene
        .intruder
        .map_or(0.0, |i| quarter_pi * i.diameter * i.diameter);
    let free = cell.lx * cell.ly - a_int;
    let target = scene.pack.phi * free;
    let a_s = quarter_pi * scene.grains.small_diameter.powi(2);
    let a_l = quarter_pi * scene.grains.large_diameter.powi(2);
    let large = (0.5 * target / a_l).round().max(0.0);
    let small = ((target - large * a_l) / a_s).round().max(0.0);
    GrainCounts {
        small: small as u32,
        large: large as u32,
    }
}

/// Validates a raw scene. `base_dir` resolves a grain CSV path.
pub fn resolve(raw: RawScene, base_dir: &Path) -> Result<Scene, SceneError> {
    let version = raw.version.unwrap_or(SCENE_VERSION);
    if version != SCENE_VERSION {
        return Err(invalid(
            "version",
            version,
            format!("this build reads version {SCENE_VERSION}"),
        ));
    }
    let seed = raw.seed.unwrap_or(1);
    if seed < 0 {
        return Err(invalid("seed", seed, "allowed 0 ≤ seed < 2^63"));
    }

    let grain_material = material(
        "materials.grain",
        raw.materials.as_ref().and_then(|m| m.grain.clone()),
        defaults::GRAIN,
    )?;
    let intruder_material = material(
        "materials.intruder",
        raw.materials.as_ref().and_then(|m| m.intruder.clone()),
        defaults::INTRUDER,
    )?;
    let wall_material = material(
        "materials.wall",
        raw.materials.as_ref().and_then(|m| m.wall.clone()),
        defaults::WALL,
    )?;

    let cell = match raw.cell {
        None => Some(Cell {
            lx: 0.4,
            ly: 0.4,
            walls: true,
        }),
        Some(c) => {
            let walls = c.walls.unwrap_or(true);
            let lx = c.lx.unwrap_or(0.4);
            let ly = c.ly.unwrap_or(0.4);
            check(
                "cell.lx",
                lx,
                lx > 0.0 && lx <= 100.0,
                "allowed 0 < lx ≤ 100 m",
            )?;
            check(
                "cell.ly",
                ly,
                ly > 0.0 && ly <= 100.0,
                "allowed 0 < ly ≤ 100 m",
            )?;
            Some(Cell { lx, ly, walls })
        }
    };

    let rg = raw.grains.unwrap_or_default();
    let small_diameter = positive("grains.small_diameter", rg.small_diameter.unwrap_or(0.004))?;
    let large_diameter = rg.large_diameter.unwrap_or(0.005);
    check(
        "grains.large_diameter",
        large_diameter,
        large_diameter >= small_diameter,
        &format!("must be ≥ grains.small_diameter = {small_diameter}"),
    )?;
    let thickness = positive("grains.thickness", rg.thickness.unwrap_or(0.0032))?;
    let mut explicit: Option<Vec<GrainInit>> = None;
    if let Some(list) = rg.list {
        explicit = Some(
            list.iter()
                .enumerate()
                .map(|(k, g)| {
                    grain_init(&format!("grains.list[{k}]"), g, small_diameter, thickness)
                })
                .collect::<Result<_, _>>()?,
        );
    }
    if let Some(csv) = rg.csv {
        if explicit.is_some() {
            return Err(invalid(
                "grains.csv",
                &csv,
                "give either grains.list or grains.csv, not both",
            ));
        }
        explicit = Some(read_grain_csv(
            &base_dir.join(&csv),
            small_diameter,
            thickness,
        )?);
    }
    let source = match explicit {
        Some(list) => GrainSource::Explicit(list),
        None => GrainSource::Packed,
    };

    let ri = raw.intruder.unwrap_or_default();
    let intruder = if ri.present.unwrap_or(true) {
        let diameter = positive("intruder.diameter", ri.diameter.unwrap_or(0.016))?;
        let thickness = positive("intruder.thickness", ri.thickness.unwrap_or(0.0036))?;
        let start = [ri.x0.unwrap_or(-0.160), ri.y0.unwrap_or(0.0)];
        check("intruder.x0", start[0], true, "must be finite")?;
        check("intruder.y0", start[1], true, "must be finite")?;
        let mass = match ri.mass.as_deref().unwrap_or("reduced") {
            "reduced" => IntruderMass::Reduced,
            "infinite" => IntruderMass::Infinite,
            other => {
                return Err(invalid(
                    "intruder.mass",
                    other,
                    "allowed `reduced` or `infinite`",
                ));
            }
        };
        Some(Intruder {
            diameter,
            thickness,
            start,
            mass,
        })
    } else {
        None
    };

    let rc = raw.contact.unwrap_or_default();
    let contact = Contact {
        grain_grain: pair(
            "contact.grain_grain",
            rc.grain_grain,
            PairCoefficients {
                restitution: 0.3,
                friction: 1.2,
            },
        )?,
        grain_intruder: pair(
            "contact.grain_intruder",
            rc.grain_intruder,
            PairCoefficients {
                restitution: 0.7,
                friction: 1.8,
            },
        )?,
        grain_wall: pair(
            "contact.grain_wall",
            rc.grain_wall,
            PairCoefficients {
                restitution: 0.7,
                friction: 0.4,
            },
        )?,
        limit_force: rc.limit_force.unwrap_or(false),
    };

    let rb = raw.basal.unwrap_or_default();
    // Δt_ref is a parameter of the regularized rule only: the other rules ignore it, and it
    // enters no other rule's canonical scene (so their artefact ids do not depend on it).
    let reference_dt = check(
        "basal.reference_dt",
        rb.reference_dt.unwrap_or(DEFAULT_REFERENCE_DT),
        rb.reference_dt
            .is_none_or(|v| v > 0.0 && v <= MAX_REFERENCE_DT),
        "allowed 0 < reference_dt ≤ 1e-3 s (the paper's Δt, 3.2e-6 s, reproduces its rule)",
    )?;
    let variant = match rb.variant.as_deref().unwrap_or("regularized") {
        "regularized" => BasalVariant::Regularized { reference_dt },
        "coulomb-stick" => BasalVariant::CoulombStick,
        "literal" => BasalVariant::Literal,
        other => {
            return Err(invalid(
                "basal.variant",
                other,
                "allowed `regularized`, `coulomb-stick` or `literal`",
            ));
        }
    };
    let nonneg =
        |field: &str, v: f64| check(field, v, (0.0..=100.0).contains(&v), "allowed 0 ≤ μ ≤ 100");
    let basal = Basal {
        enabled: rb.enabled.unwrap_or(true),
        variant,
        scale: {
            let s = rb.scale.unwrap_or(1.0);
            check(
                "basal.scale",
                s,
                s > 0.0 && s <= 10.0,
                "allowed 0 < scale ≤ 10 (1.0 = 100 %)",
            )?
        },
        mu_dynamic: nonneg("basal.mu_dynamic", rb.mu_dynamic.unwrap_or(0.4))?,
        mu_static: nonneg("basal.mu_static", rb.mu_static.unwrap_or(0.7))?,
        mu_intruder: nonneg("basal.mu_intruder", rb.mu_intruder.unwrap_or(0.7))?,
        v_threshold: positive("basal.v_threshold", rb.v_threshold.unwrap_or(5e-4))?,
        scale_lateral_walls: rb.scale_lateral_walls.unwrap_or(false),
        gravity: positive("basal.gravity", rb.gravity.unwrap_or(9.81))?,
    };
    if basal.mu_static < basal.mu_dynamic {
        return Err(invalid(
            "basal.mu_static",
            basal.mu_static,
            format!("must be ≥ basal.mu_dynamic = {}", basal.mu_dynamic),
        ));
    }

    let rp = raw.pack.unwrap_or_default();
    let phi = rp.phi.unwrap_or(0.76);
    check(
        "pack.phi",
        phi,
        phi > 0.0 && phi <= PHI_MAX,
        &format!("cannot be packed: allowed 0 < φ ≤ {PHI_MAX} (bidisperse disks jam near 0.84)"),
    )?;
    let phi_initial = rp.phi_initial.unwrap_or(0.40);
    check(
        "pack.phi_initial",
        phi_initial,
        phi_initial > 0.0 && phi_initial <= 0.5 && phi_initial <= phi,
        &format!("allowed 0 < φ0 ≤ min(0.5, pack.phi = {phi}): random insertion fails above 0.5"),
    )?;
    let compression = match rp.compression.as_deref().unwrap_or("affine") {
        "walls" => Compression::Walls,
        "affine" => Compression::Affine,
        other => {
            return Err(invalid(
                "pack.compression",
                other,
                "allowed `walls` or `affine`",
            ));
        }
    };
    let pack = Pack {
        compression,
        phi,
        phi_initial,
        wall_speed: positive("pack.wall_speed", rp.wall_speed.unwrap_or(0.02))?,
        viscous_damping: {
            let c = rp.viscous_damping.unwrap_or(5.0);
            check("pack.viscous_damping", c, c >= 0.0, "must be ≥ 0 (1/s)")?
        },
        compress_friction: {
            let c = rp.compress_friction.unwrap_or(1.0);
            check(
                "pack.compress_friction",
                c,
                (0.0..=1.0).contains(&c),
                "allowed 0 ≤ factor ≤ 1",
            )?
        },
        relax_max_time: positive("pack.relax_max_time", rp.relax_max_time.unwrap_or(2.0))?,
        dt: positive("pack.dt", rp.dt.unwrap_or(1e-5))?,
        checkpoint_interval: positive(
            "pack.checkpoint_interval",
            rp.checkpoint_interval.unwrap_or(0.25),
        )?,
    };

    let rt = raw.traverse.unwrap_or_default();
    let traverse = Traverse {
        v0: {
            let v = rt.v0.unwrap_or(2.7e-3);
            check(
                "traverse.v0",
                v,
                v > 0.0 && v <= 10.0,
                "allowed 0 < V0 ≤ 10 m/s",
            )?
        },
        // A duration is a distance at V0: the run's length in steps is distance/(V0 Δt)
        // either way, and the scene (hence every id) keeps one field for it.
        distance: match (rt.distance, rt.duration) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "traverse.duration",
                    show_number(rt.duration.unwrap_or(0.0)),
                    "give traverse.distance or traverse.duration, not both",
                ));
            }
            (None, Some(t)) => positive("traverse.duration", t)? * rt.v0.unwrap_or(2.7e-3).abs(),
            (d, None) => positive("traverse.distance", d.unwrap_or(0.320))?,
        },
        series_interval: positive(
            "traverse.series_interval",
            rt.series_interval.unwrap_or(0.01),
        )?,
        checkpoint_interval: positive(
            "traverse.checkpoint_interval",
            rt.checkpoint_interval.unwrap_or(1.0),
        )?,
        snapshot_interval: positive(
            "traverse.snapshot_interval",
            rt.snapshot_interval.unwrap_or(0.1),
        )?,
    };

    let ri = raw.integration.unwrap_or_default();
    let integration = Integration {
        dt: positive("integration.dt", ri.dt.unwrap_or(3.2e-6))?,
        skin: positive(
            "integration.skin",
            ri.skin.unwrap_or(Integration::DEFAULT_SKIN),
        )?,
        allow_unstable_dt: ri.allow_unstable_dt.unwrap_or(false),
    };
    // Resource bounds: checked here, before any allocation that scales with the scene, and
    // kept out of the resolved scene (they change no result, so no artefact id).
    let max_grains = check(
        "integration.max_grains",
        ri.max_grains.unwrap_or(DEFAULT_MAX_GRAINS),
        ri.max_grains.is_none_or(|v| v >= 1.0),
        "allowed ≥ 1",
    )?;
    let max_steps = check(
        "integration.max_steps",
        ri.max_steps.unwrap_or(DEFAULT_MAX_STEPS),
        ri.max_steps.is_none_or(|v| v >= 1.0),
        "allowed ≥ 1",
    )?;

    let scene = Scene {
        seed: seed as u64,
        cell,
        grain_material,
        intruder_material,
        wall_material,
        grains: Grains {
            small_diameter,
            large_diameter,
            thickness,
            source,
        },
        intruder,
        contact,
        basal,
        pack,
        traverse,
        integration,
    };
    check_consistency(&scene)?;
    check_resources(&scene, max_grains, max_steps)?;
    Ok(scene)
}

/// Grains above which a scene is refused unless `integration.max_grains` allows it: 10⁶ grains
/// need ≈ 1 GB and ≈ 30 ms per step on this project's 2-core reference machine.
pub const DEFAULT_MAX_GRAINS: f64 = 1e6;
/// Steps of one stage above which a scene is refused unless `integration.max_steps` allows it
/// (the paper's slowest point, V0 = 0.1 mm/s at Δt = 3.2 µs, is 10⁹ steps).
pub const DEFAULT_MAX_STEPS: f64 = 1e10;
/// Bytes per grain of a running stage (engine arrays, neighbour lists, one checkpoint in
/// flight), rounded up from the measured 24.5 MB peak for 7 925 grains.
const BYTES_PER_GRAIN: f64 = 3100.0;
/// Cost of one grain-step (s) for the estimate: the measured 28.5 ns on 2 threads, rounded.
const SECONDS_PER_GRAIN_STEP: f64 = 30e-9;

/// A resource refusal: placed as the estimate, not at a line (no single key causes it).
fn resource(field: &str, value: String, allowed: String) -> SceneError {
    SceneError::Invalid {
        at: "resource estimate".into(),
        field: field.into(),
        value,
        allowed,
    }
}

/// Refuses a scene whose grain count or step count is above its bound, with the estimate of
/// memory and time that a user needs to decide whether to raise the bound.
fn check_resources(scene: &Scene, max_grains: f64, max_steps: f64) -> Result<(), SceneError> {
    let grains = match &scene.grains.source {
        GrainSource::Packed => {
            let c = grain_counts(scene);
            c.small as f64 + c.large as f64
        }
        GrainSource::Explicit(list) => list.len() as f64,
    };
    let steps = scene.traverse.distance / (scene.traverse.v0 * scene.integration.dt);
    // The pack stage: the walls travel from the insertion square, L √(φ/φ0) wide, to the
    // cell at wall_speed (either protocol), then at most relax_max_time of relaxation.
    let pack_steps = match (&scene.grains.source, scene.cell) {
        (GrainSource::Packed, Some(c)) => {
            let travel =
                0.5 * c.lx.max(c.ly) * ((scene.pack.phi / scene.pack.phi_initial).sqrt() - 1.0);
            (travel.max(0.0) / scene.pack.wall_speed + scene.pack.relax_max_time) / scene.pack.dt
        }
        _ => 0.0,
    };
    let approx = |v: f64| {
        if v < 1e6 {
            format!("{v:.0}")
        } else {
            format!("{v:.2e}")
        }
    };
    let estimate = |steps: f64| {
        let hours = grains * steps * SECONDS_PER_GRAIN_STEP / 3600.0;
        format!(
            "{} grains, ≈ {} of memory, {} steps, ≈ {} h at 30 ns per grain-step",
            approx(grains),
            if grains * BYTES_PER_GRAIN >= 1e9 {
                format!("{:.1} GB", grains * BYTES_PER_GRAIN / 1e9)
            } else {
                format!("{:.0} MB", grains * BYTES_PER_GRAIN / 1e6)
            },
            approx(steps),
            approx(hours)
        )
    };
    if grains > max_grains {
        return Err(resource(
            "integration.max_grains",
            show_number(max_grains),
            format!(
                "the scene would hold {}; set integration.max_grains to at least {} to run it",
                estimate(steps),
                approx(grains)
            ),
        ));
    }
    if pack_steps > max_steps {
        return Err(resource(
            "integration.max_steps",
            show_number(max_steps),
            format!(
                "packing would take {} (compression at pack.wall_speed, then up to \
                 pack.relax_max_time); set integration.max_steps to at least {} to run it",
                estimate(pack_steps),
                approx(pack_steps.ceil())
            ),
        ));
    }
    if steps > max_steps {
        return Err(resource(
            "integration.max_steps",
            show_number(max_steps),
            format!(
                "the traverse would take {}; set integration.max_steps to at least {} to run it",
                estimate(steps),
                approx(steps.ceil())
            ),
        ));
    }
    Ok(())
}

fn grain_init(
    field: &str,
    g: &raw::RawGrain,
    small_diameter: f64,
    thickness: f64,
) -> Result<GrainInit, SceneError> {
    let f = |name: &str, v: f64| check(&format!("{field}.{name}"), v, true, "must be finite");
    Ok(GrainInit {
        x: [f("x", g.x)?, f("y", g.y)?],
        v: [f("vx", g.vx.unwrap_or(0.0))?, f("vy", g.vy.unwrap_or(0.0))?],
        omega: f("omega", g.omega.unwrap_or(0.0))?,
        diameter: positive(
            &format!("{field}.diameter"),
            g.diameter.unwrap_or(small_diameter),
        )?,
        thickness: positive(
            &format!("{field}.thickness"),
            g.thickness.unwrap_or(thickness),
        )?,
        applied_force: [f("fx", g.fx.unwrap_or(0.0))?, f("fy", g.fy.unwrap_or(0.0))?],
    })
}

/// Reads grains from CSV: a header naming columns among x, y, vx, vy, omega, diameter,
/// thickness, fx, fy (x and y required).
fn read_grain_csv(
    path: &PathBuf,
    small_diameter: f64,
    thickness: f64,
) -> Result<Vec<GrainInit>, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::File {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    const KNOWN: [&str; 9] = [
        "x",
        "y",
        "vx",
        "vy",
        "omega",
        "diameter",
        "thickness",
        "fx",
        "fy",
    ];
    for h in &header {
        if !KNOWN.contains(&h.as_str()) {
            return Err(invalid(
                "grains.csv",
                h,
                format!("unknown column; allowed {}", KNOWN.join(", ")),
            ));
        }
    }
    if !header.iter().any(|h| h == "x") || !header.iter().any(|h| h == "y") {
        return Err(invalid(
            "grains.csv",
            header.join(","),
            "the header must name columns x and y",
        ));
    }
    let mut out = Vec::new();
    for (row, line) in lines.enumerate() {
        let mut g = raw::RawGrain::default();
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            return Err(invalid(
                &format!("grains.csv row {}", row + 1),
                line,
                format!("expected {} columns", header.len()),
            ));
        }
        for (h, c) in header.iter().zip(cells) {
            let v: f64 = c.trim().parse().map_err(|_| {
                invalid(
                    &format!("grains.csv row {} column {h}", row + 1),
                    c,
                    "must be a number",
                )
            })?;
            match h.as_str() {
                "x" => g.x = v,
                "y" => g.y = v,
                "vx" => g.vx = Some(v),
                "vy" => g.vy = Some(v),
                "omega" => g.omega = Some(v),
                "diameter" => g.diameter = Some(v),
                "thickness" => g.thickness = Some(v),
                "fx" => g.fx = Some(v),
                _ => g.fy = Some(v),
            }
        }
        out.push(grain_init(
            &format!("grains.csv row {}", row + 1),
            &g,
            small_diameter,
            thickness,
        )?);
    }
    Ok(out)
}

/// Cross-field checks: the intruder's path inside the cell, a packable scene, the time steps
/// within the stability estimate.
fn check_consistency(scene: &Scene) -> Result<(), SceneError> {
    if let (Some(cell), Some(intr)) = (scene.cell, scene.intruder) {
        let r = 0.5 * intr.diameter;
        let [x0, y0] = intr.start;
        if x0.abs() + r > 0.5 * cell.lx || y0.abs() + r > 0.5 * cell.ly {
            return Err(invalid(
                "intruder.x0",
                format!("({x0}, {y0})"),
                format!(
                    "the intruder (radius {r}) must start inside the {} × {} m cell",
                    cell.lx, cell.ly
                ),
            ));
        }
        let x_end = x0 + scene.traverse.distance;
        if x_end + r > 0.5 * cell.lx {
            return Err(invalid(
                "traverse.distance",
                scene.traverse.distance,
                format!(
                    "the intruder would end at x = {x_end} m, past the wall at {} m",
                    0.5 * cell.lx
                ),
            ));
        }
    }
    if scene.grains.source == GrainSource::Packed {
        let Some(cell) = scene.cell.filter(|c| c.walls) else {
            return Err(invalid(
                "cell.walls",
                "false",
                "packing by compression needs the walls (or list the grains explicitly)",
            ));
        };
        let counts = grain_counts(scene);
        if counts.small + counts.large == 0 {
            return Err(invalid(
                "pack.phi",
                scene.pack.phi,
                format!("gives no grains in a {} × {} m cell", cell.lx, cell.ly),
            ));
        }
    }
    let limit = crate::physics::stability::critical_dt(scene);
    if !scene.integration.allow_unstable_dt {
        for (field, dt) in [
            ("integration.dt", scene.integration.dt),
            ("pack.dt", scene.pack.dt),
        ] {
            if dt > limit {
                return Err(invalid(
                    field,
                    dt,
                    format!(
                        "above the stability estimate {limit:.3e} s for these contacts \
                         (PHYSICS.md §5.3, DECISIONS.md D15); use a smaller step, or set \
                         integration.allow_unstable_dt = true to run at your own risk"
                    ),
                ));
            }
        }
    }
    Ok(())
}
