//! The end-to-end tests, one binary: each module is one area (the thesis outcomes, faults,
//! the tracker on rendered frames, the bad-file corpus, ...; the fuzzers are `tests/tests/fuzz`).

mod bad_files;
mod closed_form_formation;
mod determinism;
mod dynamic_outcomes;
mod example_outcomes;
mod faults;
mod full_honesty;
mod full_logs;
mod full_outcomes;
mod lab_compare;
mod layers;
mod neighbour_query;
mod pinned_logs;
mod scene_errors;
mod thesis_outcomes;
