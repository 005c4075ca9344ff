//! `fogbench`: fog synthesis, exact stereo metrics and foggy-stereo networks from one command.
//!
//! This binary only parses arguments and wires the library crates together; every capability
//! lives in `crates/`.

mod cmd;

use clap::Parser;

// Large image buffers are allocated and freed per frame; glibc returns them to the kernel each
// time, so every frame paid for fresh page faults. mimalloc keeps and reuses them.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    // Past a file-size limit (ulimit -f) the default action of SIGXFSZ kills the process
    // between writing a temporary file and renaming it. Ignored, the write fails with EFBIG
    // instead: the writer removes its temporary file and the command reports the error.
    // SAFETY: setting a signal's disposition to SIG_IGN before any thread starts.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let cli = cmd::Cli::parse();
    if let Err(e) = cmd::run(cli) {
        // The chain of causes, each once: many errors quote their source in their own message.
        eprintln!("error: {}", stereo_io::error::with_causes(e.as_ref()));
        std::process::exit(1);
    }
}
