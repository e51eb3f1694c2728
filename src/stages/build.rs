//! From a resolved scene to a [`World`]: grain constants (disk mass ρπr²h and I = ½ m r²,
//! docs/PHYSICS.md §1.2), pair laws (§3.1), basal thresholds (§4), the intruder and the walls. Only
//! what the scene contains is built: no intruder, no walls or no basal friction cost nothing.

use crate::artifact::{Bodies, Packing, kind};
use crate::physics::basal::{BasalGrain, BasalVariant};
use crate::physics::contact::PairLaw;
use crate::physics::world::{
    BasalLaw, GrainProps, IntruderBody, IntruderMotion, Kin, Laws, WallMotion, World,
};
use crate::scene::{GrainSource, IntruderMass, Scene};

/// Which laws act: the stages switch friction and basal friction between phases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOptions {
    /// Factor on μ_gg and μ_gw (the packing compresses with reduced friction).
    pub friction_factor: f64,
    /// Basal friction: `None` for off, else the variant and the Table III factor.
    pub basal: Option<(BasalVariant, f64)>,
    /// Viscous drag rate (1/s).
    pub viscous: f64,
}

impl LawOptions {
    /// The scene's own laws for the traverse.
    pub fn traverse(scene: &Scene) -> Self {
        LawOptions {
            friction_factor: 1.0,
            basal: scene
                .basal
                .enabled
                .then_some((scene.basal.variant, scene.basal.scale)),
            viscous: 0.0,
        }
    }
}

/// The pair laws and basal law of `scene` under `opts`.
pub fn laws(scene: &Scene, opts: LawOptions) -> Laws {
    let c = &scene.contact;
    let g = scene.grain_material.elastic();
    let wall_mu_scale = match opts.basal {
        Some((_, s)) if scene.basal.scale_lateral_walls => s,
        _ => 1.0,
    };
    let intruder_force = scene.intruder.map_or(0.0, |i| {
        i.mass_kg(&scene.intruder_material) * scene.basal.gravity * scene.basal.mu_intruder
    });
    Laws {
        grain_grain: PairLaw::new(
            g,
            g,
            c.grain_grain.restitution,
            c.grain_grain.friction * opts.friction_factor,
            c.limit_force,
        ),
        grain_intruder: PairLaw::new(
            g,
            scene.intruder_material.elastic(),
            c.grain_intruder.restitution,
            c.grain_intruder.friction,
            c.limit_force,
        ),
        grain_wall: PairLaw::new(
            g,
            scene.wall_material.elastic(),
            c.grain_wall.restitution,
            c.grain_wall.friction * opts.friction_factor * wall_mu_scale,
            c.limit_force,
        ),
        basal: opts.basal.map(|(variant, scale)| BasalLaw {
            variant,
            v_threshold: scene.basal.v_threshold,
            scale,
            intruder_force: intruder_force * scale,
        }),
        viscous: opts.viscous,
    }
}

/// Bodies of a scene with explicitly listed grains.
pub fn listed_bodies(scene: &Scene) -> Option<(Bodies, Vec<Kin>)> {
    let GrainSource::Explicit(list) = &scene.grains.source else {
        return None;
    };
    let any_force = list.iter().any(|g| g.applied_force != [0.0, 0.0]);
    let bodies = Bodies {
        radius: list.iter().map(|g| 0.5 * g.diameter).collect(),
        thickness: list.iter().map(|g| g.thickness).collect(),
        kind: vec![kind::LISTED; list.len()],
        applied: if any_force {
            list.iter().map(|g| g.applied_force).collect()
        } else {
            Vec::new()
        },
    };
    let kin = list
        .iter()
        .map(|g| Kin {
            x: g.x,
            v: g.v,
            omega: g.omega,
            ..Kin::default()
        })
        .collect();
    Some((bodies, kin))
}

