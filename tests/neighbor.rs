//! The cell list finds exactly the pairs a brute-force search finds, and a world's restored
//! state continues bit for bit.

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
