//! `fogbench`: fog synthesis, exact stereo metrics and foggy-stereo networks from one command.
//!
//! This binary only parses arguments and wires the library crates together; every capability
//! lives in `crates/`.

// The command modules' doc comments are clap's `--help` text, written for a terminal
// (`OUT/<sample id>.png`, `height:scale=H[,pitch=DEG]`), not rustdoc markup.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

mod cmd;

use clap::Parser;

// Large image buffers are allocated and freed per frame; glibc returns them to the kernel each
// time, so every frame paid for fresh page faults. mimalloc keeps and reuses them.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A termination signal: deferred while a write is under way (the writer exits when done),
/// else the default action, now.
extern "C" fn on_termination(sig: libc::c_int) {
    if !stereo_io::atomic::defer_termination(sig) {
        // SAFETY: signal and raise are async-signal-safe.
        unsafe {
            libc::signal(sig, libc::SIG_DFL);
            libc::raise(sig);
        }
    }
}

fn main() {
    // Past a file-size limit (ulimit -f) the default action of SIGXFSZ kills the process
    // between writing a temporary file and renaming it. Ignored, the write fails with EFBIG
    // instead: the writer removes its temporary file and the command reports the error.
    // SAFETY: setting a signal's disposition to SIG_IGN before any thread starts.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    // A closed pipe (`fogbench info … | head`) ends the process quietly, as it does other
    // command-line tools, instead of a panic on the next line printed.
    // SAFETY: restoring a signal's default action.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // SIGTERM (a scheduler's cancel or preemption), SIGINT (Ctrl-C) and SIGHUP wait for the
    // write under way, so that they leave no temporary file and no half-written cache entry
    // or fogged sample; a signal the parent told us to ignore stays ignored.
    for sig in [libc::SIGTERM, libc::SIGINT, libc::SIGHUP] {
        // SAFETY: installing an async-signal-safe handler (atomics, signal, raise).
        unsafe {
            let handler = on_termination as extern "C" fn(libc::c_int) as libc::sighandler_t;
            if libc::signal(sig, handler) == libc::SIG_IGN {
                libc::signal(sig, libc::SIG_IGN);
            }
        }
    }
    let cli = cmd::Cli::parse();
    if let Err(e) = cmd::run(cli) {
        // The chain of causes, each once: many errors quote their source in their own message.
        eprintln!("error: {}", stereo_io::error::with_causes(e.as_ref()));
        std::process::exit(1);
    }
}
