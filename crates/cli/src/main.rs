fn main() {
    std::process::exit(crankcheck_cli::main());
}
