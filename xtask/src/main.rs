//! Project automation: `cargo xtask <command>`.
//!
//! Each command is one module; `main` only parses the arguments and maps errors to exit codes.

mod demo;
mod demo_scenarios;
mod example_log;
mod fmus;
mod generate;
mod test;
mod util;
mod windows;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "cargo xtask", about = "crankcheck project automation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job: the end-to-end demo (see README).
    Demo,
    /// Every test: cargo tests, FMU packaging, and the Python (fmpy) tests in a venv.
    Test {
        /// Skip the Python tests (cargo tests only).
        #[arg(long)]
        no_python: bool,
    },
    /// Prints the shell lines (`export LIBCLANG_PATH=…`) that let a plain `cargo test` build the
    /// `fmi` crate's bindings with the venv's libclang: `eval "$(cargo xtask env)"`.
    Env,
    /// Builds every FMU in release mode into target/fmus/<modelIdentifier>.fmu
    /// (binaries/linux64 and, with mingw-w64, binaries/win64).
    Fmus,
    /// Cross-compiles crankcheck.exe for Windows x86-64 with mingw-w64
    /// (target/x86_64-pc-windows-gnu/release/crankcheck.exe).
    Windows,
    /// Regenerates committed data files from their sources (demo vehicle tables, example
    /// log, plant reference results, the FMUs' modelDescription.xml).
    Gen {
        #[command(subcommand)]
        what: generate::What,
    },
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo => demo::run(),
        Command::Test { no_python } => test::run(no_python),
        Command::Env => test::print_env(),
        Command::Fmus => fmus::run().map(|_| ()),
        Command::Windows => windows::build_exe().map(|_| ()),
        Command::Gen { what } => generate::run(what),
    };
    if let Err(error) = result {
        eprintln!("xtask: error: {error:#}");
        std::process::exit(1);
    }
}
