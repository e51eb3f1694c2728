//! The single integration-test binary (one link step on two cores): each module tests one part.

mod util;

mod analysis;
mod determinism;
mod expected;
mod neighbor; // cell list vs brute force (property test)
mod physics; // contact law check values, restitution, energy, basal law
mod scenes; // scene defaults, overrides, Eq. 5, bad-scene table
mod store; // encoding layout, integrity, verify, torn journal // thread count, skin, kill and resume
mod sweep;
mod traverse; // kill/resume, threads, SIGTERM, snapshots reproduce the drag // fabric on lattices and chains, split, reach, cavity, block averaging, stage // golden artefact ids of the CI scene (data/expected-hashes.toml) // kill/resume of a tiny study, two sweeps on one store
