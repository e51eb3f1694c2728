//! The single integration-test binary (one link step on two cores): each module tests one part.

mod util;

mod analysis; // fabric on lattices and chains, split, reach, cavity, block averaging, stage
mod architecture; // the module layering, file sizes and typed errors of ARCHITECTURE.md
mod determinism; // thread count, skin, kill and resume
mod expected; // golden artefact ids of the CI scene (data/expected-hashes.toml)
mod neighbor; // cell list vs brute force (property test)
mod physics; // contact law check values, restitution, energy, basal law
mod scenes; // scene defaults, overrides, Eq. 5, bad-scene table
mod store; // encoding layout, integrity, verify, torn journal
mod sweep; // kill/resume of a tiny study, two sweeps on one store
mod traverse; // kill/resume, threads, SIGTERM, snapshots reproduce the drag
