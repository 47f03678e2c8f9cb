fn main() {
    std::process::exit(crankcheck::cli::main());
}
