//! A packing as a LIGGGHTS data file (`read_data`, atom style sphere): the grains as types 1
//! (small) and 2 (large) with the paper's densities and thicknesses folded into a sphere
//! density, the intruder as type 3, so that the reference decks can run dragnet's packing.
//!
//! The `Velocities` section holds the stored velocities and spins. Those are the half-step
//! v^{n−½} of the pre-force state (docs/PHYSICS.md §5.1), and LIGGGHTS reads full-step ones:
//! the two are the same where the state is force-free (a packing at rest, the granular gas of
//! `pipeline/check-vs-liggghts.sh`), and differ by ½Δt F/m where grains touch. The intruder
//! is written at rest: `fix move` gives it its speed from the first step, but LIGGGHTS's setup
//! force sees this velocity, so a grain touching the intruder at the start feels the
//! intruder's dashpot in dragnet's first evaluation and not in LIGGGHTS's.

use std::fmt::Write as _;

use crate::artifact::Packing;
use crate::store::ObjectId;

/// The data file of packing `p` (stored as `id`).
pub fn data_file(p: &Packing, id: &ObjectId) -> String {
    let defaults = crate::scene::defaults::GRAIN;
    let steel = crate::scene::defaults::INTRUDER;
    let (hx, hy) = p.walls.map_or((0.2, 0.2), |w| (w[0], w[1]));
    let n = p.bodies.len();
    let mut s = String::new();
    let _ = writeln!(s, "dragnet packing {id}\n");
    let _ = writeln!(
        s,
        "{} atoms\n4 atom types\n",
        n + usize::from(p.intruder.is_some())
    );
    let _ = writeln!(
        s,
        "{:.6} {:.6} xlo xhi\n{:.6} {:.6} ylo yhi\n-0.0025 0.0025 zlo zhi\n\nAtoms\n",
        -hx, hx, -hy, hy
    );
    for g in 0..n {
        let typ = if p.bodies.kind[g] == crate::artifact::kind::LARGE {
            2
        } else {
            1
        };
        let _ = writeln!(
            s,
            "{} {typ} {:?} {:?} {:?} {:?} 0.0",
            g + 1,
            2.0 * p.bodies.radius[g],
            defaults.density * p.bodies.thickness[g],
            p.state.x[g],
            p.state.y[g]
        );
    }
    if let Some(xi) = p.intruder {
        let _ = writeln!(
            s,
            "{} 3 0.016 {:?} {:?} {:?} 0.0",
            n + 1,
            steel.density * 0.0036,
            xi[0],
            xi[1]
        );
    }
    let _ = writeln!(s, "\nVelocities\n");
    for g in 0..n {
        let _ = writeln!(
            s,
            "{} {:?} {:?} 0.0 0.0 0.0 {:?}",
            g + 1,
            p.state.vx[g],
            p.state.vy[g],
            p.state.omega[g]
        );
    }
    if p.intruder.is_some() {
        let _ = writeln!(s, "{} 0.0 0.0 0.0 0.0 0.0 0.0", n + 1);
    }
    s
}
