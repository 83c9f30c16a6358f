//! gearscope command-line program: parses arguments, calls the library, prints.
//! Exit codes: 0 success, 2 bad input (config, arguments, output path, full
//! disk), 130/143/129 interrupted by SIGINT/SIGTERM/SIGHUP before the command
//! had its result (temporary outputs removed, the line says which outputs are
//! complete; a signal after it is ignored), 1 other failures.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`gearscope analyze ... | head`) like other
    // command-line tools, instead of panicking inside `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Ctrl-C, SIGTERM, SIGHUP: remove the temporary files being written, so
    // an interrupted run leaves no half file (the targets are only ever
    // replaced by rename), and exit with 130, 143, 129.
    #[cfg(unix)]
    cli::handle_termination_signals();
    #[cfg(not(unix))]
    let _ = ctrlc::set_handler(|| {
        if let Some(stopped) = gearscope::io::interrupt() {
            eprintln!("interrupted: {}", cli::stopped_text(stopped));
            std::process::exit(130);
        }
    });
    let args = match cli::parse_args(std::env::args_os()) {
        Ok(a) => a,
        Err(cli::ArgsOutcome::Print(text)) => {
            print!("{text}");
            return ExitCode::SUCCESS;
        }
        Err(cli::ArgsOutcome::Refused(line)) => {
            eprintln!("{line}");
            return ExitCode::from(2);
        }
    };
    // A reader that closes stdout early loses the printed text, never a file output.
    #[cfg(unix)]
    let shield = cli::shield_stdout();
    let result = cli::run(args);
    // The result is decided: a signal from here on is ignored (the outputs
    // committed are complete; an error's were removed), the status stands.
    gearscope::io::finish();
    gearscope::io::test_signal_hook("finish");
    let code = match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the chain joined by ": ".
            eprintln!("{}", cli::error_line(&e));
            ExitCode::from(cli::exit_code(&e))
        }
    };
    #[cfg(unix)]
    if let Some(s) = shield {
        s.finish();
    }
    code
}
