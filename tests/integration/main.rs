//! wetcell's integration tests: one binary, one module per concern.

mod bench;
mod case_corpus;
mod cli;
mod crosscode;
mod determinism;
mod engine;
mod fuzz;
mod lammps;
mod liggghts;
mod micro;
mod output_corpus;
mod runner;
mod shearcell;
mod sweep;
mod yade;

/// The repository root.
pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}
