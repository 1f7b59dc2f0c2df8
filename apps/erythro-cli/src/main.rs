//! The `erythro` binary: parses the command line and hands it to the library.

fn main() -> std::process::ExitCode {
    erythro_cli::main_entry()
}
