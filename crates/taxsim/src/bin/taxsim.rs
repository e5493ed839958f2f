//! `taxsim`: the command line of [`taxsim::cli`].

// mimalloc keeps freed pages for reuse. glibc's malloc gives each render's image buffers back to
// the kernel and faults them in again, about a third of the five cameras' time on two threads
// (docs/performance.md, 2026-12-23).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    std::process::ExitCode::from(taxsim::cli::run(std::env::args_os()))
}
