//! The `mogt` command-line interface.
use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = mogt::cli::Cli::parse();
    match mogt::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
