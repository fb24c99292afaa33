fn main() {
    std::process::exit(carbody::cli::main());
}
