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

/// A JSON file that wetcell wrote, read back as its own type, as the
/// program's readers do (`wetcell::json`: a missing or renamed field is an
/// error here too, never a silent `null`).
pub fn read_typed<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> T {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    wetcell::json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
