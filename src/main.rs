//! The `silo` command line: all of it is in the library's [`silo::cli`].

fn main() {
    silo::cli::main();
}
