//! `hangoff`: predict stinger hang-off cable forces from ship motions.

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "hangoff", version, about = "Stinger hang-off cable forces from ship motions")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    #[command(flatten)]
    Model(hangoff::cli::model::ModelCommand),
    #[command(flatten)]
    Pipeline(hangoff::cli::pipeline::PipelineCommand),
    #[command(flatten)]
    Fmi(hangoff::cli::fmi::FmiCommand),
    #[command(flatten)]
    Synth(hangoff::cli::synth::SynthCommand),
    #[command(flatten)]
    Package(hangoff::cli::package::PackageCommand),
    #[command(flatten)]
    Analyses(hangoff::cli::analyses::AnalysesCommand),
    /// Print the version.
    Version,
}

fn main() -> std::process::ExitCode {
    // Behave like other command-line tools when the reader of our output goes away
    // (`hangoff matrices ... | head`): end quietly instead of panicking on a broken pipe.
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // println! panics when standard output cannot be written (a full disk, `> /dev/full`):
    // that is an error of the run, said as one, not a panic with a backtrace hint.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info.payload().downcast_ref::<String>().map(String::as_str).or_else(|| info.payload().downcast_ref::<&str>().copied()).unwrap_or("");
        if let Some(why) = message.strip_prefix("failed printing to stdout: ") {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), "error: cannot write to standard output: {why}");
            // A signal being handled ends the process by itself; otherwise ending here skips
            // the destructors, so the temporary files are removed first.
            hangoff::interrupt::unless_interrupted();
            let _held = hangoff::interrupt::clean_up();
            std::process::exit(1);
        }
        default_hook(info);
    }));
    // Log lines as the program's other messages read ("warning: ..."; an FMU's own messages,
    // which carry their instance and status, "FMU: <instance> fmi2Error ..."), not with a
    // time stamp and a Rust module path.
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .format(|buf, record| {
            use std::io::Write as _;
            if record.target() == "hangoff::fmu" {
                return writeln!(buf, "FMU: {}", record.args());
            }
            let level = match record.level() {
                log::Level::Error => "error",
                log::Level::Warn => "warning",
                log::Level::Info => "info",
                log::Level::Debug => "debug",
                log::Level::Trace => "trace",
            };
            writeln!(buf, "{level}: {}", record.args())
        })
        .init();
    // An interrupted run removes its temporary files and folders (an unpacked FMU, staged
    // results) instead of leaving them behind.
    if let Err(e) = hangoff::interrupt::install() {
        log::warn!("no clean-up when interrupted: {e}");
    }
    let cli = Cli::try_parse().unwrap_or_else(|e| exit_with(e));
    let result: anyhow::Result<()> = match cli.command {
        Command::Model(c) => c.run(),
        Command::Pipeline(c) => c.run(),
        Command::Fmi(c) => c.run(),
        Command::Synth(c) => c.run(),
        Command::Package(c) => c.run(),
        Command::Analyses(c) => c.run(),
        Command::Version => {
            println!("hangoff {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
    };
    // An interrupted run ends by its signal, not with the status of what was left to do.
    hangoff::interrupt::unless_interrupted();
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", hangoff::cli::error_text(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

/// End with clap's error (or help), the reasons it borrows from Rust's number parsing said
/// in words, and a negative value taken for a flag (`--dt -1`) explained: clap's tip for it,
/// `-- -1`, does not work for an option's value.
fn exit_with(e: clap::Error) -> ! {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    match e.kind() {
        ErrorKind::ValueValidation => {
            eprint!("{}", plain_number_reasons(&e.render().to_string()));
            std::process::exit(e.exit_code())
        }
        ErrorKind::UnknownArgument => match e.get(ContextKind::InvalidArg) {
            // A stray positional number is an unknown argument too; only `-1` is a value
            // taken for an option.
            Some(ContextValue::String(arg)) if arg.starts_with('-') && arg.parse::<f64>().is_ok() => {
                eprintln!("error: unexpected argument '{arg}': a negative value must be joined to its option with '=' (--option={arg})\n\nFor more information, try '--help'.");
                std::process::exit(e.exit_code())
            }
            _ => e.exit(),
        },
        _ => e.exit(),
    }
}

/// Rust's reasons for a number that does not parse, in words.
fn plain_number_reasons(text: &str) -> String {
    text.replace("invalid digit found in string", "not a whole number (0 or more)")
        .replace("invalid float literal", "not a number")
        .replace("number too large to fit in target type", "too large")
        .replace("cannot parse integer from empty string", "no value")
        .replace("cannot parse float from empty string", "no value")
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    /// Every argument of every command says in `--help` what it takes: an engineer reading
    /// `hangoff uplift --help` should not have to guess what `--set` or `--seed` is.
    #[test]
    fn every_argument_of_every_command_has_help_text() {
        let mut cli = super::Cli::command();
        cli.build();
        let mut bare = Vec::new();
        let mut seen = 0;
        for sub in cli.get_subcommands() {
            for arg in sub.get_arguments() {
                if matches!(arg.get_id().as_str(), "help" | "version") {
                    continue;
                }
                seen += 1;
                if arg.get_help().is_none_or(|h| h.to_string().trim().is_empty()) {
                    let name = arg.get_long().map_or_else(|| format!("<{}>", arg.get_id()), |l| format!("--{l}"));
                    bare.push(format!("{} {name}", sub.get_name()));
                }
            }
        }
        // The walk reached the commands' arguments (not only the top level's).
        assert!(seen > 100, "only {seen} arguments found");
        assert!(bare.is_empty(), "arguments without help text: {}", bare.join(", "));
    }

    #[test]
    fn number_parse_reasons_are_said_in_words() {
        use clap::Parser;
        let reason = |args: &[&str]| super::plain_number_reasons(&super::Cli::try_parse_from(args).err().expect("refused").render().to_string());
        let m = reason(&["hangoff", "preprocess", "x.csv", "-o", "y.csv", "--upsample", "2.5"]);
        assert!(m.contains("invalid value '2.5' for '--upsample <UPSAMPLE>': not a whole number (0 or more)"), "{m}");
        let m = reason(&["hangoff", "preprocess", "x.csv", "-o", "y.csv", "--dt", "abc"]);
        assert!(m.contains("invalid value 'abc' for '--dt <DT>': not a number"), "{m}");
    }
}
