//! The scene file as written: every key optional except where the paper gives no default, every
//! unknown key an error. [`super::resolve()`] turns this into the validated [`super::Scene`].

use serde::Deserialize;

/// A scene file (`version = 1`).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    /// Format version of the scene file; must be 1.
    pub version: Option<i64>,
    /// Seed of the random insertion.
    pub seed: Option<i64>,
    /// The cell and its walls.
    pub cell: Option<RawCell>,
    /// Materials of the grains, the intruder and the walls.
    pub materials: Option<RawMaterials>,
    /// Grain sizes or an explicit list of grains.
    pub grains: Option<RawGrains>,
    /// The kinematic intruder.
    pub intruder: Option<RawIntruder>,
    /// Contact coefficients per pair class.
    pub contact: Option<RawContact>,
    /// Basal friction.
    pub basal: Option<RawBasal>,
    /// Packing protocol.
    pub pack: Option<RawPack>,
    /// Intruder traverse.
    pub traverse: Option<RawTraverse>,
    /// Time integration.
    pub integration: Option<RawIntegration>,
}

/// `[cell]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawCell {
    /// Interior length along x (m).
    pub lx: Option<f64>,
    /// Interior length along y (m).
    pub ly: Option<f64>,
    /// Whether the four lateral walls exist.
    pub walls: Option<bool>,
}

/// `[materials]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawMaterials {
    /// Grain material.
    pub grain: Option<RawMaterial>,
    /// Intruder material.
    pub intruder: Option<RawMaterial>,
    /// Wall material.
    pub wall: Option<RawMaterial>,
}

/// One material.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    /// Young's modulus (Pa).
    pub young: Option<f64>,
    /// Poisson ratio.
    pub poisson: Option<f64>,
    /// Density (kg/m³).
    pub density: Option<f64>,
}

/// `[grains]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawGrains {
    /// Diameter of the small grains (m).
    pub small_diameter: Option<f64>,
    /// Diameter of the large grains (m).
    pub large_diameter: Option<f64>,
    /// Disk thickness h (m).
    pub thickness: Option<f64>,
    /// Grains listed in the scene instead of packed.
    pub list: Option<Vec<RawGrain>>,
    /// A CSV file of grains (columns `x`, `y` and any of `vx`, `vy`, `omega`, `diameter`,
    /// `thickness`, `fx`, `fy`), relative to
    /// the scene file.
    pub csv: Option<String>,
}

/// One explicitly listed grain.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawGrain {
    /// Position x (m).
    pub x: f64,
    /// Position y (m).
    pub y: f64,
    /// Velocity x (m/s).
    pub vx: Option<f64>,
    /// Velocity y (m/s).
    pub vy: Option<f64>,
    /// Angular velocity (rad/s).
    pub omega: Option<f64>,
    /// Diameter (m); default the small diameter.
    pub diameter: Option<f64>,
    /// Thickness (m); default the grain thickness.
    pub thickness: Option<f64>,
    /// Steady applied force x (N), for tests of the basal law.
    pub fx: Option<f64>,
    /// Steady applied force y (N).
    pub fy: Option<f64>,
}

/// `[intruder]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawIntruder {
    /// Whether the scene has an intruder.
    pub present: Option<bool>,
    /// Diameter (m).
    pub diameter: Option<f64>,
    /// Thickness (m).
    pub thickness: Option<f64>,
    /// Start position x (m).
    pub x0: Option<f64>,
    /// Start position y (m).
    pub y0: Option<f64>,
    /// `reduced` (LIGGGHTS `fix move`, default) or `infinite` effective mass.
    pub mass: Option<String>,
}

/// `[contact]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    /// Grain–grain coefficients.
    pub grain_grain: Option<RawPair>,
    /// Grain–intruder coefficients.
    pub grain_intruder: Option<RawPair>,
    /// Grain–wall coefficients.
    pub grain_wall: Option<RawPair>,
    /// LIGGGHTS `limitForce`.
    pub limit_force: Option<bool>,
}

/// Restitution and friction of one pair class.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawPair {
    /// Restitution coefficient e.
    pub restitution: Option<f64>,
    /// Coulomb friction coefficient μ.
    pub friction: Option<f64>,
}

/// `[basal]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawBasal {
    /// Whether basal friction acts.
    pub enabled: Option<bool>,
    /// `literal-mean` (default), `regularized`, `coulomb-stick` or `literal`.
    pub variant: Option<String>,
    /// Δt_ref of the `literal-mean` and `regularized` rules (s).
    pub reference_dt: Option<f64>,
    /// Table III factor.
    pub scale: Option<f64>,
    /// Dynamic grain coefficient at 100 %.
    pub mu_dynamic: Option<f64>,
    /// Static grain coefficient at 100 %.
    pub mu_static: Option<f64>,
    /// Intruder coefficient at 100 %.
    pub mu_intruder: Option<f64>,
    /// Threshold speed v' (m/s).
    pub v_threshold: Option<f64>,
    /// Also scale the lateral-wall friction μ_gw by `scale`.
    pub scale_lateral_walls: Option<bool>,
    /// |g| (m/s²).
    pub gravity: Option<f64>,
}

/// `[pack]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawPack {
    /// `walls` or `affine`.
    pub compression: Option<String>,
    /// Target packing fraction (Eq. 5).
    pub phi: Option<f64>,
    /// Packing fraction of the random insertion.
    pub phi_initial: Option<f64>,
    /// Wall speed during compression (m/s).
    pub wall_speed: Option<f64>,
    /// Viscous drag rate during compression (1/s).
    pub viscous_damping: Option<f64>,
    /// Factor on the grain–grain and grain–wall friction during compression.
    pub compress_friction: Option<f64>,
    /// Longest relaxation (s).
    pub relax_max_time: Option<f64>,
    /// Time step of the packing stage (s).
    pub dt: Option<f64>,
    /// Checkpoint interval in simulated time (s).
    pub checkpoint_interval: Option<f64>,
}

/// `[traverse]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawTraverse {
    /// Intruder speed V0 (m/s).
    pub v0: Option<f64>,
    /// Distance travelled (m).
    pub distance: Option<f64>,
    /// Simulated time (s), instead of the distance (stored as distance = V0 × duration).
    pub duration: Option<f64>,
    /// Time-series cadence (s).
    pub series_interval: Option<f64>,
    /// Checkpoint cadence (s).
    pub checkpoint_interval: Option<f64>,
    /// Snapshot cadence (s).
    pub snapshot_interval: Option<f64>,
}

/// `[integration]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawIntegration {
    /// Time step (s).
    pub dt: Option<f64>,
    /// Verlet skin (m).
    pub skin: Option<f64>,
    /// Allow a dt above the stability estimate.
    pub allow_unstable_dt: Option<bool>,
    /// Book the energy ledger (a traverse's budget); default true.
    pub energy_ledger: Option<bool>,
    /// Largest number of grains accepted (a resource bound, not part of the scene).
    pub max_grains: Option<f64>,
    /// Largest number of steps of one stage accepted (likewise).
    pub max_steps: Option<f64>,
}