/// Per-grain constants.
pub fn grain_props(scene: &Scene, bodies: &Bodies) -> Vec<GrainProps> {
    let rho = scene.grain_material.density;
    let g = scene.basal.gravity;
    (0..bodies.len())
        .map(|k| {
            let r = bodies.radius[k];
            let mass = rho * std::f64::consts::PI * r * r * bodies.thickness[k];
            let inertia = 0.5 * mass * r * r;
            GrainProps {
                radius: r,
                mass,
                inv_mass: 1.0 / mass,
                inv_inertia: 1.0 / inertia,
                basal: BasalGrain {
                    static_force: scene.basal.mu_static * mass * g,
                    dynamic_force: scene.basal.mu_dynamic * mass * g,
                },
            }
        })
        .collect()
}

/// The grains' steady applied forces ([`World::applied`]): empty where the bodies list none.
pub fn applied_forces(bodies: &Bodies) -> Vec<[f64; 2]> {
    // + 0.0 turns a −0.0 into +0.0: force sums must start at +0.0 (world.rs, PairOut).
    bodies
        .applied
        .iter()
        .map(|f| [f[0] + 0.0, f[1] + 0.0])
        .collect()
}

/// A world for `scene` with these bodies and kinematics, time step `dt`, laws `opts`, the
/// intruder moving with `intruder` (if the scene has one) and the walls with `walls` (if it has
/// them).
pub fn world(
    scene: &Scene,
    bodies: &Bodies,
    kin: Vec<Kin>,
    dt: f64,
    opts: LawOptions,
    intruder: Option<IntruderMotion>,
    walls: Option<WallMotion>,
) -> World {
    let mut w = World::new(
        grain_props(scene, bodies),
        kin,
        laws(scene, opts),
        dt,
        scene.integration.skin,
    );
    w.applied = applied_forces(bodies);
    w.energy_ledger = scene.integration.energy_ledger;
    if let (Some(spec), Some(motion)) = (scene.intruder, intruder) {
        w.intruder = Some(IntruderBody {
            radius: 0.5 * spec.diameter,
            mass: spec.mass_kg(&scene.intruder_material),
            infinite_mass: spec.mass == IntruderMass::Infinite,
            motion,
        });
    }
    if scene.cell.is_some_and(|c| c.walls) {
        w.walls = walls;
    }
    w
}

/// The cell's wall half-widths.
pub fn cell_half_widths(scene: &Scene) -> Option<[f64; 2]> {
    scene
        .cell
        .filter(|c| c.walls)
        .map(|c| [0.5 * c.lx, 0.5 * c.ly])
}

/// The world of a traverse starting from a packing: the intruder moves at `traverse.v0` along
/// +x from where the packing left it, the walls are fixed, the scene's basal law acts, Δt is
/// `integration.dt`, and the step counter restarts at 0.
pub fn traverse_world(scene: &Scene, packing: &Packing) -> World {
    traverse_world_at(scene, packing, 0.0)
}

/// [`traverse_world`] with the clock started at `t0`: the intruder is where it is at t0
/// (x0 + V0 t0, the same value the run that reached t0 computed) and the step counter is 0.
/// A continuation restores its state on top. The packing's own contact histories with the
/// intruder are those at x0, so at t0 > 0 they are dropped: the intruder has moved on (its
/// grains of t = 0 may be out of reach), and the state restored on top brings the histories
/// of t0.
pub fn traverse_world_at(scene: &Scene, packing: &Packing, t0: f64) -> World {
    let v0 = scene.traverse.v0;
    let intruder = packing.intruder.map(|origin| IntruderMotion {
        origin: [origin[0] + v0 * t0, origin[1]],
        velocity: [v0, 0.0],
    });
    let mut w = world(
        scene,
        &packing.bodies,
        vec![Kin::default(); packing.bodies.len()],
        scene.integration.dt,
        LawOptions::traverse(scene),
        intruder,
        packing.walls.map(WallMotion::fixed),
    );
    let mut state = packing.state.clone();
    state.step = 0;
    if t0 != 0.0 {
        state.intruder.clear();
    }
    w.restore(&state);
    w
}
