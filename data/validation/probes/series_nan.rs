// Session 30's throw-away probe: which series rows of a stored run carry a non-finite ledger
// term. Copy to examples/series_nan.rs, then
//   cargo run --release --example series_nan -- STORE RUN_ID
use dragnet::store::Store;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let store = Store::open(std::path::Path::new(&a[1])).unwrap();
    let id = store.resolve(&a[2]).unwrap();
    let run: dragnet::artifact::Run = store.load(&id).unwrap();
    let mut bad = 0;
    for (i, r) in run.series.iter().enumerate() {
        let v = [r.kinetic_energy, r.rotational_energy, r.elastic_energy, r.work_intruder,
            r.dissipated_contacts, r.dissipated_basal, r.history_work, r.energy_residual];
        if v.iter().any(|x| !x.is_finite()) {
            bad += 1;
            if bad <= 5 { println!("row {i} step {} t {:.4}: {v:?}", r.step, r.t); }
        }
    }
    println!("rows {}, non-finite {bad}", run.series.len());
}
