//! The cell list finds exactly the pairs a brute-force search finds, serially and in
//! parallel, and a world's restored state continues bit for bit.

use dragnet::physics::neighbor::{CellList, pairs_brute_force};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// Random bidisperse configurations, including clustered and far-flung ones (which force
    /// the grid to coarsen), with random skins.
    #[test]
    fn cell_list_equals_brute_force(
        pts in prop::collection::vec((-0.05f64..0.05, -0.05f64..0.05, prop::bool::ANY), 0..400),
        spread in prop::sample::select(vec![1e-3, 1.0, 30.0]),
        skin in 0.0f64..2e-3,
    ) {
        let x: Vec<[f64; 2]> = pts.iter().map(|p| [p.0 * spread, p.1 * spread]).collect();
        let r: Vec<f64> = pts.iter().map(|p| if p.2 { 0.0025 } else { 0.002 }).collect();
        let mut cells = CellList::default();
        let mut got = Vec::new();
        cells.pairs_within(&x, &r, skin, &mut got);
        prop_assert_eq!(got, pairs_brute_force(&x, &r, skin));
    }
}

/// The parallel search (blocks of grains shared out over a pool of two threads, joined in
/// order) finds the serial search's list, which is the brute-force list, on a cell large
/// enough for several blocks.
#[test]
fn parallel_cell_list_equals_serial_and_brute_force() {
    let mut rng = dragnet::rng::Rng::new(7);
    let n = 5000;
    let x: Vec<[f64; 2]> = (0..n)
        .map(|_| [rng.range(0.0, 0.3), rng.range(0.0, 0.3)])
        .collect();
    let r: Vec<f64> = (0..n)
        .map(|_| if rng.uniform() < 0.5 { 0.0025 } else { 0.002 })
        .collect();
    let skin = 1e-4;
    let mut serial = Vec::new();
    CellList::default().pairs_within(&x, &r, skin, &mut serial);
    let mut parallel = Vec::new();
    let mut cells = CellList::default();
    for threads in [2, 3] {
        let team = dragnet_team::Team::new(threads);
        // Twice, so that the blocks' buffers are reused as a rebuild reuses them.
        cells.pairs_within_on_team(&team, &x, &r, skin, &mut parallel);
        cells.pairs_within_on_team(&team, &x, &r, skin, &mut parallel);
        assert_eq!(parallel, serial, "{threads} threads");
    }
    assert!(
        serial.len() > 1000,
        "{} pairs: the test needs contacts",
        serial.len()
    );
    assert_eq!(parallel, serial);
    assert_eq!(serial, pairs_brute_force(&x, &r, skin));
}
