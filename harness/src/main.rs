//! The `wetcell` command: a thin layer over the `wetcell` library; the
//! arguments and one file per subcommand are in `cli/`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
