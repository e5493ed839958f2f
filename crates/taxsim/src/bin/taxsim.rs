//! `taxsim`: the command line of [`taxsim::cli`].

// The allocator of pytax, for the same reason (crates/pytax/src/lib.rs).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(taxsim::cli::run(std::env::args_os()))
}
