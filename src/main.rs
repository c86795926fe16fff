//! The `quadplan` command line; everything it does lives in [`quadplan::cli`].

fn main() -> std::process::ExitCode {
    quadplan::cli::main()
}
