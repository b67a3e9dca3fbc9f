//! The fuzzers, a binary of their own: mutated scene, camera, tracker, log and parameter
//! files against their loaders, and mutated packets against the protocol's decoders.
//! `OMNI_FUZZ_EXECS` sets the inputs per loader (3000 here, 10^6 under `make fuzz`).

mod loader_fuzz;
mod packet_fuzz;
