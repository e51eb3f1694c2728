//! Throw-away probe (data/validation/README.md, "session 25"): how much of the intruder's push
//! the lateral walls take, against φ. For each run and every K-th stored state in the ROI
//! window, the x-forces of the grains' contacts on the right wall (ahead of the intruder, wall
//! 1) and the left wall (behind, wall 0), and the intruder's contact drag; printed as window
//! means, with the same sums at the run's first state (t = 0, before the intruder has pushed).
//! Run: cp data/validation/probes/wall_load.rs examples/ && cargo run --release --example
//! wall_load -- STORE K RUN... ; rm examples/wall_load.rs
use dragnet::analysis::fabric::Body;
use dragnet::analysis::frame_of;
use dragnet::artifact::Run;
use dragnet::stages::analyze::averaging_window;
use dragnet::stages::traverse::world_at;
use dragnet::store::Store;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let store = Store::open(std::path::Path::new(&args[1])).expect("store");
    let every: usize = args[2].parse().expect("K");
    println!("run phi t0: right_x left_x | window: right_x left_x net_walls drag_contact frames");
    for r in &args[3..] {
        let id = store.resolve(r).expect("run id");
        let run: Run = store.load::<Run>(&id).expect("run");
        let [t_in, t_out] = averaging_window(&run);
        // The force the grains exert on wall w along x: minus the sum of the wall's forces on them.
        let loads = |snap| {
            let mut world = world_at(&store, &run, snap).expect("state");
            world.evaluate_forces();
            let f = frame_of(&world);
            let (mut right, mut left, mut drag) = (0.0, 0.0, 0.0);
            for c in &f.contacts {
                match c.partner {
                    Body::Wall(1) => right -= c.force[0],
                    Body::Wall(0) => left -= c.force[0],
                    Body::Intruder => drag += c.force[0],
                    _ => {}
                }
            }
            (right, left, drag)
        };
        let (r0, l0, _) = loads(&run.snapshots[0]);
        let sel: Vec<_> = run
            .snapshots
            .iter()
            .filter(|s| s.t >= t_in && s.t <= t_out)
            .step_by(every)
            .collect();
        let (mut rs, mut ls, mut ds) = (0.0, 0.0, 0.0);
        for s in &sel {
            let (r, l, d) = loads(s);
            rs += r;
            ls += l;
            ds += d;
        }
        let k = sel.len() as f64;
        println!(
            "{} {:.2}: {:.4} {:.4} | {:.4} {:.4} {:.4} {:.4} {}",
            &r[..12.min(r.len())],
            run.scene.pack.phi,
            r0,
            l0,
            rs / k,
            ls / k,
            (rs + ls) / k,
            ds / k,
            sel.len()
        );
    }
}
