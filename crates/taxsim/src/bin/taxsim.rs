//! `taxsim`: the command line of [`taxsim::cli`].
fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(taxsim::cli::run(std::env::args_os()))
}
